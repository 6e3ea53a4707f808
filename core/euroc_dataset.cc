#include "core/euroc_dataset.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <system_error>
#include <tuple>
#include <utility>

#include "core/error.h"
#include "core/sensor_yaml.h"
#include "core/time.h"

namespace perch::core {
namespace {

std::string Quoted(std::string_view text) { return "'" + std::string(text) + "'"; }

// Milliseconds in shortest form ("2", "12.5") for messages.
std::string Milliseconds(int64_t ns) {
  char buffer[32];
  const auto result =
      std::to_chars(buffer, buffer + sizeof(buffer), static_cast<double>(ns) * 1e-6);
  return std::string(buffer, result.ptr) + " ms";
}

int64_t Median(std::vector<int64_t> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

bool IsLongGap(int64_t gap_ns, int64_t nominal_period_ns) {
  return 2 * gap_ns > 3 * nominal_period_ns;
}

}  // namespace

CameraCsvReader::CameraCsvReader(const std::filesystem::path& camera_dir, bool check_image_files)
    : data_dir_(camera_dir / "data"),
      check_image_files_(check_image_files),
      reader_(camera_dir / "data.csv"),
      rejects_(reader_.path().string()) {}

bool CameraCsvReader::Next(int64_t* t_ns, std::filesystem::path* image_path) {
  while (reader_.Next()) {
    const auto& fields = reader_.fields();
    if (fields.size() != 2) {
      rejects_.Reject(RejectKind::kColumnCount, reader_.Location(), "wrong column count",
                      "2 columns", std::to_string(fields.size()));
      continue;
    }
    int64_t t = 0;
    if (!ReadTimestampField(reader_, &order_, &rejects_, &t)) continue;
    if (!CheckPath(fields[1], image_path)) continue;
    *t_ns = t;
    rejects_.Accept();
    return true;
  }
  return false;
}

bool CameraCsvReader::CheckPath(std::string_view field, std::filesystem::path* image_path) {
  const std::filesystem::path name{std::string(field)};
  if (name.empty()) {
    rejects_.Reject(RejectKind::kMissingFile, reader_.Location(), "empty image file name",
                    "a file name", "''");
    return false;
  }
  if (name.has_root_path()) {
    rejects_.Reject(RejectKind::kPathOutsideDataset, reader_.Location(), "absolute image path",
                    "a path relative to " + data_dir_.string(), Quoted(field));
    return false;
  }
  const std::filesystem::path normal = name.lexically_normal();
  if (normal == "." || *normal.begin() == "..") {
    rejects_.Reject(RejectKind::kPathOutsideDataset, reader_.Location(),
                    "image path leaves the data folder", "a path inside " + data_dir_.string(),
                    Quoted(field));
    return false;
  }
  *image_path = data_dir_ / normal;
  std::error_code error;
  if (check_image_files_ && !std::filesystem::is_regular_file(*image_path, error)) {
    rejects_.Reject(RejectKind::kMissingFile, reader_.Location(), "missing image file",
                    "an existing file", Quoted(image_path->string()));
    return false;
  }
  return true;
}

StereoFrameReader::StereoFrameReader(const std::filesystem::path& mav0_dir,
                                     const EurocReadOptions& options)
    : tolerance_ns_(options.stereo_pair_tolerance_ns),
      left_(mav0_dir / "cam0", options.check_image_files),
      right_(mav0_dir / "cam1", options.check_image_files) {}

bool StereoFrameReader::Next(StereoFrame* frame) {
  if (!started_) {
    has_left_ = left_.Next(&left_t_ns_, &left_path_);
    has_right_ = right_.Next(&right_t_ns_, &right_path_);
    started_ = true;
  }
  while (has_left_ && has_right_) {
    const int64_t left_minus_right_ns = left_t_ns_ - right_t_ns_;
    if (std::abs(left_minus_right_ns) <= tolerance_ns_) {
      frame->t_ns = left_t_ns_;
      frame->t_right_ns = right_t_ns_;
      frame->left_path = left_path_;
      frame->right_path = right_path_;
      pair_rejects_.Accept();
      has_left_ = left_.Next(&left_t_ns_, &left_path_);
      has_right_ = right_.Next(&right_t_ns_, &right_path_);
      return true;
    }
    // Both tables are sorted, so the earlier frame can no longer find a partner.
    if (left_minus_right_ns < 0) {
      RejectLeft("next cam1 frame " + Milliseconds(-left_minus_right_ns) + " later");
      has_left_ = left_.Next(&left_t_ns_, &left_path_);
    } else {
      RejectRight("next cam0 frame " + Milliseconds(left_minus_right_ns) + " later");
      has_right_ = right_.Next(&right_t_ns_, &right_path_);
    }
  }
  DrainUnpaired();
  return false;
}

void StereoFrameReader::RejectLeft(const std::string& got) {
  ++unpaired_left_;
  pair_rejects_.Reject(RejectKind::kUnpaired, left_.Location(),
                       "unpaired cam0 frame " + std::to_string(left_t_ns_),
                       "a cam1 frame within " + Milliseconds(tolerance_ns_), got);
}

void StereoFrameReader::RejectRight(const std::string& got) {
  ++unpaired_right_;
  pair_rejects_.Reject(RejectKind::kUnpaired, right_.Location(),
                       "unpaired cam1 frame " + std::to_string(right_t_ns_),
                       "a cam0 frame within " + Milliseconds(tolerance_ns_), got);
}

void StereoFrameReader::DrainUnpaired() {
  while (has_left_) {
    RejectLeft("no further cam1 frames");
    has_left_ = left_.Next(&left_t_ns_, &left_path_);
  }
  while (has_right_) {
    RejectRight("no further cam0 frames");
    has_right_ = right_.Next(&right_t_ns_, &right_path_);
  }
}

StreamStats::StreamStats(double nominal_rate_hz)
    : nominal_period_ns_(nominal_rate_hz > 0.0 ? std::llround(1e9 / nominal_rate_hz) : 0) {}

void StreamStats::Add(int64_t t_ns) {
  if (count_ == 0) {
    first_t_ns_ = t_ns;
  } else {
    const int64_t gap_ns = t_ns - last_t_ns_;
    largest_gap_ns_ = std::max(largest_gap_ns_, gap_ns);
    if (nominal_period_ns_ > 0) {
      long_gaps_ += IsLongGap(gap_ns, nominal_period_ns_) ? 1 : 0;
    } else {
      early_gaps_.push_back(gap_ns);
      if (early_gaps_.size() == kPeriodSamples) {
        nominal_period_ns_ = Median(early_gaps_);
        long_gaps_ = LongGaps();
        early_gaps_ = {};
      }
    }
  }
  last_t_ns_ = t_ns;
  ++count_;
}

double StreamStats::MeanRateHz() const {
  if (count_ < 2 || duration_ns() <= 0) return 0.0;
  return static_cast<double>(count_ - 1) / NsToSeconds(duration_ns());
}

int64_t StreamStats::NominalPeriodNs() const {
  if (nominal_period_ns_ > 0 || early_gaps_.empty()) return nominal_period_ns_;
  return Median(early_gaps_);
}

size_t StreamStats::LongGaps() const {
  if (early_gaps_.empty()) return long_gaps_;
  const int64_t period_ns = NominalPeriodNs();
  return static_cast<size_t>(std::count_if(early_gaps_.begin(), early_gaps_.end(),
                                           [&](int64_t gap) { return IsLongGap(gap, period_ns); }));
}

void EurocSummary::Enforce(const EurocReadOptions& options) const {
  std::string failures;
  bool one_camera_empty = false;
  for (const auto& [camera, other] :
       {std::pair{&cam0_rejects, &cam1_rejects}, std::pair{&cam1_rejects, &cam0_rejects}}) {
    if (camera->accepted() > 0 || other->accepted() == 0) continue;
    one_camera_empty = true;
    failures += (failures.empty() ? "" : "\n") + camera->Summary() + "; no usable frame, but " +
                other->name() + " has " + std::to_string(other->accepted());
  }
  for (const RowRejects* table :
       {&cam0_rejects, &cam1_rejects, &stereo_rejects, &imu_rejects, &ground_truth_rejects}) {
    if (one_camera_empty && table == &stereo_rejects) continue;
    try {
      table->Enforce(options.max_rejected_fraction, options.strict);
    } catch (const InputError& e) {
      failures += (failures.empty() ? "" : "\n") + std::string(e.what());
    }
  }
  if (!failures.empty()) throw InputError(failures);
}

std::vector<std::string> RateWarnings(const EurocSummary& summary,
                                      const StereoRigCalibration& calibration) {
  constexpr double kMaxRatio = 3.0;
  std::vector<std::string> warnings;
  const std::tuple<const char*, const StreamStats*, double> streams[] = {
      {"cam0", &summary.cam0, calibration.left.rate_hz},
      {"cam1", &summary.cam1, calibration.right.rate_hz},
      {"imu0", &summary.imu, calibration.imu.rate_hz}};
  for (const auto& [name, stats, rate_hz] : streams) {
    const double mean_hz = stats->MeanRateHz();
    if (mean_hz <= 0.0 || rate_hz <= 0.0) continue;
    if (mean_hz <= kMaxRatio * rate_hz && mean_hz * kMaxRatio >= rate_hz) continue;
    char text[256];
    std::snprintf(text, sizeof(text),
                  "%s: mean rate %.3f Hz, but its sensor.yaml says %g Hz: are the timestamps in "
                  "nanoseconds? (microseconds read as nanoseconds give 1000x the rate)",
                  name, mean_hz, rate_hz);
    warnings.push_back(text);
  }
  return warnings;
}

EurocDataset::EurocDataset(const std::filesystem::path& dir, EurocReadOptions options)
    : options_(options) {
  if (options_.stereo_pair_tolerance_ns < 0 || !(options_.max_rejected_fraction >= 0.0) ||
      options_.max_rejected_fraction > 1.0) {
    throw std::invalid_argument(
        "EurocReadOptions: tolerance must be >= 0 and the rejected "
        "fraction in [0, 1]");
  }
  if (!std::filesystem::is_directory(dir)) {
    throw InputError(dir.string() + ": no such dataset folder");
  }
  mav0_dir_ = std::filesystem::is_directory(dir / "mav0") ? dir / "mav0" : dir;
  for (const char* sensor : {"cam0", "cam1", "imu0"}) {
    for (const char* file : {"sensor.yaml", "data.csv"}) {
      if (std::filesystem::is_regular_file(mav0_dir_ / sensor / file)) continue;
      throw InputError(mav0_dir_.string() +
                       ": not an EuRoC dataset (expected cam0, cam1 and imu0 folders with "
                       "sensor.yaml and data.csv; missing " +
                       sensor + "/" + file + ")");
    }
  }
  calibration_.left = ReadCameraYaml(mav0_dir_ / "cam0" / "sensor.yaml", "cam0");
  calibration_.right = ReadCameraYaml(mav0_dir_ / "cam1" / "sensor.yaml", "cam1");
  calibration_.imu = ReadImuYaml(mav0_dir_ / "imu0" / "sensor.yaml");
  ground_truth_csv_ = FindGroundTruthCsv(mav0_dir_);
}

GroundTruthCsvReader EurocDataset::ReadGroundTruth() const {
  if (!has_ground_truth()) {
    throw InputError(mav0_dir_.string() +
                     ": no ground truth (expected state_groundtruth_estimate0, vicon0 or "
                     "leica0 with data.csv)");
  }
  return GroundTruthCsvReader(ground_truth_csv_);
}

EurocSummary EurocDataset::Summarize() const {
  EurocSummary summary;
  int64_t t_ns = 0;
  std::filesystem::path image_path;

  summary.cam0 = StreamStats(calibration_.left.rate_hz);
  CameraCsvReader cam0(mav0_dir_ / "cam0", options_.check_image_files);
  while (cam0.Next(&t_ns, &image_path)) summary.cam0.Add(t_ns);
  summary.cam0_rejects = cam0.rejects();

  summary.cam1 = StreamStats(calibration_.right.rate_hz);
  CameraCsvReader cam1(mav0_dir_ / "cam1", options_.check_image_files);
  while (cam1.Next(&t_ns, &image_path)) summary.cam1.Add(t_ns);
  summary.cam1_rejects = cam1.rejects();

  summary.stereo = StreamStats(calibration_.left.rate_hz);
  StereoFrameReader stereo = ReadStereo();
  StereoFrame frame;
  while (stereo.Next(&frame)) summary.stereo.Add(frame.t_ns);
  summary.stereo_rejects = stereo.pair_rejects();
  summary.unpaired_left = stereo.unpaired_left();
  summary.unpaired_right = stereo.unpaired_right();

  summary.imu = StreamStats(calibration_.imu.rate_hz);
  ImuCsvReader imu = ReadImu();
  ImuSample sample;
  while (imu.Next(&sample)) summary.imu.Add(sample.t_ns);
  summary.imu_rejects = imu.rejects();

  if (has_ground_truth()) {
    summary.ground_truth_csv = ground_truth_csv_;
    GroundTruthCsvReader ground_truth = ReadGroundTruth();
    GroundTruthState state;
    while (ground_truth.Next(&state)) summary.ground_truth.Add(state.t_ns);
    summary.ground_truth_rejects = ground_truth.rejects();
    summary.ground_truth_layout = ground_truth.layout();
  }
  return summary;
}

}  // namespace perch::core
