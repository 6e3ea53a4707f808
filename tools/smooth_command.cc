// `perch smooth --run RUN_DIR --config PIPELINE.yaml --out DIR`: rebuilds the factor graph
// from a run's recorded keyframe measurements (RUN_DIR/measurements/, written by perch run
// with run.record_measurements; tools/recorded_measurements.h) and smooths the whole flight
// with the batch smoother, or replays the sliding window, with the config's backend section:
// any factor subset, loss, information scale or solver, without re-running the frontends.
// Writes into DIR:
//   trajectory_keyframes.tum   every keyframe's estimate (stamped in the IMU's clock)
//   keyframe_states.csv        pose, velocity, biases per keyframe
//   pose_graph.g2o             the smoothed keyframes as a g2o pose graph
//                              (tools/g2o_pose_graph.h), pose_graph_vertices.csv their stamps
//   config.yaml                the effective config
//   report.json, report.md     factor counts, solver result, health, timings, metrics
//   eval.json, eval.png        against the ground truth (--gt, or the recorded dataset's)
// With the run's own config in batch mode it reproduces the run's batch result (the same
// inputs and initial values in the same solver).

#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "backend/batch_smoother.h"
#include "backend/sliding_window_smoother.h"
#include "core/atomic_file.h"
#include "core/config.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "core/time.h"
#include "core/trajectory_io.h"
#include "tools/command.h"
#include "tools/eval_command.h"
#include "tools/g2o_pose_graph.h"
#include "tools/option_checks.h"
#include "tools/pipeline_config.h"
#include "tools/progress.h"
#include "tools/recorded_measurements.h"
#include "tools/run_outputs.h"
#include "tools/text_table.h"

namespace perch::tools {
namespace {

using Clock = core::SteadyClock;
using Json = nlohmann::json;
namespace fs = std::filesystem;
using core::SecondsSince;

enum class SmoothMode { kBatch, kWindow };

struct SmoothOptions {
  std::string run_dir;
  std::string config_path;
  std::vector<std::string> assignments;  // --set
  std::string out_dir;
  SmoothMode mode = SmoothMode::kBatch;
  std::string gt_path;  // empty: the recorded dataset's ground truth, if any
  bool no_eval = false;
  double odometry_sigma_m = 0.01;
  double odometry_sigma_deg = 0.1;
  bool force = false;
  bool quiet = false;
};

const std::vector<std::string> kOutputs = {"trajectory_keyframes.tum",
                                           "keyframe_states.csv",
                                           "pose_graph.g2o",
                                           "pose_graph_vertices.csv",
                                           "config.yaml",
                                           "report.json",
                                           "report.md",
                                           "eval.json",
                                           "eval.png"};

struct Smoothed {
  std::map<int64_t, backend::KeyframeState> states;  // by camera stamp
  int64_t time_offset_ns = 0;
  std::vector<std::string> rejections;  // "t_ns: reason" of keyframes the backend dropped
  backend::HealthCounters health;
  backend::FactorCounts factors;
  Json solver;
};

Json FactorCountsJson(const backend::FactorCounts& counts) {
  Json json = Json::object();
  for (int i = 0; i < backend::kNumFactorSources; ++i) {
    const auto source = static_cast<backend::FactorSource>(i);
    json[backend::FactorSourceName(source)] = counts[source];
  }
  return json;
}

Smoothed SmoothBatch(const backend::BackendConfig& config, const RecordedMeasurements& recorded) {
  Smoothed result;
  backend::BatchSmoother batch(config, recorded.rig);
  for (const RecordedKeyframe& keyframe : recorded.keyframes) {
    const backend::Rejection rejection = batch.AddKeyframe(keyframe.input, keyframe.estimate);
    if (rejection) {
      result.rejections.push_back(std::to_string(keyframe.input.t_ns) + ": " + rejection.message);
    }
    if (keyframe.estimate) result.states[keyframe.input.t_ns] = *keyframe.estimate;
  }
  const backend::BatchReport report = batch.Optimize();
  if (!report.ok) {
    throw core::DegenerateInputError("batch smoothing failed: " + report.failure.message);
  }
  for (const backend::KeyframeState& k : batch.Keyframes()) result.states[k.t_ns] = k;
  if (config.factors.time_offset.enabled) {
    result.time_offset_ns = core::SecondsToNs(batch.time_offset_s());
  }
  result.health = batch.counters();
  result.factors = batch.factor_counts();
  result.solver = {{"iterations", report.iterations},
                   {"initial_cost", report.initial_cost},
                   {"final_cost", report.final_cost},
                   {"solve_time_s", report.solve_time_s}};
  return result;
}

// The window as perch run drove it, fed the recorded inputs in order; the first keyframe
// starts at the run's estimate of it (its world frame, velocity and biases).
Smoothed ReplayWindow(const backend::BackendConfig& config, const RecordedMeasurements& recorded,
                      bool progress_enabled) {
  Smoothed result;
  backend::SlidingWindowSmoother window(config, recorded.rig);
  if (recorded.keyframes.front().estimate) {
    window.SetInitialState(*recorded.keyframes.front().estimate);
  }
  ProgressReporter progress(progress_enabled, "replaying", "replayed", "keyframes");
  int iterations = 0;
  double solve_s = 0.0;
  for (size_t i = 0; i < recorded.keyframes.size(); ++i) {
    const backend::KeyframeInput& input = recorded.keyframes[i].input;
    const backend::UpdateReport report = window.AddKeyframe(input);
    if (!report.accepted) {
      result.rejections.push_back(std::to_string(input.t_ns) + ": " + report.rejection.message);
    }
    if (report.marginalized) result.states[report.marginalized->t_ns] = *report.marginalized;
    iterations += report.iterations;
    solve_s += report.solve_time_s + report.marginalization_time_s;
    progress(i + 1, recorded.keyframes.size());
  }
  for (const backend::KeyframeState& k : window.WindowKeyframes()) result.states[k.t_ns] = k;
  if (config.factors.time_offset.enabled) {
    result.time_offset_ns = core::SecondsToNs(window.time_offset_s());
  }
  result.health = window.counters();
  result.factors = window.factor_counts();
  result.solver = {{"iterations", iterations}, {"solve_time_s", solve_s}};
  return result;
}

std::vector<core::RelativePoseMeasurement> RecordedRelativePoses(
    const RecordedMeasurements& recorded) {
  std::vector<core::RelativePoseMeasurement> relative;
  for (const RecordedKeyframe& keyframe : recorded.keyframes) {
    relative.insert(relative.end(), keyframe.input.relative_poses.begin(),
                    keyframe.input.relative_poses.end());
  }
  return relative;
}

// Writes pose_graph.g2o and pose_graph_vertices.csv; returns their summary.
Json WritePoseGraph(const Smoothed& smoothed, const RecordedMeasurements& recorded,
                    const SmoothOptions& options, const fs::path& out) {
  const int64_t time_offset_ns = smoothed.time_offset_ns;
  std::map<int64_t, core::SE3d> poses;
  for (const auto& [t_ns, state] : smoothed.states) poses[t_ns] = state.T_world_body();
  Eigen::Matrix<double, 6, 6> odometry = Eigen::Matrix<double, 6, 6>::Zero();
  const double sigma_rad = options.odometry_sigma_deg * M_PI / 180.0;
  odometry.diagonal() << Eigen::Vector3d::Constant(1.0 / std::pow(options.odometry_sigma_m, 2)),
      Eigen::Vector3d::Constant(1.0 / (sigma_rad * sigma_rad));
  std::vector<int64_t> stamps;
  int skipped = 0;
  const G2oPoseGraph graph =
      BuildPoseGraph(poses, RecordedRelativePoses(recorded), odometry, &stamps, &skipped);
  core::WriteFileAtomic(out / "pose_graph.g2o", G2oText(graph));
  std::ostringstream csv;
  csv << "#vertex,timestamp [ns]\n";
  for (size_t i = 0; i < stamps.size(); ++i) csv << i << ',' << stamps[i] - time_offset_ns << '\n';
  core::WriteFileAtomic(out / "pose_graph_vertices.csv", csv.str());
  return {{"vertices", graph.vertices.size()},
          {"edges", graph.edges.size()},
          {"relative_pose_edges", graph.edges.size() - (graph.vertices.size() - 1)},
          {"relative_poses_skipped", skipped}};
}

// The ground truth to evaluate against: --gt, else the recorded dataset's when it exists.
std::string GroundTruthPath(const SmoothOptions& options, const RecordedMeasurements& recorded) {
  if (options.no_eval) return "";
  if (!options.gt_path.empty()) return options.gt_path;
  const Json& provenance = recorded.provenance;
  if (!provenance.contains("ground_truth")) return "";
  const std::string path = provenance["ground_truth"].get<std::string>();
  if (!fs::exists(path)) {
    std::cout << "not evaluated: the recorded ground truth " << path << " is gone (use --gt)\n";
    return "";
  }
  std::cout << "ground truth: " << path << " (the recorded run's dataset)\n";
  return path;
}

// Aligned as perch run aligns (AlignmentFor), so both report the same ATE.
Json Evaluate(const std::string& gt_path, const core::Trajectory& gt,
              const core::Trajectory& keyframes, const fs::path& out) {
  EvalOptions eval;
  eval.gt_path = gt_path;
  eval.align = AlignmentFor(gt, keyframes);
  eval.est_paths = {(out / "trajectory_keyframes.tum").string()};
  eval.labels = {"keyframes"};
  eval.rpe.delta = 1.0;
  eval.rpe.unit = core::DeltaUnit::kFrames;
  eval.json_path = (out / "eval.json").string();
  eval.plot_path = (out / "eval.png").string();
  try {
    const Json report = EvaluateAndReport(eval, std::cout);
    const Json& e = report["estimates"][0];
    return {{"ground_truth", gt_path},
            {"ate_translation_rmse_m", e["ate"]["translation_m"]["rmse"]},
            {"matched_poses", e["matched_poses"]}};
  } catch (const core::DegenerateInputError& e) {
    std::cout << "not evaluated: " << e.what() << "\n";
    return {{"ground_truth", gt_path}, {"unavailable", e.what()}};
  }
}

std::string ReportText(const Json& report) {
  std::ostringstream out;
  out << report["mode"].get<std::string>() << " smoothing of " << report["keyframes_recorded"]
      << " recorded keyframes in " << Fixed(report["smooth_s"], 2) << " s (reading "
      << Fixed(report["read_s"], 2) << " s)";
  const Json& solver = report["solver"];
  out << "; solver: " << solver["iterations"] << " iterations, " << Fixed(solver["solve_time_s"], 2)
      << " s";
  if (solver.contains("final_cost")) {
    out << ", cost " << solver["initial_cost"].get<double>() << " -> "
        << solver["final_cost"].get<double>();
  }
  out << "\nfactors:";
  for (const auto& [source, n] : report["factors"].items()) out << " " << source << " " << n;
  out << "\nkeyframes estimated " << report["keyframes_estimated"] << ", dropped "
      << report["rejections"].size() << "\n";
  for (const Json& rejection : report["rejections"]) {
    out << "  dropped keyframe " << rejection.get<std::string>() << "\n";
  }
  const Json& graph = report["pose_graph"];
  out << "pose graph: " << graph["vertices"] << " vertices, " << graph["edges"] << " edges ("
      << graph["relative_pose_edges"] << " from relative-pose measurements)\n";
  const Json& metrics = report["metrics"];
  if (metrics.contains("ate_translation_rmse_m")) {
    out << "keyframe ATE " << Fixed(1e3 * metrics["ate_translation_rmse_m"].get<double>(), 2)
        << " mm over " << metrics["matched_poses"] << " keyframes\n";
  }
  return out.str();
}

int RunSmooth(const SmoothOptions& options) {
  const Clock::time_point start = Clock::now();
  const PipelineConfig config =
      core::LoadConfigFile<PipelineConfig>(options.config_path, options.assignments);
  const RecordedMeasurements recorded =
      ReadRecordedMeasurements(fs::path(options.run_dir) / "measurements");
  const double read_s = SecondsSince(start);
  if (recorded.keyframes.empty()) {
    throw core::DegenerateInputError(options.run_dir + ": the run recorded no keyframes");
  }
  const std::string gt_path = GroundTruthPath(options, recorded);
  core::Trajectory gt;  // read before any output, so that its errors come first
  if (!gt_path.empty()) gt = core::ReadTrajectory(gt_path, {}).poses;
  const fs::path out(options.out_dir);
  PrepareOutputFolder(out, options.force, kOutputs);

  const bool batch = options.mode == SmoothMode::kBatch;
  if (!options.quiet) {
    std::cerr << (batch ? "smoothing " : "replaying the window over ") << recorded.keyframes.size()
              << " keyframes\n";
  }
  const Clock::time_point smooth_start = Clock::now();
  const Smoothed smoothed = batch ? SmoothBatch(config.backend, recorded)
                                  : ReplayWindow(config.backend, recorded, !options.quiet);
  const double smooth_s = SecondsSince(smooth_start);

  core::Trajectory keyframes;
  for (const auto& [t_ns, state] : smoothed.states) {
    keyframes.push_back({t_ns - smoothed.time_offset_ns, state.T_world_body()});
  }
  core::WriteTumTrajectory(out / "trajectory_keyframes.tum", keyframes);
  core::WriteFileAtomic(out / "keyframe_states.csv",
                        KeyframeStatesCsv(smoothed.states, smoothed.time_offset_ns));
  core::WriteFileAtomic(out / "config.yaml", core::ConfigToYaml(config));
  Json report = {{"run", options.run_dir},
                 {"config", options.config_path},
                 {"mode", batch ? "batch" : "window"},
                 {"keyframes_recorded", recorded.keyframes.size()},
                 {"keyframes_estimated", smoothed.states.size()},
                 {"rejections", smoothed.rejections},
                 {"factors", FactorCountsJson(smoothed.factors)},
                 {"solver", smoothed.solver},
                 {"backend_health", HealthJson(smoothed.health)},
                 {"time_offset_s", core::NsToSeconds(smoothed.time_offset_ns)},
                 {"read_s", read_s},
                 {"smooth_s", smooth_s},
                 {"pose_graph", WritePoseGraph(smoothed, recorded, options, out)},
                 {"metrics", Json::object()}};
  if (!gt_path.empty()) report["metrics"] = Evaluate(gt_path, gt, keyframes, out);
  report["wall_s"] = SecondsSince(start);
  core::WriteFileAtomic(out / "report.json", report.dump(2) + "\n");
  const std::string text = ReportText(report);
  core::WriteFileAtomic(out / "report.md", "# perch smooth\n\n```\n" + text + "```\n");
  std::cout << text << "\noutputs in " << out.string() << "/\n";
  return kExitOk;
}

}  // namespace

void AddSmoothCommand(CLI::App& app, CommandRunner* run) {
  auto options = std::make_shared<SmoothOptions>();
  CLI::App* cmd = app.add_subcommand(
      "smooth",
      "Smooth a recorded run's keyframe measurements again (batch or window), with any backend "
      "config, without re-running the frontends");
  cmd->add_option("--run", options->run_dir,
                  "run folder of perch run with run.record_measurements: true")
      ->required();
  cmd->add_option("--config", options->config_path,
                  "pipeline config whose backend section is used, e.g. configs/vio_batch.yaml")
      ->required();
  cmd->add_option("--out", options->out_dir, "folder for the outputs")->required();
  AddSetOption(cmd, &options->assignments);
  cmd->add_option("--mode", options->mode,
                  "batch: all keyframes at once; window: replay the window")
      ->transform(CLI::CheckedTransformer(
                      std::map<std::string, SmoothMode>{{"batch", SmoothMode::kBatch},
                                                        {"window", SmoothMode::kWindow}},
                      CLI::ignore_case)
                      .description(""))
      ->type_name("batch|window")
      ->default_str("batch");
  cmd->add_option("--gt", options->gt_path,
                  "ground truth (EuRoC csv, TUM or KITTI) to evaluate against; default: the "
                  "recorded run's dataset's, when it exists");
  cmd->add_flag("--no-eval", options->no_eval, "do not evaluate");
  cmd->add_option("--g2o-odometry-sigma-m", options->odometry_sigma_m,
                  "position sigma of the odometry edges between consecutive keyframes in "
                  "pose_graph.g2o")
      ->check(FiniteRange(1e-9, 1e6))
      ->capture_default_str();
  cmd->add_option("--g2o-odometry-sigma-deg", options->odometry_sigma_deg,
                  "rotation sigma of those edges")
      ->check(FiniteRange(1e-9, 180.0))
      ->capture_default_str();
  cmd->add_flag("--force", options->force, "write into a non-empty folder, replacing its outputs");
  cmd->add_flag("--quiet", options->quiet, "no progress on stderr");
  cmd->callback([options, run] { *run = [options] { return RunSmooth(*options); }; });
}

}  // namespace perch::tools
