#include "tools/map_report.h"

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/stereo_rectifier.h"
#include "landing/landing_output.h"
#include "mapping/elevation_grid.h"
#include "mapping/ply_io.h"
#include "tools/pipeline.h"
#include "tools/surveyed_ground.h"

namespace perch::tools {
namespace {

using Json = nlohmann::json;

// Keyframe times are frame times, which the simulator's ground truth samples exactly;
// a few ms cover real ground truth at 200 Hz.
constexpr int64_t kMaxGroundTruthDtNs = 5'000'000;

// The truth-safe (flat) cell under (x, y), if any.
std::optional<size_t> FlatTruthCell(double x, double y, const sim::LandingTruth& truth) {
  const double cell = truth.config.cell_size_m;
  const int ix = static_cast<int>(std::lround((x - truth.origin_x_m) / cell));
  const int iy = static_cast<int>(std::lround((y - truth.origin_y_m) / cell));
  if (ix < 0 || iy < 0 || ix >= truth.num_x || iy >= truth.num_y) return std::nullopt;
  const size_t index = truth.Index(ix, iy);
  if (!truth.safe[index]) return std::nullopt;
  return index;
}

// Height errors over flat ground: (count, mean, RMS) as JSON under `prefix`.
class HeightErrors {
 public:
  void Add(double dz) {
    sum_ += dz;
    sum_sq_ += dz * dz;
    ++n_;
  }
  void Write(const std::string& prefix, Json* json) const {
    (*json)[prefix + "_count"] = n_;
    (*json)[prefix + "_mean_m"] = n_ > 0 ? Json(sum_ / n_) : Json(nullptr);
    (*json)[prefix + "_rms_m"] = n_ > 0 ? Json(std::sqrt(sum_sq_ / n_)) : Json(nullptr);
  }

 private:
  double sum_ = 0.0;
  double sum_sq_ = 0.0;
  int64_t n_ = 0;
};

// Two measures of how well the map fits flat ground: the map points' heights (the
// cloud's thickness) and the elevation grid's cell means (the fused surface), each minus
// the true height of the truth cell under them.
void FlatGroundErrors(const FusedMap& map, const sim::LandingTruth& truth, Json* json) {
  HeightErrors points;
  for (const Eigen::Vector3f& p : map.points_world) {
    if (const auto cell = FlatTruthCell(p.x(), p.y(), truth))
      points.Add(p.z() - truth.height_m[*cell]);
  }
  points.Write("flat_points", json);
  HeightErrors surface;
  const mapping::ElevationGrid& grid = *map.grid;
  for (int iy = 0; iy < grid.num_y(); ++iy) {
    for (int ix = 0; ix < grid.num_x(); ++ix) {
      const mapping::ElevationCell& c = grid.cell(ix, iy);
      if (!c.observed()) continue;
      if (const auto cell = FlatTruthCell(grid.X(ix), grid.Y(iy), truth)) {
        surface.Add(c.mean_m - truth.height_m[*cell]);
      }
    }
  }
  surface.Write("flat_cells", json);
}

// The true left-camera poses every kSurveyPoseSpacingNs over the keyframes' time span: the
// views the flight's camera frames had (20 Hz), from the ground truth.
constexpr int64_t kSurveyPoseSpacingNs = 50'000'000;

std::vector<core::SE3d> TrueCameraPoses(const core::Trajectory& ground_truth,
                                        const core::Trajectory& keyframes,
                                        const core::SE3d& T_body_cam) {
  std::vector<core::SE3d> poses;
  if (keyframes.empty()) return poses;
  int64_t next_ns = keyframes.front().t_ns - kMaxGroundTruthDtNs;
  for (const core::StampedPose& pose : ground_truth) {
    if (pose.t_ns < next_ns) continue;
    if (pose.t_ns > keyframes.back().t_ns + kMaxGroundTruthDtNs) break;
    poses.push_back(pose.T_world_body * T_body_cam);
    next_ns = pose.t_ns + kSurveyPoseSpacingNs;
  }
  return poses;
}

Json EvaluateFused(const FusedMap& map, const sim::LandingTruth& truth,
                   const landing::SafetyMask& mask) {
  Json json = ComparisonJson(landing::CompareWithTruth(map.landing, mask));
  FlatGroundErrors(map, truth, &json);
  json["keyframes"] = map.keyframes;
  return json;
}

}  // namespace

landing::SafetyMask SafetyMaskOf(const sim::LandingTruth& truth) {
  landing::SafetyMask mask;
  mask.num_x = truth.num_x;
  mask.num_y = truth.num_y;
  mask.cell_size_m = truth.config.cell_size_m;
  mask.origin_x_m = truth.origin_x_m;
  mask.origin_y_m = truth.origin_y_m;
  mask.safe = truth.safe;
  return mask;
}

Json ComparisonJson(const landing::LandingComparison& c) {
  // NaN ratios (nothing to count) become null: JSON has no NaN.
  const auto ratio = [](double value) { return std::isnan(value) ? Json(nullptr) : Json(value); };
  return {{"precision", ratio(c.precision)},
          {"recall", ratio(c.recall)},
          {"recall_observed", ratio(c.recall_observed)},
          {"coverage", ratio(c.coverage)},
          {"compared_cells", c.compared()},
          {"outside_cells", c.outside},
          {"not_surveyed_cells", c.not_selected},
          {"true_safe", c.true_safe},
          {"false_safe", c.false_safe},
          {"missed_safe", c.missed_safe},
          {"true_unsafe", c.true_unsafe},
          {"unknown_truth_safe", c.unknown_truth_safe},
          {"unknown_truth_unsafe", c.unknown_truth_unsafe},
          {"missed_safe_by_reason",
           {{"no_data", c.missed_no_data},
            {"low_coverage", c.missed_low_coverage},
            {"slope", c.missed_slope},
            {"roughness", c.missed_roughness},
            {"step", c.missed_step},
            {"rejected", c.missed_rejected}}}};
}

std::string MissedSafeText(const Json& comparison) {
  std::string text = "missed safe cells by reason:";
  const char* separator = " ";
  for (const auto& [reason, count] : comparison["missed_safe_by_reason"].items()) {
    text += separator + reason + " " + count.dump();
    separator = ", ";
  }
  return text;
}

Json WriteMapOutputs(const FusedMap& map, const core::Trajectory& keyframes,
                     const std::filesystem::path& dir) {
  mapping::WritePly(dir / "map.ply", map.points_world);
  mapping::WriteElevationGrid(*map.grid, dir / "elevation");
  std::vector<Eigen::Vector3d> trajectory;
  for (const core::StampedPose& pose : keyframes)
    trajectory.push_back(pose.T_world_body.translation());
  landing::WriteLandingOutputs(map.landing, map.points_world, trajectory, dir);
  const landing::LandingMap& l = map.landing;
  const double cell_area = l.cell_size_m * l.cell_size_m;
  return {{"keyframes_fused", map.keyframes},
          {"voxels", map.points_world.size()},
          {"points_fused", map.voxel_stats.points_inserted},
          {"points_outside_extent", map.voxel_stats.points_outside_extent},
          {"points_map_full", map.voxel_stats.points_map_full},
          {"grid_cells", {l.num_x, l.num_y}},
          {"grid_cells_observed", map.grid->num_observed()},
          {"safe_area_m2", l.Count(landing::CellClass::kSafe) * cell_area},
          {"unsafe_area_m2", l.Count(landing::CellClass::kUnsafe) * cell_area},
          {"unknown_area_m2", l.Count(landing::CellClass::kUnknown) * cell_area},
          {"landing_sites", l.sites.size()}};
}

Json EvaluateMapWithTruth(const Pipeline& pipeline, const core::Trajectory& ground_truth,
                          core::AlignmentMode alignment, const sim::LandingTruth& truth) {
  const core::MatchedTrajectories matched =
      core::AssociateByTime(ground_truth, pipeline.keyframes(), kMaxGroundTruthDtNs);
  const core::Trajectory aligned =
      core::ApplyAlignment(core::EstimateAlignment(matched, {alignment, 0}), matched.estimate);
  std::map<int64_t, core::SE3d> estimated_cam, true_cam;
  for (size_t i = 0; i < matched.estimate.size(); ++i) {
    const int64_t t_ns = matched.estimate[i].t_ns;
    estimated_cam[t_ns] = aligned[i].T_world_body * pipeline.T_body_cam();
    true_cam[t_ns] = matched.ground_truth[i].T_world_body * pipeline.T_body_cam();
  }
  const PipelineConfig& config = pipeline.config();
  const FusedMap estimated =
      FuseKeyframeClouds(pipeline.keyframe_clouds(), estimated_cam, config.mapping, config.landing);
  const FusedMap truly =
      FuseKeyframeClouds(pipeline.keyframe_clouds(), true_cam, config.mapping, config.landing);
  const core::StereoRectifier& rectifier = pipeline.rectifier();
  landing::SafetyMask mask = SafetyMaskOf(truth);
  mask.compared = SurveyedCells(
      truth, TrueCameraPoses(ground_truth, pipeline.keyframes(), pipeline.T_body_cam()),
      {rectifier.width(), rectifier.height(), rectifier.fx(), rectifier.fy(), rectifier.cx(),
       rectifier.cy(), rectifier.baseline_m()});
  return {{"estimated_poses", EvaluateFused(estimated, truth, mask)},
          {"true_poses", EvaluateFused(truly, truth, mask)}};
}

}  // namespace perch::tools
