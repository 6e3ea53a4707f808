#pragma once
// Map and landing reporting shared by `perch run` and `perch landing`: the output files of
// a fused map, and its evaluation against a simulated flight's landing truth.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/trajectory.h"
#include "core/trajectory_alignment.h"
#include "landing/landing_comparison.h"
#include "sim/landing_truth.h"
#include "tools/map_fusion.h"

namespace perch::tools {

class Pipeline;

landing::SafetyMask SafetyMaskOf(const sim::LandingTruth& truth);
nlohmann::json ComparisonJson(const landing::LandingComparison& comparison);
// "missed safe cells by reason: no_data 12, low_coverage 3, ..." from ComparisonJson.
std::string MissedSafeText(const nlohmann::json& comparison);

// Writes into `dir`:
//   map.ply                                           the fused voxel map (binary PLY)
//   elevation/                                        the elevation grid
//   landing.png, landing_sites.json, landing_map.ply  the landing evaluation, with the
//                                                     keyframe trajectory drawn
// and returns the map's summary for report.json.
nlohmann::json WriteMapOutputs(const FusedMap& map, const core::Trajectory& keyframes,
                               const std::filesystem::path& dir);

// The map of `pipeline` (after Finish) against the truth of a simulated flight, twice:
//   estimated_poses  keyframe clouds fused with the final estimates, aligned to the ground
//                    truth (mode `alignment`, as for the ATE), so pose and mapping errors
//                    count;
//   true_poses       the same clouds fused with the true keyframe poses: the mapping's own
//                    error, the best the poses could give.
// Each: precision and recall of "safe" (landing::CompareWithTruth) and the thickness of
// flat ground, the RMS of (point height - true cell height) over the map points on
// truth-safe cells.
nlohmann::json EvaluateMapWithTruth(const Pipeline& pipeline, const core::Trajectory& ground_truth,
                                    core::AlignmentMode alignment, const sim::LandingTruth& truth);

}  // namespace perch::tools
