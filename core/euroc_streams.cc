#include "core/euroc_streams.h"

#include "core/error.h"

namespace perch::core {
namespace {

Eigen::Vector3d Vec3(const std::vector<double>& v, size_t first) {
  return Eigen::Vector3d(v[first], v[first + 1], v[first + 2]);
}

}  // namespace

bool ReadTimestampField(const CsvReader& reader, TimeOrder* order, RowRejects* rejects,
                        int64_t* t_ns) {
  const std::string_view field = reader.fields().front();
  if (ParseInt64(field, t_ns) != ParseStatus::kOk) {
    rejects->Reject(RejectKind::kBadNumber, reader.Location(), "bad timestamp in column 1",
                    "an integer in ns", "'" + std::string(field) + "'");
    return false;
  }
  return CheckIncreasingTime(reader, *t_ns, order, rejects);
}

ImuCsvReader::ImuCsvReader(const std::filesystem::path& csv_path)
    : reader_(csv_path), rejects_(csv_path.string()) {}

bool ImuCsvReader::Next(ImuSample* sample) {
  while (reader_.Next()) {
    if (!ReadNumericRow(reader_, 7, 1, &values_, &rejects_)) continue;
    int64_t t_ns = 0;
    if (!ReadTimestampField(reader_, &order_, &rejects_, &t_ns)) continue;
    sample->t_ns = t_ns;
    sample->gyro = Vec3(values_, 1);
    sample->accel = Vec3(values_, 4);
    rejects_.Accept();
    return true;
  }
  return false;
}

GroundTruthCsvReader::GroundTruthCsvReader(const std::filesystem::path& csv_path)
    : reader_(csv_path), rejects_(csv_path.string()) {}

bool GroundTruthCsvReader::Next(GroundTruthState* state) {
  while (reader_.Next()) {
    if (!layout_known_) {
      // The first data row fixes the layout; later rows must match it.
      const size_t n = reader_.fields().size();
      if (n == 17)
        layout_ = GroundTruthLayout::kStateEstimate;
      else if (n == 8)
        layout_ = GroundTruthLayout::kPose;
      else if (n == 4)
        layout_ = GroundTruthLayout::kPosition;
      else
        throw InputError(reader_.Location() +
                         ": unknown ground-truth layout (expected 17, 8 or 4 columns, got " +
                         std::to_string(n) + ")");
      layout_known_ = true;
    }
    const size_t columns = layout_ == GroundTruthLayout::kStateEstimate ? 17
                           : layout_ == GroundTruthLayout::kPose        ? 8
                                                                        : 4;
    if (!ReadNumericRow(reader_, columns, 1, &values_, &rejects_)) continue;
    int64_t t_ns = 0;
    if (!ReadTimestampField(reader_, &order_, &rejects_, &t_ns)) continue;
    *state = GroundTruthState();
    state->t_ns = t_ns;
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    if (layout_ != GroundTruthLayout::kPosition) {
      q = Eigen::Quaterniond(values_[4], values_[5], values_[6], values_[7]);
      if (q.norm() < 1e-6) {
        rejects_.Reject(RejectKind::kBadNumber, reader_.Location(), "zero quaternion",
                        "a unit quaternion", "norm " + std::to_string(q.norm()));
        continue;
      }
    }
    state->T_world_body = SE3d(q, Vec3(values_, 1));
    state->has_rotation = layout_ != GroundTruthLayout::kPosition;
    state->has_velocity_and_biases = layout_ == GroundTruthLayout::kStateEstimate;
    if (state->has_velocity_and_biases) {
      state->v_world = Vec3(values_, 8);
      state->gyro_bias = Vec3(values_, 11);
      state->accel_bias = Vec3(values_, 14);
    }
    rejects_.Accept();
    return true;
  }
  return false;
}

std::filesystem::path FindGroundTruthCsv(const std::filesystem::path& mav0_dir) {
  for (const char* folder : {"state_groundtruth_estimate0", "vicon0", "leica0"}) {
    const std::filesystem::path csv = mav0_dir / folder / "data.csv";
    if (std::filesystem::exists(csv)) return csv;
  }
  return {};
}

}  // namespace perch::core
