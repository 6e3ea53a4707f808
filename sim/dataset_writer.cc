#include "sim/dataset_writer.h"

#include <opencv2/imgcodecs.hpp>

#include <charconv>
#include <cmath>
#include <string_view>
#include <system_error>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sensor_yaml.h"

namespace perch::sim {
namespace {

void CreateFolder(const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw core::OutputError("cannot create " + dir.string() + ": " + error.message());
}

// Appends values as ",v1,v2,..." in shortest round-trip form; -0 is written as 0.
void AppendNumbers(std::string* line, std::initializer_list<double> values) {
  char text[32];
  for (const double value : values) {
    const auto result = std::to_chars(text, text + sizeof(text), value == 0.0 ? 0.0 : value);
    line->push_back(',');
    line->append(text, result.ptr);
  }
}

// Z_RLE: images of noisy texture gain almost nothing from deflate's string matches, so
// run-length plus Huffman coding is about a third faster and smaller than the default.
std::vector<uint8_t> EncodePng(const cv::Mat& image, int compression) {
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", image, png,
                    {cv::IMWRITE_PNG_COMPRESSION, compression, cv::IMWRITE_PNG_STRATEGY,
                     cv::IMWRITE_PNG_STRATEGY_RLE})) {
    throw core::OutputError("cannot encode a PNG image");
  }
  return png;
}

void WriteBytes(const std::filesystem::path& path, const std::vector<uint8_t>& bytes) {
  core::WriteFileAtomic(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace

DatasetWriter::DatasetWriter(const std::filesystem::path& dir, int png_compression, bool depth)
    : mav0_dir_(dir / "mav0"), png_compression_(png_compression) {
  for (int camera = 0; camera < 2; ++camera) CreateFolder(CameraDir(camera) / "data");
  if (depth) CreateFolder(CameraDir(0) / "depth");
  CreateFolder(mav0_dir_ / "imu0");
  CreateFolder(mav0_dir_ / "state_groundtruth_estimate0");
}

std::filesystem::path DatasetWriter::CameraDir(int camera) const {
  return mav0_dir_ / (camera == 0 ? "cam0" : "cam1");
}

std::vector<uint8_t> DatasetWriter::EncodeImage(const cv::Mat& image) const {
  return EncodePng(image, png_compression_);
}

std::vector<uint8_t> DatasetWriter::EncodeDisparity(const cv::Mat& depth,
                                                    double fx_times_baseline) const {
  cv::Mat disparity(depth.size(), CV_16UC1);
  for (int row = 0; row < depth.rows; ++row) {
    const float* z = depth.ptr<float>(row);
    uint16_t* out = disparity.ptr<uint16_t>(row);
    for (int col = 0; col < depth.cols; ++col) {
      const double value = z[col] > 0.0f ? std::round(256.0 * fx_times_baseline / z[col]) : 0.0;
      out[col] = static_cast<uint16_t>(std::min(value, 65535.0));
    }
  }
  return EncodePng(disparity, png_compression_);
}

void DatasetWriter::WriteImage(int camera, int64_t t_ns, const std::vector<uint8_t>& png) const {
  WriteBytes(CameraDir(camera) / "data" / ImageName(t_ns), png);
}

void DatasetWriter::WriteDisparity(int64_t t_ns, const std::vector<uint8_t>& png) const {
  WriteBytes(CameraDir(0) / "depth" / ImageName(t_ns), png);
}

void DatasetWriter::WriteCameraTable(int camera, const std::vector<int64_t>& stamps) const {
  core::AtomicFileWriter file(CameraDir(camera) / "data.csv");
  file.stream() << "#timestamp [ns],filename\n";
  for (const int64_t t_ns : stamps) file.stream() << t_ns << ',' << ImageName(t_ns) << '\n';
  file.Commit();
}

void DatasetWriter::WriteCameraCalibration(int camera,
                                           const core::CameraCalibration& calibration) const {
  core::WriteCameraYaml(CameraDir(camera) / "sensor.yaml", calibration);
}

void DatasetWriter::WriteImu(const core::ImuCalibration& calibration,
                             const std::vector<core::ImuSample>& samples) const {
  core::WriteImuYaml(mav0_dir_ / "imu0" / "sensor.yaml", calibration);
  core::AtomicFileWriter file(mav0_dir_ / "imu0" / "data.csv");
  file.stream() << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],"
                   "w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  std::string line;
  for (const core::ImuSample& s : samples) {
    line = std::to_string(s.t_ns);
    AppendNumbers(&line,
                  {s.gyro.x(), s.gyro.y(), s.gyro.z(), s.accel.x(), s.accel.y(), s.accel.z()});
    file.stream() << line << '\n';
  }
  file.Commit();
}

void DatasetWriter::WriteGroundTruth(const std::vector<core::GroundTruthState>& states) const {
  core::AtomicFileWriter file(mav0_dir_ / "state_groundtruth_estimate0" / "data.csv");
  file.stream() << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
                   "q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], "
                   "v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
                   "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
                   "b_a_RS_S_z [m s^-2]\n";
  std::string line;
  for (const core::GroundTruthState& s : states) {
    const Eigen::Vector3d& p = s.T_world_body.translation();
    Eigen::Quaterniond q = s.T_world_body.quaternion();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one hemisphere, as EuRoC
    line = std::to_string(s.t_ns);
    AppendNumbers(&line, {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), s.v_world.x(),
                          s.v_world.y(), s.v_world.z(), s.gyro_bias.x(), s.gyro_bias.y(),
                          s.gyro_bias.z(), s.accel_bias.x(), s.accel_bias.y(), s.accel_bias.z()});
    file.stream() << line << '\n';
  }
  file.Commit();
}

}  // namespace perch::sim
