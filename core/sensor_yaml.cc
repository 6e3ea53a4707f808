#include "core/sensor_yaml.h"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/input_file.h"

namespace perch::core {
namespace {

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a map";
    default:
      return "nothing";
  }
}

// One parsed sensor.yaml; every accessor names the file, the node position and the key.
class SensorYaml {
 public:
  explicit SensorYaml(std::filesystem::path path) : path_(std::move(path)) {
    std::ifstream stream = OpenInputFile(path_);
    try {
      root_ = YAML::Load(stream);
    } catch (const YAML::ParserException& e) {
      throw InputError(Where(e.mark) + "invalid YAML: " + e.msg);
    }
    if (!root_.IsMap()) {
      throw InputError(path_.string() + ": expected a map of sensor keys, got " + Describe(root_));
    }
  }

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& key,
                         const std::string& message) const {
    throw InputError(Where(at.Mark()) + key + ": " + message);
  }

  // A key of `map` (named `key_path` in messages); missing keys point at the map.
  YAML::Node Require(const YAML::Node& map, const std::string& key,
                     const std::string& key_path) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined() || node.IsNull()) Fail(map, key_path, "missing key");
    return node;
  }
  YAML::Node Require(const std::string& key) const { return Require(root_, key, key); }
  bool Has(const std::string& key) const { return root_[key].IsDefined(); }

  double Finite(const YAML::Node& node, const std::string& key) const {
    double value = 0.0;
    if (!node.IsScalar() || !YAML::convert<double>::decode(node, value)) {
      Fail(node, key, "expected a number, got " + Describe(node));
    }
    if (!std::isfinite(value)) Fail(node, key, "expected a finite number, got " + Describe(node));
    return value;
  }

  double Positive(const std::string& key) const {
    const YAML::Node node = Require(key);
    const double value = Finite(node, key);
    if (value <= 0.0) Fail(node, key, "expected a positive number, got " + Describe(node));
    return value;
  }

  int PositiveInt(const YAML::Node& node, const std::string& key) const {
    int value = 0;
    if (!node.IsScalar() || !YAML::convert<int>::decode(node, value) || value <= 0) {
      Fail(node, key, "expected a positive integer, got " + Describe(node));
    }
    return value;
  }

  YAML::Node Sequence(const YAML::Node& node, const std::string& key, size_t size) const {
    const std::string expected = "expected a sequence of " + std::to_string(size) + " values";
    if (!node.IsSequence()) Fail(node, key, expected + ", got " + Describe(node));
    if (node.size() != size) Fail(node, key, expected + ", got " + std::to_string(node.size()));
    return node;
  }

  std::vector<double> Numbers(const std::string& key, size_t size) const {
    const YAML::Node node = Sequence(Require(key), key, size);
    std::vector<double> values;
    for (const YAML::Node& element : node) values.push_back(Finite(element, key));
    return values;
  }

  std::string String(const std::string& key) const {
    const YAML::Node node = Require(key);
    if (!node.IsScalar()) Fail(node, key, "expected a string, got " + Describe(node));
    return node.Scalar();
  }

  // `sensor_type` is optional, but when present it catches an IMU file passed as a camera.
  void CheckSensorType(const std::string& expected) const {
    const YAML::Node node = root_["sensor_type"];
    if (!node.IsDefined()) return;
    if (!node.IsScalar() || node.Scalar() != expected) {
      Fail(node, "sensor_type", "expected " + expected + ", got " + Describe(node));
    }
  }

  // T_BS: {rows: 4, cols: 4, data: [16 numbers, row-major]}, a rigid transform.
  SE3d Transform() const {
    const YAML::Node map = Require("T_BS");
    if (!map.IsMap())
      Fail(map, "T_BS", "expected a map with rows, cols and data, got " + Describe(map));
    for (const char* dim : {"rows", "cols"}) {
      const std::string key = std::string("T_BS.") + dim;
      const YAML::Node node = Require(map, dim, key);
      if (PositiveInt(node, key) != 4) Fail(node, key, "expected 4, got " + Describe(node));
    }
    const YAML::Node data = Sequence(Require(map, "data", "T_BS.data"), "T_BS.data", 16);
    Eigen::Matrix4d T;
    for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = Finite(data[i], "T_BS.data");
    if (!T.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-12)) {
      Fail(data, "T_BS.data", "last row must be [0, 0, 0, 1]");
    }
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    const double deviation =
        (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (deviation > kRigidTransformTolerance || R.determinant() <= 0.0) {
      std::ostringstream message;
      message << "not a rigid transform (|R^T R - I| = " << deviation
              << ", det R = " << R.determinant() << "; expected at most "
              << kRigidTransformTolerance << " and det R > 0)";
      Fail(data, "T_BS.data", message.str());
    }
    return SE3d::FromMatrix(T);
  }

 private:
  std::string Where(const YAML::Mark& mark) const {
    return path_.string() + ":" + std::to_string(mark.line + 1) + ":" +
           std::to_string(mark.column + 1) + ": ";
  }

  std::filesystem::path path_;
  YAML::Node root_;
};

DistortionModel ParseDistortionModel(const SensorYaml& yaml) {
  const std::string name = yaml.String("distortion_model");
  if (name == "radial-tangential" || name == "radtan") return DistortionModel::kRadialTangential;
  if (name == "equidistant" || name == "equi" || name == "fisheye")
    return DistortionModel::kEquidistant;
  if (name == "none") return DistortionModel::kNone;
  yaml.Fail(yaml.Require("distortion_model"), "distortion_model",
            "unsupported distortion model '" + name +
                "' (expected radial-tangential, radtan, equidistant, equi, fisheye or none)");
}

const char* DistortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kRadialTangential:
      return "radial-tangential";
    case DistortionModel::kEquidistant:
      return "equidistant";
    case DistortionModel::kNone:
      break;
  }
  return "none";
}

// Shortest text that reads back as the same double.
std::string Number(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string NumberList(const std::vector<double>& values) {
  std::string text = "[";
  for (size_t i = 0; i < values.size(); ++i) text += (i == 0 ? "" : ", ") + Number(values[i]);
  return text + "]";
}

void WriteHeader(std::ostream& out, const char* sensor_type, const std::string& comment,
                 const SE3d& T_body_sensor) {
  out << "%YAML:1.0\n# General sensor definitions.\nsensor_type: " << sensor_type
      << "\ncomment: " << comment << "\n\n# Sensor extrinsics wrt. the body-frame.\n"
      << "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  const Eigen::Matrix4d T = T_body_sensor.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      out << Number(T(r, c)) << (r == 3 && c == 3 ? "]\n" : c == 3 ? ",\n         " : ", ");
    }
  }
}

}  // namespace

CameraCalibration ReadCameraYaml(const std::filesystem::path& path, const std::string& name) {
  const SensorYaml yaml(path);
  yaml.CheckSensorType("camera");
  CameraCalibration camera;
  camera.name = name;
  camera.T_body_cam = yaml.Transform();
  camera.rate_hz = yaml.Positive("rate_hz");

  const YAML::Node resolution = yaml.Sequence(yaml.Require("resolution"), "resolution", 2);
  camera.width = yaml.PositiveInt(resolution[0], "resolution");
  camera.height = yaml.PositiveInt(resolution[1], "resolution");

  const std::string model = yaml.String("camera_model");
  if (model != "pinhole") {
    yaml.Fail(yaml.Require("camera_model"), "camera_model",
              "unsupported camera model '" + model + "' (expected pinhole)");
  }
  const std::vector<double> intrinsics = yaml.Numbers("intrinsics", 4);
  for (int i = 0; i < 2; ++i) {
    if (intrinsics[i] <= 0.0) {
      yaml.Fail(yaml.Require("intrinsics")[i], "intrinsics",
                "expected positive focal lengths fu, fv, got " + Number(intrinsics[i]));
    }
  }
  camera.fx = intrinsics[0];
  camera.fy = intrinsics[1];
  camera.cx = intrinsics[2];
  camera.cy = intrinsics[3];

  camera.distortion_model = ParseDistortionModel(yaml);
  if (camera.distortion_model != DistortionModel::kNone) {
    camera.distortion = yaml.Numbers("distortion_coefficients", 4);
  } else if (yaml.Has("distortion_coefficients")) {
    // Coefficients under "none" are allowed (EuRoC writers always emit four) but must be
    // zero; anything else would be silently dropped.
    const std::vector<double> coefficients = yaml.Numbers("distortion_coefficients", 4);
    for (double c : coefficients) {
      if (c != 0.0) {
        yaml.Fail(yaml.Require("distortion_coefficients"), "distortion_coefficients",
                  "expected zeros for distortion_model none, got " + NumberList(coefficients));
      }
    }
  }
  return camera;
}

ImuCalibration ReadImuYaml(const std::filesystem::path& path) {
  const SensorYaml yaml(path);
  yaml.CheckSensorType("imu");
  ImuCalibration imu;
  imu.T_body_imu = yaml.Transform();
  imu.rate_hz = yaml.Positive("rate_hz");
  imu.gyro_noise_density = yaml.Positive("gyroscope_noise_density");
  imu.gyro_random_walk = yaml.Positive("gyroscope_random_walk");
  imu.accel_noise_density = yaml.Positive("accelerometer_noise_density");
  imu.accel_random_walk = yaml.Positive("accelerometer_random_walk");
  return imu;
}

void WriteCameraYaml(const std::filesystem::path& path, const CameraCalibration& camera) {
  std::ostringstream out;
  WriteHeader(out, "camera", camera.name + " (written by perch)", camera.T_body_cam);
  // EuRoC readers expect four coefficients even without distortion.
  const std::vector<double> coefficients = camera.distortion_model == DistortionModel::kNone
                                               ? std::vector<double>(4, 0.0)
                                               : camera.distortion;
  out << "\n# Camera specific definitions.\nrate_hz: " << Number(camera.rate_hz)
      << "\nresolution: [" << camera.width << ", " << camera.height
      << "]\ncamera_model: pinhole\nintrinsics: "
      << NumberList({camera.fx, camera.fy, camera.cx, camera.cy})
      << " #fu, fv, cu, cv\ndistortion_model: " << DistortionModelName(camera.distortion_model)
      << "\ndistortion_coefficients: " << NumberList(coefficients) << "\n";
  WriteFileAtomic(path, out.str());
}

void WriteImuYaml(const std::filesystem::path& path, const ImuCalibration& imu) {
  std::ostringstream out;
  WriteHeader(out, "imu", "imu0 (written by perch)", imu.T_body_imu);
  out << "rate_hz: " << Number(imu.rate_hz)
      << "\n\n# inertial sensor noise model parameters (static)\n"
      << "gyroscope_noise_density: " << Number(imu.gyro_noise_density)
      << "     # [ rad / s / sqrt(Hz) ]\ngyroscope_random_walk: " << Number(imu.gyro_random_walk)
      << "       # [ rad / s^2 / sqrt(Hz) ]\naccelerometer_noise_density: "
      << Number(imu.accel_noise_density)
      << "  # [ m / s^2 / sqrt(Hz) ]\naccelerometer_random_walk: " << Number(imu.accel_random_walk)
      << "    # [ m / s^3 / sqrt(Hz) ]\n";
  WriteFileAtomic(path, out.str());
}

}  // namespace perch::core
