#include "core/trajectory_io.h"

#include <cctype>
#include <charconv>
#include <cstdio>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/euroc_streams.h"
#include "core/time.h"

namespace perch::core {
namespace {

bool HasCsvExtension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension == ".csv";
}

// Accepts a quaternion that can be normalized; SE3d normalizes it.
bool CheckQuaternion(const CsvReader& reader, const Eigen::Quaterniond& q, RowRejects* rejects) {
  if (q.norm() >= 1e-6) return true;
  rejects->Reject(RejectKind::kBadNumber, reader.Location(), "zero quaternion", "a unit quaternion",
                  "norm " + std::to_string(q.norm()));
  return false;
}

void ReadTum(const std::filesystem::path& path, LoadedTrajectory* out) {
  CsvReader reader(path, Delimiter::kWhitespace);
  std::vector<double> v;
  TimeOrder order;
  while (reader.Next()) {
    if (!ReadNumericRow(reader, 8, 1, &v, &out->rejects)) continue;
    const std::string_view time_field = reader.fields().front();
    int64_t t_ns = 0;
    const ParseStatus status = ParseSecondsToNs(time_field, &t_ns);
    if (status != ParseStatus::kOk) {
      out->rejects.Reject(
          status == ParseStatus::kNonFinite ? RejectKind::kNonFinite : RejectKind::kBadNumber,
          reader.Location(), "bad timestamp in column 1", "a time in seconds",
          "'" + std::string(time_field) + "'");
      continue;
    }
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (!CheckQuaternion(reader, q, &out->rejects)) continue;
    if (!CheckIncreasingTime(reader, t_ns, &order, &out->rejects)) continue;
    out->poses.push_back({t_ns, SE3d(q, Eigen::Vector3d(v[1], v[2], v[3]))});
    out->rejects.Accept();
  }
}

void ReadEuroc(const std::filesystem::path& path, LoadedTrajectory* out) {
  GroundTruthCsvReader reader(path);
  GroundTruthState state;
  while (reader.Next(&state)) out->poses.push_back({state.t_ns, state.T_world_body});
  out->has_rotation = reader.layout() != GroundTruthLayout::kPosition;
  out->rejects = reader.rejects();
}

void ReadKitti(const std::filesystem::path& path, LoadedTrajectory* out) {
  CsvReader reader(path, Delimiter::kWhitespace);
  std::vector<double> v;
  // The row number is the pose's identity (poses of two KITTI files correspond by row),
  // so rejected rows still advance it.
  int64_t row = -1;
  while (reader.Next()) {
    ++row;
    if (!ReadNumericRow(reader, 12, 0, &v, &out->rejects)) continue;
    const Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> T(v.data());
    out->poses.push_back({row, SE3d::FromMatrix3x4(T)});
    out->rejects.Accept();
  }
  out->has_timestamps = false;
}

void AppendDouble(double value, std::string* line) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  line->append(buffer, result.ptr);
}

}  // namespace

const char* TrajectoryFormatName(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kAuto:
      return "auto";
    case TrajectoryFormat::kTum:
      return "tum";
    case TrajectoryFormat::kEuroc:
      return "euroc";
    case TrajectoryFormat::kKitti:
      return "kitti";
  }
  return "unknown";
}

TrajectoryFormat DetectTrajectoryFormat(const std::filesystem::path& path) {
  if (HasCsvExtension(path)) return TrajectoryFormat::kEuroc;
  CsvReader reader(path, Delimiter::kWhitespace);
  if (!reader.Next()) {
    throw InputError(path.string() + ": cannot detect the trajectory format: no data rows");
  }
  const auto& fields = reader.fields();
  for (const std::string_view field : fields) {
    if (field.find(',') != std::string_view::npos) return TrajectoryFormat::kEuroc;
  }
  if (fields.size() == 12) return TrajectoryFormat::kKitti;
  if (fields.size() == 8) return TrajectoryFormat::kTum;
  throw InputError(reader.Location() +
                   ": cannot detect the trajectory format (expected 8 columns for TUM, 12 for "
                   "KITTI or commas for EuRoC, got " +
                   std::to_string(fields.size()) + " columns)");
}

LoadedTrajectory ReadTrajectory(const std::filesystem::path& path,
                                const TrajectoryReadOptions& options) {
  LoadedTrajectory out;
  out.format =
      options.format == TrajectoryFormat::kAuto ? DetectTrajectoryFormat(path) : options.format;
  out.rejects = RowRejects(path.string());
  switch (out.format) {
    case TrajectoryFormat::kTum:
      ReadTum(path, &out);
      break;
    case TrajectoryFormat::kEuroc:
      ReadEuroc(path, &out);
      break;
    case TrajectoryFormat::kKitti:
      ReadKitti(path, &out);
      break;
    case TrajectoryFormat::kAuto:
      break;
  }
  out.rejects.Enforce(options.max_rejected_fraction, options.strict);
  if (out.poses.empty()) {
    throw InputError(path.string() + ": no poses (read as " + TrajectoryFormatName(out.format) +
                     "; " + out.rejects.Summary() + ")");
  }
  return out;
}

void WriteTumTrajectory(const std::filesystem::path& path, const Trajectory& trajectory) {
  std::string text = "# timestamp[s] x y z qx qy qz qw\n";
  std::string line;
  for (const StampedPose& pose : trajectory) {
    // Integer arithmetic keeps all 19 digits of an epoch timestamp in ns.
    const int64_t abs_ns = pose.t_ns < 0 ? -pose.t_ns : pose.t_ns;
    char time[48];
    std::snprintf(time, sizeof(time), "%s%lld.%09lld", pose.t_ns < 0 ? "-" : "",
                  static_cast<long long>(abs_ns / kNsPerSecond),
                  static_cast<long long>(abs_ns % kNsPerSecond));
    line = time;
    const Eigen::Vector3d& p = pose.T_world_body.translation();
    const Eigen::Quaterniond& q = pose.T_world_body.quaternion();
    for (const double value : {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()}) {
      line += ' ';
      AppendDouble(value, &line);
    }
    text += line;
    text += '\n';
  }
  WriteFileAtomic(path, text);
}

}  // namespace perch::core
