// `perch eval --gt FILE --est FILE...`: absolute and relative trajectory errors and KITTI
// drift, computed as evo computes them, printed as tables and optionally written as JSON
// and a PNG figure. RPE and drift use the aligned estimate too, which only a Sim(3) scale
// changes. All inputs are read and all numbers computed before any output file is
// written, so a bad estimate never leaves a partial report behind.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/time.h"
#include "core/trajectory_alignment.h"
#include "core/trajectory_io.h"
#include "core/trajectory_metrics.h"
#include "tools/command.h"
#include "tools/eval_command.h"
#include "tools/option_checks.h"
#include "tools/text_table.h"
#include "tools/trajectory_plot.h"

namespace perch::tools {
namespace {

using core::AlignmentMode;
using core::DeltaUnit;
using core::TrajectoryFormat;
using Json = nlohmann::json;

constexpr size_t kDriftStepFrames = 10;  // KITTI devkit
// Option bounds: far beyond any real flight, and far from int64 nanoseconds' overflow.
constexpr double kMaxSeconds = 1e9;
constexpr uint64_t kMaxCount = 1'000'000'000;
constexpr double kMaxLengthM = 1e9;

struct EstimateResult {
  std::string label;
  std::string path;
  core::LoadedTrajectory input;
  bool by_time = true;
  core::MatchedTrajectories matched;  // estimate aligned to the ground truth
  core::Trajectory aligned;           // every estimate pose, aligned (for the plot)
  core::AlignmentResult alignment;
  core::AbsoluteErrors ate;
  std::optional<core::RelativeErrors> rpe;  // needs ground-truth orientations
  core::DriftTable drift;
};

std::string Short(double value) { return Format("%.4g", value); }

const char* PairingName(const core::RpeOptions& rpe) {
  return rpe.all_pairs ? "all pairs" : "consecutive pairs";
}

core::MatchedTrajectories Associate(const core::LoadedTrajectory& gt, const EstimateResult& est,
                                    const EvalOptions& options) {
  if (gt.has_timestamps && est.input.has_timestamps) {
    return core::AssociateByTime(gt.poses, est.input.poses, core::SecondsToNs(options.max_dt_s),
                                 core::SecondsToNs(options.offset_s));
  }
  if (!gt.has_timestamps && !est.input.has_timestamps) {
    return core::AssociateByIndex(gt.poses, est.input.poses);
  }
  throw core::InputError("cannot pair " + est.path + " with " + options.gt_path +
                         ": one has timestamps and the other (KITTI) has none");
}

void Evaluate(const core::LoadedTrajectory& gt, const EvalOptions& options, EstimateResult* r) {
  r->by_time = gt.has_timestamps && r->input.has_timestamps;
  if (options.rpe.unit == DeltaUnit::kSeconds && !r->by_time) {
    throw core::InputError("--rpe-unit seconds needs timestamps, but " +
                           (gt.has_timestamps ? r->path : options.gt_path) + " has none (KITTI)");
  }
  r->matched = Associate(gt, *r, options);
  r->alignment = core::EstimateAlignment(r->matched, {options.align, options.align_first_n});
  r->matched.estimate = core::ApplyAlignment(r->alignment, r->matched.estimate);
  r->aligned = core::ApplyAlignment(r->alignment, r->input.poses);
  const bool with_rotation = gt.has_rotation && r->input.has_rotation;
  r->ate = core::ComputeAbsoluteErrors(r->matched, with_rotation);
  if (!with_rotation) return;
  r->rpe = core::ComputeRelativeErrors(r->matched, options.rpe);
  core::DriftOptions drift{options.drift_lengths_m, kDriftStepFrames};
  if (drift.lengths_m.empty()) {
    drift.lengths_m = core::DefaultDriftLengths(core::PathLength(r->matched.ground_truth));
  }
  r->drift = core::ComputeDrift(r->matched, drift);
}

// Reads every input and computes every number; throws before anything is written.
std::vector<EstimateResult> EvaluateAll(const core::LoadedTrajectory& gt,
                                        const EvalOptions& options) {
  core::TrajectoryReadOptions read{options.format, options.max_rejected_fraction, options.strict};
  std::vector<EstimateResult> results(options.est_paths.size());
  for (size_t i = 0; i < results.size(); ++i) {
    EstimateResult& r = results[i];
    r.path = options.est_paths[i];
    r.label =
        options.labels.empty() ? std::filesystem::path(r.path).stem().string() : options.labels[i];
    r.input = core::ReadTrajectory(r.path, read);
  }
  for (EstimateResult& r : results) {
    try {
      Evaluate(gt, options, &r);
    } catch (const core::DegenerateInputError& e) {
      throw core::DegenerateInputError("estimate '" + r.label + "' (" + r.path + "): " + e.what());
    }
  }
  return results;
}

// `rows` starts with the header; the first column left-aligned, the others right-aligned.
void PrintTable(std::ostream& out, const std::vector<std::vector<std::string>>& rows,
                const std::string& indent) {
  TextTable table(rows.front(), "l" + std::string(rows.front().size() - 1, 'r'));
  for (size_t i = 1; i < rows.size(); ++i) table.Row(rows[i]);
  table.Print(out, indent);
}

std::vector<std::string> StatsRow(const std::string& name, const core::ErrorStats& s) {
  return {name,
          std::to_string(s.count),
          Short(s.rmse),
          Short(s.mean),
          Short(s.median),
          Short(s.std),
          Short(s.min),
          Short(s.max)};
}

std::string InputSummary(const core::LoadedTrajectory& input) {
  return std::string(core::TrajectoryFormatName(input.format)) + ", " +
         std::to_string(input.poses.size()) + " poses, " +
         std::to_string(input.rejects.rejected()) + " rows rejected";
}

void PrintRejects(std::ostream& out, const core::RowRejects& rejects) {
  for (const std::string& message : rejects.messages()) out << "    rejected: " << message << "\n";
  if (rejects.rejected() > rejects.messages().size()) {
    out << "    ... " << rejects.rejected() - rejects.messages().size() << " more\n";
  }
}

std::string AlignmentText(const core::AlignmentResult& a) {
  if (a.mode == AlignmentMode::kNone) return "none";
  const Eigen::AngleAxisd rotation(a.R_gt_est);
  const Eigen::Vector3d& t = a.t_gt_est;
  return std::string(core::AlignmentModeName(a.mode)) + " from " + std::to_string(a.num_pairs) +
         " pairs: rotation " + Format("%.3f", rotation.angle() * 180.0 / M_PI) +
         " deg, translation [" + Short(t.x()) + ", " + Short(t.y()) + ", " + Short(t.z()) +
         "] m, scale " + Format("%.6f", a.scale);
}

void PrintDrift(std::ostream& out, const core::DriftTable& drift) {
  if (drift.rows.empty()) {
    out << "  drift: no sub-trajectory of the requested lengths\n";
    return;
  }
  out << "  drift (KITTI devkit: segments start every " << kDriftStepFrames << " poses)\n";
  std::vector<std::vector<std::string>> rows = {
      {"length [m]", "segments", "translation [%]", "rotation [deg/m]"}};
  for (const core::DriftRow& row : drift.rows) {
    rows.push_back({Format("%g", row.length_m), std::to_string(row.num_segments),
                    Format("%.3f", row.translation_percent),
                    Format("%.5f", row.rotation_deg_per_m)});
  }
  rows.push_back({"all", std::to_string(drift.num_segments),
                  Format("%.3f", drift.translation_percent),
                  Format("%.5f", drift.rotation_deg_per_m)});
  PrintTable(out, rows, "    ");
}

void PrintEstimate(std::ostream& out, const EstimateResult& r, const EvalOptions& options) {
  out << "\nestimate '" << r.label << "': " << r.path << " (" << InputSummary(r.input) << ")\n";
  PrintRejects(out, r.input.rejects);
  out << "  matched poses: " << r.matched.estimate.size() << " of " << r.input.poses.size();
  if (r.by_time) {
    out << " (by time: max dt " << options.max_dt_s << " s, offset " << options.offset_s << " s)\n";
  } else {
    out << " (by pose number)\n";
  }
  out << "  alignment: " << AlignmentText(r.alignment) << "\n";
  std::vector<std::vector<std::string>> rows = {
      {"", "count", "rmse", "mean", "median", "std", "min", "max"},
      StatsRow("ATE translation [m]", r.ate.translation)};
  if (!r.ate.rotation_deg.empty()) rows.push_back(StatsRow("ATE rotation [deg]", r.ate.rotation));
  if (r.rpe) {
    rows.push_back(StatsRow("RPE translation [m]", r.rpe->translation));
    rows.push_back(StatsRow("RPE rotation [deg]", r.rpe->rotation));
  }
  PrintTable(out, rows, "  ");
  if (!r.rpe) {
    out << "  RPE and drift: not computed (no orientations to compare)\n";
    return;
  }
  out << "  RPE over " << options.rpe.delta << " " << core::DeltaUnitName(options.rpe.unit) << ", "
      << PairingName(options.rpe) << "\n";
  PrintDrift(out, r.drift);
}

void PrintComparison(std::ostream& out, const std::vector<EstimateResult>& results) {
  out << "\ncomparison (rmse)\n";
  std::vector<std::vector<std::string>> rows = {{"estimate", "matched", "ATE [m]", "ATE [deg]",
                                                 "RPE [m]", "RPE [deg]", "drift [%]",
                                                 "drift [deg/m]"}};
  for (const EstimateResult& r : results) {
    const bool rotation = !r.ate.rotation_deg.empty();
    const bool drift = r.drift.num_segments > 0;
    rows.push_back({r.label, std::to_string(r.matched.estimate.size()),
                    Short(r.ate.translation.rmse), rotation ? Short(r.ate.rotation.rmse) : "-",
                    r.rpe ? Short(r.rpe->translation.rmse) : "-",
                    r.rpe ? Short(r.rpe->rotation.rmse) : "-",
                    drift ? Format("%.3f", r.drift.translation_percent) : "-",
                    drift ? Format("%.5f", r.drift.rotation_deg_per_m) : "-"});
  }
  PrintTable(out, rows, "  ");
}

Json StatsJson(const core::ErrorStats& s) {
  return {{"count", s.count}, {"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median},
          {"std", s.std},     {"min", s.min},   {"max", s.max}};
}

Json InputJson(const std::string& path, const core::LoadedTrajectory& input) {
  return {{"path", path},
          {"format", core::TrajectoryFormatName(input.format)},
          {"poses", input.poses.size()},
          {"has_timestamps", input.has_timestamps},
          {"has_rotation", input.has_rotation},
          {"rows_rejected", input.rejects.rejected()},
          {"reject_messages", input.rejects.messages()}};
}

Json AlignmentJson(const core::AlignmentResult& a) {
  Json rotation = Json::array();
  for (int row = 0; row < 3; ++row) {
    rotation.push_back({a.R_gt_est(row, 0), a.R_gt_est(row, 1), a.R_gt_est(row, 2)});
  }
  return {{"mode", core::AlignmentModeName(a.mode)},
          {"pairs", a.num_pairs},
          {"scale", a.scale},
          {"R_gt_est", rotation},
          {"t_gt_est_m", {a.t_gt_est.x(), a.t_gt_est.y(), a.t_gt_est.z()}}};
}

Json DriftJson(const core::DriftTable& drift) {
  Json rows = Json::array();
  for (const core::DriftRow& row : drift.rows) {
    rows.push_back({{"length_m", row.length_m},
                    {"segments", row.num_segments},
                    {"translation_percent", row.translation_percent},
                    {"rotation_deg_per_m", row.rotation_deg_per_m}});
  }
  return {{"step_frames", kDriftStepFrames},
          {"lengths", rows},
          {"segments", drift.num_segments},
          {"translation_percent", drift.translation_percent},
          {"rotation_deg_per_m", drift.rotation_deg_per_m}};
}

Json EstimateJson(const EstimateResult& r) {
  Json ate = {{"translation_m", StatsJson(r.ate.translation)},
              {"translation_errors_m", r.ate.translation_m},
              {"rotation_deg", nullptr}};
  std::vector<int64_t> t_ns;
  for (const core::StampedPose& pose : r.matched.ground_truth) t_ns.push_back(pose.t_ns);
  ate["t_ns"] = t_ns;
  if (!r.ate.rotation_deg.empty()) {
    ate["rotation_deg"] = StatsJson(r.ate.rotation);
    ate["rotation_errors_deg"] = r.ate.rotation_deg;
  }
  Json rpe = nullptr;
  Json drift = nullptr;
  if (r.rpe) {
    rpe = {{"pairs", r.rpe->pairs.size()},
           {"translation_m", StatsJson(r.rpe->translation)},
           {"rotation_deg", StatsJson(r.rpe->rotation)},
           {"translation_errors_m", r.rpe->translation_m},
           {"rotation_errors_deg", r.rpe->rotation_deg}};
    drift = DriftJson(r.drift);
  }
  Json json = InputJson(r.path, r.input);
  json["label"] = r.label;
  json["association"] = r.by_time ? "time" : "pose number";
  json["matched_poses"] = r.matched.estimate.size();
  json["alignment"] = AlignmentJson(r.alignment);
  json["ate"] = ate;
  json["rpe"] = rpe;
  json["drift"] = drift;
  return json;
}

Json ReportJson(const core::LoadedTrajectory& gt, const std::vector<EstimateResult>& results,
                const EvalOptions& options) {
  Json estimates = Json::array();
  for (const EstimateResult& r : results) estimates.push_back(EstimateJson(r));
  return {{"ground_truth", InputJson(options.gt_path, gt)},
          {"options",
           {{"align", core::AlignmentModeName(options.align)},
            {"align_first_n", options.align_first_n},
            {"max_dt_s", options.max_dt_s},
            {"offset_s", options.offset_s},
            {"rpe",
             {{"delta", options.rpe.delta},
              {"unit", core::DeltaUnitName(options.rpe.unit)},
              {"all_pairs", options.rpe.all_pairs},
              {"relative_tolerance", options.rpe.relative_tolerance}}},
            {"drift_lengths_m", options.drift_lengths_m},
            {"strict", options.strict},
            {"max_rejected_fraction", options.max_rejected_fraction}}},
          {"estimates", estimates}};
}

TrajectoryPlot MakePlot(const core::LoadedTrajectory& gt,
                        const std::vector<EstimateResult>& results, const EvalOptions& options) {
  // KITTI poses are camera frames (y down), so their ground plane is x-z.
  const bool kitti = gt.format == TrajectoryFormat::kKitti;
  const int second_axis = kitti ? 2 : 1;
  TrajectoryPlot plot;
  const std::filesystem::path gt_path(options.gt_path);
  // The folder too, since EuRoC ground truth is always called data.csv.
  plot.title = "perch eval: " + (gt_path.parent_path().filename() / gt_path.filename()).string() +
               " (ATE after " + core::AlignmentModeName(options.align) + " alignment)";
  plot.plane_y_label = kitti ? "z [m]" : "y [m]";
  plot.error_x_label = gt.has_timestamps ? "time [s]" : "pose number";
  const auto project = [second_axis](const core::Trajectory& poses) {
    std::vector<Eigen::Vector2d> points;
    for (const core::StampedPose& pose : poses) {
      const Eigen::Vector3d& p = pose.T_world_body.translation();
      points.emplace_back(p.x(), p(second_axis));
    }
    return points;
  };
  // The ground truth over the span the estimates cover (an excerpt's ground truth may run
  // far longer), all of it when nothing matched.
  int64_t first_ns = std::numeric_limits<int64_t>::max();
  int64_t last_ns = std::numeric_limits<int64_t>::min();
  for (const EstimateResult& r : results) {
    for (const core::StampedPose& pose : r.matched.ground_truth) {
      first_ns = std::min(first_ns, pose.t_ns);
      last_ns = std::max(last_ns, pose.t_ns);
    }
  }
  core::Trajectory shown;
  for (const core::StampedPose& pose : gt.poses) {
    if (first_ns > last_ns || (pose.t_ns >= first_ns && pose.t_ns <= last_ns)) {
      shown.push_back(pose);
    }
  }
  plot.ground_truth_m = project(shown);
  const int64_t t0_ns = gt.poses.front().t_ns;
  for (const EstimateResult& r : results) {
    PlotSeries series{r.label + " (ATE rmse " + Short(r.ate.translation.rmse) + " m)",
                      project(r.aligned),
                      {},
                      r.ate.translation_m};
    for (const core::StampedPose& pose : r.matched.ground_truth) {
      series.error_x.push_back(gt.has_timestamps ? core::NsToSeconds(pose.t_ns - t0_ns)
                                                 : static_cast<double>(pose.t_ns));
    }
    plot.estimates.push_back(std::move(series));
  }
  return plot;
}

void CheckOptions(const EvalOptions& options) {
  if (!options.labels.empty() && options.labels.size() != options.est_paths.size()) {
    throw CLI::ValidationError("--label", "got " + std::to_string(options.labels.size()) +
                                              " labels for " +
                                              std::to_string(options.est_paths.size()) +
                                              " estimates (give one per --est, or none)");
  }
  if (options.rpe.unit == DeltaUnit::kFrames &&
      options.rpe.delta != std::floor(options.rpe.delta)) {
    throw CLI::ValidationError("--rpe-delta",
                               "must be a whole number of frames, got " + Short(options.rpe.delta));
  }
}

}  // namespace

nlohmann::json EvaluateAndReport(const EvalOptions& options, std::ostream& out) {
  const core::LoadedTrajectory gt = core::ReadTrajectory(
      options.gt_path, {options.gt_format, options.max_rejected_fraction, options.strict});
  const std::vector<EstimateResult> results = EvaluateAll(gt, options);

  std::ostringstream text;
  text << "ground truth: " << options.gt_path << " (" << InputSummary(gt) << ")\n";
  PrintRejects(text, gt.rejects);
  for (const EstimateResult& r : results) PrintEstimate(text, r, options);
  if (results.size() > 1) PrintComparison(text, results);
  out << text.str() << std::flush;

  Json report = ReportJson(gt, results, options);
  if (!options.json_path.empty()) core::WriteFileAtomic(options.json_path, report.dump(2) + "\n");
  if (!options.plot_path.empty())
    WriteTrajectoryPlot(MakePlot(gt, results, options), options.plot_path);
  return report;
}

void AddEvalCommand(CLI::App& app, CommandRunner* run) {
  auto options = std::make_shared<EvalOptions>();
  const std::map<std::string, TrajectoryFormat> formats = {{"auto", TrajectoryFormat::kAuto},
                                                           {"tum", TrajectoryFormat::kTum},
                                                           {"euroc", TrajectoryFormat::kEuroc},
                                                           {"kitti", TrajectoryFormat::kKitti}};
  const std::map<std::string, AlignmentMode> modes = {{"none", AlignmentMode::kNone},
                                                      {"se3", AlignmentMode::kSE3},
                                                      {"sim3", AlignmentMode::kSim3},
                                                      {"posyaw", AlignmentMode::kPositionYaw},
                                                      {"origin", AlignmentMode::kOrigin}};
  const std::map<std::string, DeltaUnit> units = {{"frames", DeltaUnit::kFrames},
                                                  {"seconds", DeltaUnit::kSeconds},
                                                  {"meters", DeltaUnit::kMeters}};
  CLI::App* eval = app.add_subcommand(
      "eval", "Compare estimated trajectories with ground truth (ATE, RPE, drift) as evo does");
  eval->add_option("--gt", options->gt_path, "ground-truth trajectory (TUM, EuRoC CSV or KITTI)")
      ->required();
  eval->add_option("--est", options->est_paths, "estimated trajectory; repeat to compare several")
      ->required();
  eval->add_option("--label", options->labels, "name of each estimate, in --est order");
  eval->add_option("--format", options->format, "format of the estimates")
      ->transform(CLI::CheckedTransformer(formats, CLI::ignore_case).description(""))
      ->type_name("auto|tum|euroc|kitti")
      ->default_str("auto");
  eval->add_option("--gt-format", options->gt_format, "format of the ground truth")
      ->transform(CLI::CheckedTransformer(formats, CLI::ignore_case).description(""))
      ->type_name("auto|tum|euroc|kitti")
      ->default_str("auto");
  eval->add_option("--align", options->align,
                   "alignment before ATE: none, se3, sim3 (monocular), posyaw (4-DoF, VIO), origin "
                   "(first pose onto first pose)")
      ->transform(CLI::CheckedTransformer(modes, CLI::ignore_case).description(""))
      ->type_name("none|se3|sim3|posyaw|origin")
      ->default_str("se3");
  eval->add_option("--align-first", options->align_first_n,
                   "align with the first N matched poses only (0: all)")
      ->check(Count(kMaxCount))
      ->capture_default_str();
  eval->add_option("--max-dt", options->max_dt_s, "largest time difference of a matched pair [s]")
      ->check(FiniteRange(0.0, kMaxSeconds))
      ->capture_default_str();
  eval->add_option("--offset", options->offset_s, "time offset added to the estimates [s]")
      ->check(FiniteRange(-kMaxSeconds, kMaxSeconds))
      ->capture_default_str();
  eval->add_option("--rpe-delta", options->rpe.delta, "RPE pair distance, in --rpe-unit")
      ->check(PositiveFinite(kMaxCount))
      ->capture_default_str();
  eval->add_option("--rpe-unit", options->rpe.unit, "RPE delta unit: frames, seconds, meters")
      ->transform(CLI::CheckedTransformer(units, CLI::ignore_case).description(""))
      ->type_name("frames|seconds|meters")
      ->default_str("meters");
  eval->add_flag("--rpe-all-pairs", options->rpe.all_pairs,
                 "RPE over all pairs instead of consecutive, non-overlapping ones");
  eval->add_option("--drift-lengths", options->drift_lengths_m,
                   "drift sub-trajectory lengths [m], e.g. 1,2,5,10 (default: KITTI's "
                   "100..800 for paths over 800 m, else 1,2,5,10,20,50,... up to the path)")
      ->delimiter(',')
      ->check(PositiveFinite(kMaxLengthM));
  eval->add_option("--json", options->json_path, "write all numbers as JSON to this file");
  eval->add_option("--plot", options->plot_path, "write a PNG figure to this file");
  eval->add_flag("--strict", options->strict, "fail on any rejected row");
  eval->add_option("--max-rejected-fraction", options->max_rejected_fraction,
                   "largest fraction of rejected rows per file")
      ->check(FiniteRange(0.0, 1.0))
      ->capture_default_str();
  eval->callback([options, run] {
    CheckOptions(*options);
    *run = [options] {
      EvaluateAndReport(*options, std::cout);
      return kExitOk;
    };
  });
}

}  // namespace perch::tools
