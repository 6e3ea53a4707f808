#pragma once
// Streaming readers for EuRoC/ASL tables: imu0/data.csv and the ground-truth folders
// (state_groundtruth_estimate0, vicon0, leica0). They hold one row at a time, so memory
// does not depend on the sequence length. Bad rows are rejected and counted (see
// csv_reader.h), never repaired.

#include <filesystem>
#include <string>
#include <vector>

#include "core/csv_reader.h"
#include "core/sensor_types.h"

namespace perch::core {

// imu0/data.csv: t_ns, gyro xyz [rad/s], accel xyz [m/s^2].
class ImuCsvReader {
 public:
  explicit ImuCsvReader(const std::filesystem::path& csv_path);
  // Next valid sample; false at the end of the file.
  bool Next(ImuSample* sample);
  const RowRejects& rejects() const { return rejects_; }

 private:
  CsvReader reader_;
  RowRejects rejects_;
  std::vector<double> values_;
  TimeOrder order_;
};

// Ground-truth layouts, told apart by their column count.
enum class GroundTruthLayout {
  kStateEstimate,  // 17 columns: t, p, q (w first), v, gyro bias, accel bias
  kPose,           // 8 columns (vicon0): t, p, q (w first)
  kPosition,       // 4 columns (leica0): t, p
};

class GroundTruthCsvReader {
 public:
  explicit GroundTruthCsvReader(const std::filesystem::path& csv_path);
  bool Next(GroundTruthState* state);
  GroundTruthLayout layout() const { return layout_; }
  const RowRejects& rejects() const { return rejects_; }

 private:
  CsvReader reader_;
  RowRejects rejects_;
  GroundTruthLayout layout_ = GroundTruthLayout::kStateEstimate;
  bool layout_known_ = false;
  std::vector<double> values_;
  TimeOrder order_;
};

// The ground-truth CSV of an EuRoC `mav0` folder: state_groundtruth_estimate0, else vicon0,
// else leica0; empty if there is none.
std::filesystem::path FindGroundTruthCsv(const std::filesystem::path& mav0_dir);

// Parses the leading timestamp column of the current row (integer ns). Rejects the row and
// returns false when it is not an integer or does not increase.
bool ReadTimestampField(const CsvReader& reader, TimeOrder* order, RowRejects* rejects,
                        int64_t* t_ns);

}  // namespace perch::core
