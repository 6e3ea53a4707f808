#pragma once
// An EuRoC/ASL dataset folder: calibration (cam0, cam1, imu0 sensor.yaml), the stereo
// image stream, the IMU stream and the ground truth. Streams are read row by row, so
// memory does not depend on the sequence length. Bad rows are rejected and counted per
// table (csv_reader.h); Summarize() makes one pass over everything so that a command can
// report, and Enforce() stop, before it produces any output.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/csv_reader.h"
#include "core/euroc_streams.h"
#include "core/sensor_types.h"

namespace perch::core {

struct EurocReadOptions {
  // Largest |t_left - t_right| of a stereo pair. EuRoC's cameras are hardware-triggered
  // and their stamps are identical; 2 ms (4 % of the 20 Hz period) also admits rigs that
  // stamp in software, and stays far below half a frame period, so the greedy merge can
  // never pair a frame with its neighbour's partner.
  int64_t stereo_pair_tolerance_ns = 2'000'000;
  // Per table: more rejected rows than this fraction is an InputError (see Enforce).
  double max_rejected_fraction = 0.05;
  // Any rejected row (or unpaired frame) is an InputError.
  bool strict = false;
  // Reject camera rows whose image file does not exist (kMissingFile).
  bool check_image_files = true;
};

// One camera's data.csv: `t_ns, filename` rows with strictly increasing integer stamps and
// file names relative to the camera's data/ folder. Absolute names and names that leave
// data/ (`..`) are rejected as kPathOutsideDataset; the check is lexical, it does not
// follow symbolic links.
class CameraCsvReader {
 public:
  // `camera_dir` is mav0/camN. Throws InputError when data.csv cannot be opened.
  CameraCsvReader(const std::filesystem::path& camera_dir, bool check_image_files);

  // Next valid frame; false at the end of the table.
  bool Next(int64_t* t_ns, std::filesystem::path* image_path);
  // "file:line" of the row returned last.
  std::string Location() const { return reader_.Location(); }
  const RowRejects& rejects() const { return rejects_; }

 private:
  bool CheckPath(std::string_view field, std::filesystem::path* image_path);

  std::filesystem::path data_dir_;
  bool check_image_files_;
  CsvReader reader_;
  RowRejects rejects_;
  TimeOrder order_;
};

// Pairs cam0 and cam1 frames by timestamp with a two-pointer merge over both sorted
// tables (never by row index), holding one pending frame per side. A frame without a
// partner within the tolerance is counted as unpaired (kUnpaired in pair_rejects()).
class StereoFrameReader {
 public:
  StereoFrameReader(const std::filesystem::path& mav0_dir, const EurocReadOptions& options);

  // Next stereo pair; false when either table is exhausted (the rest of the other one is
  // counted as unpaired).
  bool Next(StereoFrame* frame);

  const RowRejects& left_rejects() const { return left_.rejects(); }
  const RowRejects& right_rejects() const { return right_.rejects(); }
  // Accepted = pairs, rejected = unpaired frames of either side.
  const RowRejects& pair_rejects() const { return pair_rejects_; }
  size_t unpaired_left() const { return unpaired_left_; }
  size_t unpaired_right() const { return unpaired_right_; }

 private:
  void RejectLeft(const std::string& got);
  void RejectRight(const std::string& got);
  void DrainUnpaired();

  int64_t tolerance_ns_;
  CameraCsvReader left_;
  CameraCsvReader right_;
  RowRejects pair_rejects_{"stereo pairs"};
  int64_t left_t_ns_ = 0, right_t_ns_ = 0;
  std::filesystem::path left_path_, right_path_;
  bool has_left_ = false, has_right_ = false;
  bool started_ = false;
  size_t unpaired_left_ = 0;
  size_t unpaired_right_ = 0;
};

// Count, span and gaps of one timestamp stream, fed one stamp at a time. The nominal
// period comes from the sensor's rate; without one (ground truth) it is the median of
// the first kPeriodSamples gaps, which keeps memory bounded.
class StreamStats {
 public:
  static constexpr size_t kPeriodSamples = 101;

  explicit StreamStats(double nominal_rate_hz = 0.0);
  void Add(int64_t t_ns);

  size_t count() const { return count_; }
  int64_t first_t_ns() const { return first_t_ns_; }
  int64_t last_t_ns() const { return last_t_ns_; }
  int64_t duration_ns() const { return last_t_ns_ - first_t_ns_; }
  // (count - 1) / duration; 0 with fewer than two stamps.
  double MeanRateHz() const;
  int64_t largest_gap_ns() const { return largest_gap_ns_; }
  // 0 until known (no rate given and no gaps yet).
  int64_t NominalPeriodNs() const;
  // Gaps longer than 1.5 nominal periods (a dropped sample or more).
  size_t LongGaps() const;

 private:
  int64_t nominal_period_ns_ = 0;
  size_t count_ = 0;
  int64_t first_t_ns_ = 0;
  int64_t last_t_ns_ = 0;
  int64_t largest_gap_ns_ = 0;
  size_t long_gaps_ = 0;
  std::vector<int64_t> early_gaps_;  // until the nominal period is fixed
};

// Everything Summarize() learned about a dataset in one pass.
struct EurocSummary {
  StreamStats cam0, cam1, stereo, imu, ground_truth;
  RowRejects cam0_rejects, cam1_rejects, stereo_rejects, imu_rejects, ground_truth_rejects;
  size_t unpaired_left = 0;
  size_t unpaired_right = 0;
  std::filesystem::path ground_truth_csv;  // empty when the dataset has none
  GroundTruthLayout ground_truth_layout = GroundTruthLayout::kStateEstimate;

  // Throws one InputError listing every table that fails the options' limits
  // (RowRejects::Enforce), so a user sees all problems at once. A camera table without a
  // usable row while the other has some is named as such (its partner's frames are then
  // all unpaired, which is not their fault).
  void Enforce(const EurocReadOptions& options) const;
};

// One line per stream whose mean rate is off its sensor.yaml rate by more than 3x, e.g.
// stamps in microseconds (1000x the rate when read as nanoseconds); empty when all fit.
std::vector<std::string> RateWarnings(const EurocSummary& summary,
                                      const StereoRigCalibration& calibration);

class EurocDataset {
 public:
  // `dir` is the folder holding `mav0`, or `mav0` itself. Reads cam0, cam1 and imu0
  // sensor.yaml; throws InputError when a folder, table or calibration is missing or bad.
  explicit EurocDataset(const std::filesystem::path& dir, EurocReadOptions options = {});

  const std::filesystem::path& mav0_dir() const { return mav0_dir_; }
  const StereoRigCalibration& calibration() const { return calibration_; }
  const EurocReadOptions& options() const { return options_; }

  StereoFrameReader ReadStereo() const { return StereoFrameReader(mav0_dir_, options_); }
  ImuCsvReader ReadImu() const { return ImuCsvReader(mav0_dir_ / "imu0" / "data.csv"); }
  bool has_ground_truth() const { return !ground_truth_csv_.empty(); }
  const std::filesystem::path& ground_truth_csv() const { return ground_truth_csv_; }
  // Throws InputError when the dataset has no ground truth.
  GroundTruthCsvReader ReadGroundTruth() const;

  // Streams every table once (each camera, the pairing, IMU, ground truth).
  EurocSummary Summarize() const;

 private:
  std::filesystem::path mav0_dir_;
  EurocReadOptions options_;
  StereoRigCalibration calibration_;
  std::filesystem::path ground_truth_csv_;
};

}  // namespace perch::core
