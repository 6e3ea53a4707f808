// `perch landing --map MAP.ply --out DIR [--config CFG.yaml] [--trajectory FILE]
// [--truth DIR]`: evaluates an existing map cloud (world frame, z up; PLY or PCD) for
// landing and writes landing.png, landing_sites.json, landing_map.ply and the effective
// config.yaml into DIR. With --truth (a landing_truth/ folder of `perch simulate`) it also
// reports precision and recall of "safe" against the simulator's truth. Every input is
// read and checked before any output is written.

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "core/atomic_file.h"
#include "core/config.h"
#include "core/error.h"
#include "core/trajectory_io.h"
#include "landing/landing_comparison.h"
#include "landing/landing_map.h"
#include "landing/landing_output.h"
#include "mapping/ply_io.h"
#include "sim/landing_truth.h"
#include "tools/command.h"
#include "tools/map_report.h"
#include "tools/option_checks.h"
#include "tools/text_table.h"

namespace perch::tools {

namespace {

struct LandingOptions {
  std::string map_path;
  std::string config_path;
  std::vector<std::string> assignments;  // --set
  std::string out_dir;
  std::string trajectory_path;
  std::string truth_dir;
};

void PrintSummary(std::ostream& out, const landing::LandingMap& map, size_t num_points) {
  const double cell_area = map.cell_size_m * map.cell_size_m;
  out << "map: " << num_points << " points; grid " << map.num_x << " x " << map.num_y
      << " cells of " << map.cell_size_m << " m\n";
  TextTable classes({"class", "cells", "area [m^2]"}, "lrr");
  for (const landing::CellClass cls :
       {landing::CellClass::kSafe, landing::CellClass::kUnsafe, landing::CellClass::kUnknown}) {
    classes.Row({landing::CellClassName(cls), std::to_string(map.Count(cls)),
                 Format("%.1f", map.Count(cls) * cell_area)});
  }
  classes.Print(out);
  out << "reasons (cells): no data " << map.CountReason(landing::kNoData) << ", low coverage "
      << map.CountReason(landing::kLowCoverage) << ", slope " << map.CountReason(landing::kSlope)
      << ", roughness " << map.CountReason(landing::kRoughness) << ", step "
      << map.CountReason(landing::kStep) << "\n";
  if (map.sites.empty()) {
    out << "no candidate landing site\n";
    return;
  }
  TextTable sites({"rank", "x [m]", "y [m]", "z [m]", "clearance [m]", "slope [deg]",
                   "roughness [m]", "step [m]", "score"},
                  "rrrrrrrrr");
  for (size_t i = 0; i < map.sites.size(); ++i) {
    const landing::LandingSite& s = map.sites[i];
    sites.Row({std::to_string(i + 1), Format("%.2f", s.x_m), Format("%.2f", s.y_m),
               Format("%.2f", s.z_m), Format("%.2f", s.clearance_m), Format("%.2f", s.slope_deg),
               Format("%.4f", s.roughness_m), Format("%.3f", s.step_m), Format("%.3f", s.score)});
  }
  out << "candidate sites\n";
  sites.Print(out);
}

void PrintComparison(std::ostream& out, const landing::LandingComparison& c) {
  out << "against the landing truth (" << c.compared() << " truth cells compared, " << c.outside
      << " outside the map):\n"
      << "  precision of 'safe' " << Format("%.4f", c.precision) << " (" << c.false_safe
      << " unsafe cells called safe)\n"
      << "  recall " << Format("%.4f", c.recall) << ", over observed cells "
      << Format("%.4f", c.recall_observed) << ", coverage " << Format("%.4f", c.coverage) << "\n"
      << "  " << MissedSafeText(ComparisonJson(c)) << "\n";
}

int RunLanding(const LandingOptions& options) {
  landing::CloudLandingConfig config;
  if (!options.config_path.empty()) {
    config = core::LoadConfigFile<landing::CloudLandingConfig>(options.config_path);
  } else {
    config.Validate();
  }
  core::ApplyConfigAssignments(options.assignments, &config);
  const mapping::PointCloud cloud = mapping::ReadPointCloud(options.map_path);
  if (cloud.empty()) throw core::InputError(options.map_path + ": the map has no points");
  std::vector<Eigen::Vector3d> trajectory;
  if (!options.trajectory_path.empty()) {
    for (const core::StampedPose& pose : core::ReadTrajectory(options.trajectory_path).poses) {
      trajectory.push_back(pose.T_world_body.translation());
    }
  }
  std::optional<sim::LandingTruth> truth;
  if (!options.truth_dir.empty()) truth = sim::ReadLandingTruth(options.truth_dir);

  const landing::LandingMap map = landing::EvaluateLandingOnCloud(cloud, config);
  std::ostringstream out;
  PrintSummary(out, map, cloud.size());
  if (truth) PrintComparison(out, landing::CompareWithTruth(map, SafetyMaskOf(*truth)));

  const std::filesystem::path dir(options.out_dir);
  landing::WriteLandingOutputs(map, cloud, trajectory, dir);
  core::WriteFileAtomic(dir / "config.yaml",
                        "# perch landing: effective config\n" + core::ConfigToYaml(config));
  std::cout << out.str() << "wrote " << (dir / "landing.png").string() << ", "
            << (dir / "landing_sites.json").string() << ", " << (dir / "landing_map.ply").string()
            << "\n"
            << std::flush;
  return kExitOk;
}

}  // namespace

void AddLandingCommand(CLI::App& app, CommandRunner* run) {
  auto options = std::make_shared<LandingOptions>();
  CLI::App* command = app.add_subcommand(
      "landing", "Find safe landing sites in a map cloud (slope, roughness, steps, clearance)");
  command->add_option("--map", options->map_path, "map cloud, world frame with z up (.ply, .pcd)")
      ->required();
  command->add_option("--out", options->out_dir, "output folder (created if missing)")->required();
  command->add_option("--config", options->config_path,
                      "landing config (YAML, see configs/landing.yaml; default: built-in)");
  AddSetOption(command, &options->assignments);
  command->add_option("--trajectory", options->trajectory_path,
                      "trajectory to draw (TUM, EuRoC CSV or KITTI)");
  command->add_option("--truth", options->truth_dir,
                      "landing_truth/ folder of `perch simulate`, for precision and recall");
  command->callback([options, run] { *run = [options] { return RunLanding(*options); }; });
}

}  // namespace perch::tools
