#pragma once
// Output helpers shared by the commands that write a run folder (perch run, smooth,
// simulate): folder preparation, keyframe state tables, timing and health as JSON.

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "backend/health.h"
#include "backend/states.h"
#include "core/se3.h"
#include "core/trajectory.h"
#include "core/trajectory_alignment.h"
#include "tools/stage_timings.h"

namespace perch::tools {

// Refuses a non-empty folder unless `force`; with it, removes the `outputs` an earlier
// command wrote there (and nothing else). Creates the folder. Throws core::OutputError.
void PrepareOutputFolder(const std::filesystem::path& dir, bool force,
                         const std::vector<std::string>& outputs);

// keyframe_states.csv: pose, velocity, biases, stamped t_ns - time_offset_ns (the IMU's
// clock, as the trajectories; tools/pipeline.h).
std::string KeyframeStatesCsv(const std::map<int64_t, backend::KeyframeState>& states,
                              int64_t time_offset_ns);

// SE(3) alignment, unless the ground truth barely moves (under 1 m) while `estimate` spans:
// then Umeyama's rotation would be fitted to noise, and the first poses are aligned instead.
core::AlignmentMode AlignmentFor(const core::Trajectory& gt, const core::Trajectory& estimate);

nlohmann::json TimingJson(const StageTimings& timings);
nlohmann::json HealthJson(const backend::HealthCounters& health);

}  // namespace perch::tools
