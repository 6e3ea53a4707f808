#include "tools/run_outputs.h"

#include <algorithm>
#include <optional>
#include <sstream>
#include <system_error>

#include "core/csv_format.h"
#include "core/error.h"
#include "tools/text_table.h"

namespace perch::tools {

namespace fs = std::filesystem;
using Json = nlohmann::json;

void PrepareOutputFolder(const fs::path& dir, bool force, const std::vector<std::string>& outputs) {
  std::error_code error;
  if (fs::exists(dir, error)) {
    if (!fs::is_directory(dir, error)) {
      throw core::OutputError(dir.string() + " exists and is not a folder");
    }
    if (!fs::is_empty(dir, error)) {
      if (!force) {
        throw core::OutputError(dir.string() + " is not empty; use --force to overwrite it");
      }
      for (const std::string& name : outputs) {
        fs::remove_all(dir / name, error);
        if (error) {
          throw core::OutputError("cannot remove " + (dir / name).string() + ": " +
                                  error.message());
        }
      }
    }
  }
  fs::create_directories(dir, error);
  if (error) throw core::OutputError("cannot create " + dir.string() + ": " + error.message());
}

std::string KeyframeStatesCsv(const std::map<int64_t, backend::KeyframeState>& states,
                              int64_t time_offset_ns) {
  std::ostringstream out;
  out << "#timestamp [ns],tx,ty,tz,qx,qy,qz,qw,vx [m/s],vy,vz,bgx [rad/s],bgy,bgz,"
         "bax [m/s^2],bay,baz\n";
  for (const auto& [t_ns, state] : states) {
    out << t_ns - time_offset_ns << ',' << core::PoseCsv(state.T_world_body());
    for (const auto* block : {&state.velocity, &state.gyro_bias, &state.accel_bias}) {
      for (double value : *block) out << ',' << Fixed(value, 7);
    }
    out << '\n';
  }
  return out.str();
}

core::AlignmentMode AlignmentFor(const core::Trajectory& gt, const core::Trajectory& estimate) {
  constexpr double kMinExtentM = 1.0;
  std::optional<Eigen::Vector3d> first;
  double extent_m = 0.0;
  for (const core::StampedPose& pose : gt) {
    if (pose.t_ns < estimate.front().t_ns || pose.t_ns > estimate.back().t_ns) continue;
    if (!first) first = pose.T_world_body.translation();
    extent_m = std::max(extent_m, (pose.T_world_body.translation() - *first).norm());
  }
  return extent_m < kMinExtentM ? core::AlignmentMode::kOrigin : core::AlignmentMode::kSE3;
}

Json TimingJson(const StageTimings& timings) {
  Json stages = Json::array();
  for (const auto& [name, s] : timings.Summaries()) {
    stages.push_back({{"stage", name},
                      {"count", s.count},
                      {"median_ms", s.median_ms},
                      {"p95_ms", s.p95_ms},
                      {"max_ms", s.max_ms},
                      {"total_s", 1e-3 * s.total_ms}});
  }
  return stages;
}

Json HealthJson(const backend::HealthCounters& health) {
  Json json = Json::object();
  health.Visit([&json](const char* name, int64_t value) { json[name] = value; });
  return json;
}

}  // namespace perch::tools
