#pragma once
// Relative-pose factors: one per measurement between two keyframes in the graph, with the
// config section and factor source of its producer (ICP: factors.icp, source "icp"). A loop
// closure whose `from` keyframe left the window is held at the measurement's T_world_from.
// Counters: rejected_relative_poses (unknown keyframe, not finite, bad information, a loop
// closure without T_world_from) and fixed_from_relative_poses.

#include <memory>

#include "backend/pose_constraints.h"

namespace perch::backend {

std::unique_ptr<PoseConstraintBuilder> MakeRelativePoseFactors(const FactorsConfig& factors,
                                                               FactorGraph* graph,
                                                               HealthCounters* counters);
void EncodeRelativePoses(const KeyframeInput& input, core::ByteWriter* writer);
void DecodeRelativePoses(core::ByteReader* reader, KeyframeInput* input);

}  // namespace perch::backend
