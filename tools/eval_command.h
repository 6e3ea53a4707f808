#pragma once
// `perch eval` as a function, for commands that evaluate what they produced (perch run).

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "core/trajectory_alignment.h"
#include "core/trajectory_io.h"
#include "core/trajectory_metrics.h"

namespace perch::tools {

struct EvalOptions {
  std::string gt_path;
  std::vector<std::string> est_paths;
  std::vector<std::string> labels;
  core::TrajectoryFormat format = core::TrajectoryFormat::kAuto;
  core::TrajectoryFormat gt_format = core::TrajectoryFormat::kAuto;
  core::AlignmentMode align = core::AlignmentMode::kSE3;
  size_t align_first_n = 0;
  double max_dt_s = 0.01;
  double offset_s = 0.0;
  core::RpeOptions rpe;
  std::vector<double> drift_lengths_m;
  std::string json_path;
  std::string plot_path;
  bool strict = false;
  double max_rejected_fraction = 0.05;
};

// Reads the trajectories, prints perch eval's tables to `out`, writes the JSON report and
// the plot when their paths are set, and returns the JSON report. Throws core::InputError
// and core::DegenerateInputError (nothing is written then).
nlohmann::json EvaluateAndReport(const EvalOptions& options, std::ostream& out);

}  // namespace perch::tools
