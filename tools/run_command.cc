// `perch run --dataset DIR --config PIPELINE.yaml --out RUN_DIR`: replays a recorded flight
// (EuRoC layout) through the visual frontend (and the ICP frontend) and the sliding-window
// smoother, optionally batch-smooths it, fuses the map and evaluates landing, and writes
// into RUN_DIR:
//   trajectory_frames.tum     every tracked frame's pose (the frontend's, as delivered
//                             online); frames without a visual estimate are left out
//   trajectory_frames_imu.tum those frames dead-reckoned with the IMU (when there are any)
//   trajectory_keyframes.tum  every keyframe's final estimate
//   keyframe_states.csv       every keyframe's final state: pose, velocity, biases
//   keyframe_covariances.csv  with backend.window.covariance: each keyframe's marginal
//                             covariance of pose and velocity (tools/keyframe_nees.h)
//   keyframe_nees.csv         and with ground truth its NEES; report.json's consistency
//   frames.csv                per frame: tracking status, keyframe reason, feature counts,
//                             alignment residual, frontend time
//   icp.csv                   per alignment (ICP pipelines: sequential, loop closure):
//                             outcome, registration result and failure, correction from
//                             the estimate, time, resulting body relative pose
//   config.yaml               the effective pipeline config (every key)
//   report.json, report.md    counters, per-stage timings, real-time factor, metrics
//   eval.json, eval.png       `perch eval` of both trajectories, when there is ground truth
//                             (SE(3)-aligned; first pose onto first pose when the ground
//                             truth moves less than 1 m during the frames or its
//                             positions are collinear)
//   map.ply, elevation/, landing.png, landing_sites.json, landing_map.ply
//                             the fused map and its landing evaluation (run.build_map;
//                             tools/map_report.h); with a simulated flight's
//                             landing_truth/, report.json's map.truth compares them with it
// The config, the dataset (with perch info's row-rejection limits), the ground truth and
// the initialization are checked before anything is written. Frames whose images cannot be
// decoded are skipped and counted under the same limits. An evaluation that cannot be
// computed is reported; the map, landing and report outputs are written all the same.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "core/atomic_file.h"
#include "core/config.h"
#include "core/error.h"
#include "core/euroc_dataset.h"
#include "core/stereo_image_loader.h"
#include "core/stopwatch.h"
#include "core/time.h"
#include "core/trajectory_io.h"
#include "tools/command.h"
#include "tools/dataset_checks.h"
#include "tools/eval_command.h"
#include "tools/keyframe_nees.h"
#include "tools/map_report.h"
#include "tools/option_checks.h"
#include "tools/pipeline.h"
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

struct RunOptions {
  std::string dataset_dir;
  std::string config_path;
  std::vector<std::string> assignments;  // --set
  std::string out_dir;
  size_t max_frames = 0;
  double start_time_s = 0.0;  // after the first stereo frame
  bool force = false;
  bool quiet = false;
  bool strict = false;
  double max_rejected_fraction = 0.05;
  bool preload = false;
};

const std::vector<std::string> kOutputs = {"trajectory_frames.tum",
                                           "trajectory_frames_imu.tum",
                                           "trajectory_keyframes.tum",
                                           "keyframe_states.csv",
                                           "keyframe_covariances.csv",
                                           "keyframe_nees.csv",
                                           "frames.csv",
                                           "measurements",
                                           "config.yaml",
                                           "report.json",
                                           "report.md",
                                           "eval.json",
                                           "eval.png",
                                           "map.ply",
                                           "elevation",
                                           "landing.png",
                                           "landing_sites.json",
                                           "landing_map.ply"};

using core::SecondsSince;

constexpr uint64_t kMaxFrames = 1'000'000'000;

struct Flight {
  std::vector<core::StereoFrame> frames;
  std::vector<core::ImuSample> imu;
};

// The stereo frames from start_time_s after the first (at most max_frames, 0: all) and
// the whole IMU stream.
Flight ReadFlight(const core::EurocDataset& dataset, size_t max_frames, double start_time_s) {
  Flight flight;
  core::StereoFrameReader stereo = dataset.ReadStereo();
  core::StereoFrame frame;
  std::optional<int64_t> start_ns;
  while ((max_frames == 0 || flight.frames.size() < max_frames) && stereo.Next(&frame)) {
    if (!start_ns) start_ns = frame.t_ns + core::SecondsToNs(start_time_s);
    if (frame.t_ns >= *start_ns) flight.frames.push_back(frame);
  }
  if (flight.frames.empty()) {
    throw core::InputError(dataset.mav0_dir().string() + " has no stereo pairs" +
                           (start_ns ? " from --start-time on" : ""));
  }
  core::ImuCsvReader imu = dataset.ReadImu();
  core::ImuSample sample;
  while (imu.Next(&sample)) flight.imu.push_back(sample);
  return flight;
}

// The tables held to perch info's limits before anything runs (throws InputError); what
// is skipped is printed.
core::EurocSummary CheckDataset(const core::EurocDataset& dataset) {
  const core::EurocSummary summary = dataset.Summarize();
  summary.Enforce(dataset.options());
  for (const NamedStream& stream : Streams(summary)) {
    const core::RowRejects& r = *stream.rejects;
    if (r.rejected() == 0) continue;
    std::cout << "dataset: skipping " << r.rejected() << " of " << r.accepted() + r.rejected()
              << " " << stream.name << " rows (" << KindCounts(r)
              << "), first: " << r.messages().front() << "\n";
  }
  return summary;
}

// Stream rates that do not fit the calibration, and for IMU pipelines an IMU stream that
// misses the frames (throws InputError without 2 samples): stamps in microseconds or in
// another clock would otherwise only show as a failed visual-inertial start.
std::vector<std::string> DatasetWarnings(const core::EurocSummary& summary,
                                         const core::EurocDataset& dataset, const Flight& flight,
                                         const PipelineConfig& config) {
  std::vector<std::string> warnings = core::RateWarnings(summary, dataset.calibration());
  if (!config.uses_imu()) return warnings;
  const std::string csv = (dataset.mav0_dir() / "imu0" / "data.csv").string();
  if (flight.imu.size() < 2) {
    throw core::InputError(csv + ": " + std::to_string(flight.imu.size()) +
                           " IMU samples, but the pipeline uses the IMU "
                           "(backend.factors.imu.enabled or run.gyro_rotation_prior)");
  }
  const int64_t first_ns = flight.frames.front().t_ns;
  const int64_t last_ns = flight.frames.back().t_ns;
  if (flight.imu.back().t_ns < first_ns || flight.imu.front().t_ns > last_ns) {
    warnings.push_back(csv + ": the IMU samples (" + std::to_string(flight.imu.front().t_ns) +
                       " to " + std::to_string(flight.imu.back().t_ns) + " ns) miss the frames (" +
                       std::to_string(first_ns) + " to " + std::to_string(last_ns) +
                       " ns): are both stamped in nanoseconds of the same clock?");
  }
  return warnings;
}

// Frames whose images cannot be read or decoded (truncated, wrong size) are rejected as
// rows naming a missing image are: counted, reported, skipped, and held to the same
// limits over all the flight's frames (any with --strict).
class ImageChecks {
 public:
  ImageChecks(const core::EurocReadOptions& read, size_t frames)
      : max_rejected_fraction_(read.max_rejected_fraction), strict_(read.strict), frames_(frames) {}

  // Decodes both images; false (the frame counted as rejected) when they cannot be used.
  bool Load(const core::StereoFrame& frame, const core::StereoRigCalibration& rig,
            frontend::StereoImages* images) {
    try {
      core::LoadStereoImages(frame, rig, &images->left, &images->right);
      rejects_.Accept();
      return true;
    } catch (const core::InputError& e) {
      rejects_.Reject(
          core::RejectKind::kUnreadableImage,
          std::string(e.what()) + " (frame " + std::to_string(frame.t_ns) + " skipped)");
      rejects_.Enforce(max_rejected_fraction_, strict_, frames_);
      std::cout << "skipping frame " << frame.t_ns << ": " << e.what() << "\n";
      return false;
    }
  }
  const core::RowRejects& rejects() const { return rejects_; }

 private:
  double max_rejected_fraction_;
  bool strict_;
  size_t frames_;
  core::RowRejects rejects_{"stereo images"};
};

std::string FrameLogCsv(const std::vector<FrameLog>& log) {
  std::ostringstream out;
  out << "#timestamp [ns],status,pose_source,keyframe_reason,tracked_features,inlier_features,"
         "new_landmarks,culled_landmarks,alignment_residual,alignment_iterations,frontend_ms\n";
  for (const FrameLog& f : log) {
    const frontend::FrameCounters& c = f.counters;
    out << f.t_ns << ',' << f.status << ',' << f.pose_source << ',' << f.keyframe_reason << ','
        << c.tracked_features << ',' << c.inlier_features << ',' << c.new_landmarks << ','
        << c.culled_landmarks << ',' << Fixed(c.alignment_residual, 3) << ','
        << c.alignment_iterations << ',' << Fixed(f.frontend_ms, 3) << '\n';
  }
  return out.str();
}

std::string ProducerLogCsv(const ProducerLog& log) {
  std::string csv = log.header + "\n";
  for (const std::string& row : log.rows) csv += row + "\n";
  return csv;
}

// The initialization's state against the ground truth at its time (nearest row within
// 10 ms): errors that do not depend on the world frame's yaw and origin.
Json InitializationTruthJson(const backend::KeyframeState& state,
                             const core::EurocDataset& dataset) {
  if (!dataset.has_ground_truth()) return nullptr;
  core::GroundTruthCsvReader reader = dataset.ReadGroundTruth();
  core::GroundTruthState row;
  std::optional<core::GroundTruthState> nearest;
  while (reader.Next(&row)) {
    if (!row.has_rotation || !row.has_velocity_and_biases) return nullptr;
    if (!nearest || std::abs(row.t_ns - state.t_ns) < std::abs(nearest->t_ns - state.t_ns)) {
      nearest = row;
    }
  }
  if (!nearest || std::abs(nearest->t_ns - state.t_ns) > 10'000'000) return nullptr;
  const Eigen::Quaterniond q_est = state.T_world_body().quaternion();
  const Eigen::Quaterniond q_true = nearest->T_world_body.quaternion();
  const Eigen::Vector3d up_est = q_est.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true = q_true.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d v_est = q_est.conjugate() * state.v_world();
  const Eigen::Vector3d v_true = q_true.conjugate() * nearest->v_world;
  return {{"gravity_direction_error_deg",
           std::atan2(up_est.cross(up_true).norm(), up_est.dot(up_true)) * 180.0 / M_PI},
          {"velocity_error_m_s", (v_est - v_true).norm()},
          {"speed_m_s", v_true.norm()},
          {"gyro_bias_error_rad_s", (state.gyro_bias_vector() - nearest->gyro_bias).norm()}};
}

Json InitializationJson(const Pipeline& pipeline, const core::EurocDataset& dataset) {
  if (!pipeline.config().backend.factors.imu.enabled) return nullptr;
  const InitializationLog& init = pipeline.initialization();
  Json json = {{"done", init.done},
               {"mode", init.mode},
               {"failed_attempts", init.failed_attempts},
               {"failures", init.failures}};
  if (init.done) {
    const int64_t first_ns = pipeline.frame_log().front().t_ns;
    json["after_first_frame_s"] = core::NsToSeconds(init.t_ns - first_ns);
    json["keyframes"] = init.keyframes;
    json["tilt_deg"] = init.tilt_deg;
    json["truth"] = InitializationTruthJson(init.state, dataset);
  }
  if (pipeline.config().backend.factors.time_offset.enabled) {
    json["time_offset_s"] = core::NsToSeconds(pipeline.time_offset_ns());
  }
  if (pipeline.visual_start_health()) {
    json["visual_start_health"] = HealthJson(*pipeline.visual_start_health());
  }
  return json;
}

// With backend.window.covariance and a ground truth: the keyframes' NEES, written to
// keyframe_nees.csv and summarized for the report (null otherwise).
Json ConsistencyJson(const Pipeline& pipeline, const core::EurocDataset& dataset,
                     const fs::path& out_dir) {
  if (!pipeline.config().backend.window.covariance || !dataset.has_ground_truth()) return nullptr;
  std::vector<core::GroundTruthState> truth;
  core::GroundTruthCsvReader reader = dataset.ReadGroundTruth();
  core::GroundTruthState row;
  while (reader.Next(&row)) truth.push_back(row);
  NeesOptions options;
  options.gravity_aligned = pipeline.initialization().done;
  options.first_t_ns = options.gravity_aligned ? pipeline.initialization().first_keyframe_t_ns : 0;
  options.time_offset_ns = pipeline.time_offset_ns();
  std::vector<KeyframeNees> nees;
  try {
    nees = KeyframeNeesAgainstTruth(pipeline.window_keyframe_states(),
                                    pipeline.keyframe_covariances(), truth, options);
  } catch (const core::InputError& e) {
    return {{"unavailable", e.what()}};
  }
  core::WriteFileAtomic(out_dir / "keyframe_nees.csv", KeyframeNeesCsv(nees));
  const NeesSummary summary = SummarizeNees(nees);
  const auto finite = [](double value) { return std::isfinite(value) ? Json(value) : Json(); };
  return {{"keyframes", summary.keyframes},
          {"tied_at", options.gravity_aligned ? "first visual-inertial keyframe, position and yaw"
                                              : "first keyframe, pose"},
          {"mean_nees_pose", finite(summary.mean_pose)},
          {"mean_nees_position", finite(summary.mean_position)},
          {"mean_nees_rotation", finite(summary.mean_rotation)},
          {"mean_nees_velocity", finite(summary.mean_velocity)}};
}

std::string ConsistencyText(const Json& consistency) {
  if (consistency.is_null()) return "";
  if (consistency.contains("unavailable")) {
    return "consistency: " + consistency["unavailable"].get<std::string>() + "\n";
  }
  const auto value = [](const Json& v) { return v.is_null() ? "-" : Fixed(v, 2); };
  return "consistency over " + consistency["keyframes"].dump() + " keyframes (truth tied at the " +
         consistency["tied_at"].get<std::string>() + "): mean NEES pose " +
         value(consistency["mean_nees_pose"]) + " (ideal 6; position " +
         value(consistency["mean_nees_position"]) + ", rotation " +
         value(consistency["mean_nees_rotation"]) + "), velocity " +
         value(consistency["mean_nees_velocity"]) + " (ideal 3)\n";
}

// ATE of each evaluated trajectory, from perch eval's report.
Json MetricsSummary(const Json& eval) {
  Json summary = Json::object();
  for (const Json& e : eval["estimates"]) {
    Json entry = {{"ate_translation_rmse_m", e["ate"]["translation_m"]["rmse"]},
                  {"matched_poses", e["matched_poses"]}};
    if (!e["ate"]["rotation_deg"].is_null()) {
      entry["ate_rotation_rmse_deg"] = e["ate"]["rotation_deg"]["rmse"];
    }
    summary[e["label"].get<std::string>()] = entry;
  }
  return summary;
}

struct RunSummary {
  double flight_s = 0.0;
  // Frontend + backend + batch + map, without image decoding. With the keyframe job on
  // its own thread (run.backend_lag_frames > 0) and images decoded during the replay, the
  // job can run while the next frame is decoded, so this is a lower bound; with --preload
  // nothing else runs during the replay and it is the replay's wall time.
  double processing_s = 0.0;
  double wall_s = 0.0;  // the whole command
};

Json ReportJson(const RunOptions& options, const Pipeline& pipeline, const RunSummary& run,
                const core::EurocDataset& dataset, const Json& metrics, const Json& map) {
  const PipelineCounters& c = pipeline.counters();
  Json report = {
      {"dataset", options.dataset_dir},
      {"config", options.config_path},
      {"flight_s", run.flight_s},
      {"processing_s", run.processing_s},
      {"wall_s", run.wall_s},
      {"images_preloaded", options.preload},
      {"real_time_factor", run.processing_s > 0.0 ? run.flight_s / run.processing_s : 0.0},
      {"counters",
       {{"frames", c.frames},
        {"keyframes", c.keyframes},
        {"keyframe_reasons", c.keyframe_reasons},
        {"tracking_status", c.tracking_status},
        {"keyframes_without_imu_segment", c.keyframes_without_imu_segment},
        {"frames_without_gyro_prior", c.frames_without_gyro_prior},
        {"frames_without_visual_pose", c.frames_without_visual_pose},
        {"frames_dead_reckoned", c.frames_dead_reckoned},
        {"backend_rejections", c.backend_rejections},
        {"residual_gate_keyframes", c.residual_gate_keyframes},
        {"residual_gate_points", c.residual_gate_points}}},
      {"backend_health", HealthJson(pipeline.window_health())},
      {"initialization", InitializationJson(pipeline, dataset)},
      {"timing", TimingJson(pipeline.timings())},
      {"metrics", metrics}};
  for (const ProducerLog& log : pipeline.producer_logs()) {
    const auto outcomes = c.producer_outcomes.find(log.name);
    report["counters"][log.name + "_outcomes"] =
        outcomes == c.producer_outcomes.end() ? Json::object() : Json(outcomes->second);
  }
  if (!map.is_null()) report["map"] = map;
  if (pipeline.batch_report()) {
    const backend::BatchReport& b = *pipeline.batch_report();
    report["batch"] = {{"ok", b.ok},
                       {"failure", b.failure.message},
                       {"failure_kind", backend::RejectionKindName(b.failure.kind)},
                       {"iterations", b.iterations},
                       {"initial_cost", b.initial_cost},
                       {"final_cost", b.final_cost},
                       {"solve_time_s", b.solve_time_s}};
  }
  return report;
}

std::string RatioText(const Json& value) {
  return value.is_null() ? "-" : Fixed(value.get<double>(), 4);
}

std::string MapText(const Json& map) {
  std::ostringstream out;
  out << "map: " << map["keyframes_fused"] << " keyframes fused into " << map["voxels"]
      << " voxels; landing: safe " << Fixed(map["safe_area_m2"], 1) << " m^2, unsafe "
      << Fixed(map["unsafe_area_m2"], 1) << " m^2, unknown " << Fixed(map["unknown_area_m2"], 1)
      << " m^2, " << map["landing_sites"] << " candidate sites\n";
  if (!map.contains("truth")) return out.str();
  for (const char* poses : {"estimated_poses", "true_poses"}) {
    const Json& t = map["truth"][poses];
    out << "  vs landing truth, map from " << poses << ": precision " << RatioText(t["precision"])
        << " (" << t["false_safe"] << " unsafe cells called safe), recall "
        << RatioText(t["recall"]) << "; flat ground: points " << RatioText(t["flat_points_rms_m"])
        << " m RMS, cells " << RatioText(t["flat_cells_rms_m"]) << " m RMS (mean "
        << RatioText(t["flat_cells_mean_m"]) << " m)\n    " << MissedSafeText(t) << "\n";
  }
  return out.str();
}

std::string InitializationText(const Json& init) {
  if (init.is_null()) return "";
  std::ostringstream out;
  if (init["done"].get<bool>()) {
    out << "visual-inertial start: " << init["mode"].get<std::string>() << ", "
        << Fixed(init["after_first_frame_s"], 2) << " s after the first frame from "
        << init["keyframes"] << " keyframes (gravity tilt of the visual frame "
        << Fixed(init["tilt_deg"], 2) << " deg), after " << init["failed_attempts"]
        << " failed attempts; visual-only before\n";
    const Json& truth = init["truth"];
    if (!truth.is_null()) {
      out << "  against the ground truth: gravity direction "
          << Fixed(truth["gravity_direction_error_deg"], 3) << " deg, velocity "
          << Fixed(truth["velocity_error_m_s"], 4) << " m/s (speed " << Fixed(truth["speed_m_s"], 2)
          << " m/s), gyro bias " << Fixed(truth["gyro_bias_error_rad_s"], 5) << " rad/s\n";
    }
  } else {
    out << "visual-inertial start never succeeded (" << init["failed_attempts"]
        << " failed attempts): the whole flight is visual-only\n";
  }
  if (init.contains("time_offset_s")) {
    out << "camera-IMU time offset: " << Fixed(1e3 * init["time_offset_s"].get<double>(), 3)
        << " ms (outputs stamped in the IMU clock)\n";
  }
  const Json& failures = init["failures"];
  for (size_t i = 0; i < failures.size() && i < 3; ++i) {
    out << "  attempt at " << failures[i].get<std::string>() << "\n";
  }
  return out.str();
}

// The dataset's rejected rows by table (as perch info reports them), the frames skipped
// for unreadable images, and the rate warnings.
Json DatasetChecksJson(const core::EurocSummary& summary, const core::EurocDataset& dataset,
                       const core::RowRejects& images, const std::vector<std::string>& warnings) {
  Json rejects = RejectsByTableJson(summary);
  rejects["stereo images"] = RejectsJson(images);
  return {{"strict", dataset.options().strict},
          {"max_rejected_fraction", dataset.options().max_rejected_fraction},
          {"rejects", rejects},
          {"warnings", warnings}};
}

// "dataset: skipped rows: cam1 4, stereo pairs 4" or "" when nothing was skipped.
std::string SkippedText(const Json& checks) {
  std::string text;
  for (const auto& [table, rejects] : checks["rejects"].items()) {
    const size_t rejected = rejects["rejected"].get<size_t>();
    if (rejected == 0) continue;
    text +=
        (text.empty() ? "dataset: skipped rows: " : ", ") + table + " " + std::to_string(rejected);
  }
  return text.empty() ? text : text + " (report.json: dataset_checks)\n";
}

// The human-readable report: the same content as report.json, as tables.
std::string ReportText(const Json& report) {
  std::ostringstream out;
  out << "flight " << Fixed(report["flight_s"], 1) << " s, processed in "
      << Fixed(report["processing_s"], 2) << " s (" << Fixed(report["real_time_factor"], 1)
      << "x real time; " << Fixed(report["wall_s"], 2) << " s with image decoding"
      << (report["images_preloaded"].get<bool>() ? ", done beforehand" : "") << ")\n\n";
  const Json& c = report["counters"];
  out << "frames " << c["frames"] << " (" << c["frames_without_visual_pose"]
      << " without a visual pose, " << c["frames_dead_reckoned"]
      << " of them dead-reckoned with the IMU), keyframes " << c["keyframes"] << "; tracking:";
  for (const auto& [status, n] : c["tracking_status"].items()) out << " " << status << " " << n;
  out << "; keyframe reasons:";
  for (const auto& [reason, n] : c["keyframe_reasons"].items()) out << " " << reason << " " << n;
  out << "\n";
  const Json& h = report["backend_health"];
  out << "backend: " << h["keyframes_added"] << " keyframes added, " << h["keyframes_rejected"]
      << " rejected, " << h["rejected_observations"] << " rejected observations, "
      << h["unknown_landmark_observations"] << " unknown-landmark observations, "
      << h["redeclared_landmarks"] << " re-declared landmarks, " << h["rejected_imu_segments"]
      << " rejected IMU segments, " << c["keyframes_without_imu_segment"]
      << " keyframes without IMU coverage\n";
  for (const Json& rejection : c["backend_rejections"]) {
    out << "  dropped keyframe " << rejection.get<std::string>() << "\n";
  }
  out << SkippedText(report["dataset_checks"]);
  out << InitializationText(report["initialization"]);
  if (report.contains("consistency")) out << ConsistencyText(report["consistency"]);
  for (const auto& [key, outcomes] : c.items()) {
    const size_t suffix = key.rfind("_outcomes");
    if (suffix == std::string::npos || suffix + 9 != key.size() || outcomes.empty()) continue;
    out << key.substr(0, suffix) << " outcomes:";
    for (const auto& [outcome, n] : outcomes.items()) out << " " << outcome << " " << n;
    out << "\n";
  }
  if (report.contains("map")) {
    out << "dense stereo residual gate: applied to " << c["residual_gate_keyframes"] << " of "
        << c["keyframes"] << " keyframes, " << c["residual_gate_points"] << " points dropped\n";
    out << MapText(report["map"]);
  }
  if (report.contains("batch")) {
    const Json& b = report["batch"];
    out << "batch smoothing: "
        << (b["ok"].get<bool>() ? "ok" : "failed: " + b["failure"].get<std::string>()) << ", "
        << b["iterations"] << " iterations, " << Fixed(b["solve_time_s"], 2) << " s\n";
  }
  out << "\n";
  TextTable timing({"stage", "count", "median ms", "p95 ms", "max ms", "total s"}, "lrrrrr");
  for (const Json& s : report["timing"]) {
    timing.Row({s["stage"], std::to_string(s["count"].get<size_t>()), Fixed(s["median_ms"], 2),
                Fixed(s["p95_ms"], 2), Fixed(s["max_ms"], 2), Fixed(s["total_s"], 2)});
  }
  timing.Print(out);
  if (report.contains("metrics_errors")) {
    out << "\n";
    for (const Json& error : report["metrics_errors"]) {
      out << "not evaluated: " << error.get<std::string>() << "\n";
    }
  }
  if (!report["metrics"].empty()) {
    out << "\n";
    TextTable metrics({"trajectory", "poses", "ATE rmse m", "ATE rot rmse deg"}, "lrrr");
    for (const auto& [label, m] : report["metrics"].items()) {
      metrics.Row(
          {label, std::to_string(m["matched_poses"].get<size_t>()),
           Fixed(m["ate_translation_rmse_m"], 4),
           m.contains("ate_rotation_rmse_deg") ? Fixed(m["ate_rotation_rmse_deg"], 3) : "-"});
    }
    metrics.Print(out);
  }
  return out.str();
}

// The keyframe measurement stream for `perch smooth` (run.record_measurements).
RecordedMeasurements Recording(const Pipeline& pipeline, const RunOptions& options,
                               const core::EurocDataset& dataset) {
  RecordedMeasurements recording;
  recording.rig = pipeline.backend_rig();
  for (const backend::KeyframeInput& input : pipeline.accepted_inputs()) {
    RecordedKeyframe keyframe{input, std::nullopt};
    const auto seed = pipeline.batch_seeds().find(input.t_ns);
    if (seed != pipeline.batch_seeds().end()) keyframe.estimate = seed->second;
    recording.keyframes.push_back(std::move(keyframe));
  }
  recording.provenance = {{"command", "perch run"},
                          {"dataset", fs::absolute(options.dataset_dir).string()},
                          {"config", fs::absolute(options.config_path).string()}};
  if (dataset.has_ground_truth()) {
    recording.provenance["ground_truth"] = fs::absolute(dataset.ground_truth_csv()).string();
  }
  return recording;
}

// What the run's evaluation gave: metrics, or why there are none.
struct RunEvaluation {
  Json metrics = Json::object();
  std::optional<core::AlignmentMode> alignment;  // set when something was evaluated
  std::vector<std::string> errors;               // what could not be evaluated, and why
};

// Evaluates `eval` (tables to `out`), aligning the first poses when its SE(3) alignment is
// undefined; returns the report, or the error when even that is not defined.
std::optional<Json> TryEvaluate(EvalOptions* eval, std::ostream& out, std::string* error) {
  try {
    try {
      return EvaluateAndReport(*eval, out);
    } catch (const core::DegenerateInputError& e) {
      if (eval->align == core::AlignmentMode::kOrigin) throw;
      std::cout << "SE(3) alignment undefined (" << e.what() << "); aligning the first poses\n";
      eval->align = core::AlignmentMode::kOrigin;
      return EvaluateAndReport(*eval, out);
    }
  } catch (const core::DegenerateInputError& e) {
    *error = e.what();
    return std::nullopt;
  }
}

// perch eval of both trajectories against the ground truth. Each is tried alone first, so
// that one that cannot be evaluated (a single keyframe has no RPE pair) does not take the
// other's metrics with it; a failure is reported, not fatal, so that a finished run still
// writes its map, landing and report outputs.
RunEvaluation EvaluateRun(const Pipeline& pipeline, const core::EurocDataset& dataset,
                          const core::Trajectory& gt, const fs::path& out_dir) {
  RunEvaluation result;
  if (pipeline.frames().empty()) {
    result.errors.push_back("no frame was tracked: nothing to evaluate");
    return result;
  }
  EvalOptions eval;
  eval.gt_path = dataset.ground_truth_csv().string();
  eval.align = AlignmentFor(gt, pipeline.frames());
  // Pose to pose: defined however short the flight (a still vehicle walks no metre).
  eval.rpe.delta = 1.0;
  eval.rpe.unit = core::DeltaUnit::kFrames;
  eval.strict = dataset.options().strict;
  eval.max_rejected_fraction = dataset.options().max_rejected_fraction;
  EvalOptions evaluable = eval;
  for (const char* label : {"keyframes", "frames"}) {
    EvalOptions single = eval;
    single.est_paths = {(out_dir / ("trajectory_" + std::string(label) + ".tum")).string()};
    single.labels = {label};
    std::ostringstream ignored;
    std::string error;
    if (!TryEvaluate(&single, ignored, &error)) {
      result.errors.push_back(error);
      continue;
    }
    if (single.align == core::AlignmentMode::kOrigin) evaluable.align = single.align;
    evaluable.est_paths.push_back(single.est_paths.front());
    evaluable.labels.push_back(label);
  }
  if (evaluable.est_paths.empty()) return result;
  evaluable.json_path = (out_dir / "eval.json").string();
  evaluable.plot_path = (out_dir / "eval.png").string();
  std::string error;
  const std::optional<Json> report = TryEvaluate(&evaluable, std::cout, &error);
  if (!report) {
    result.errors.push_back(error);
    return result;
  }
  result.metrics = MetricsSummary(*report);
  result.alignment = evaluable.align;
  return result;
}

int RunRun(const RunOptions& options) {
  const Clock::time_point start = Clock::now();
  const PipelineConfig config =
      core::LoadConfigFile<PipelineConfig>(options.config_path, options.assignments);
  core::EurocReadOptions read;
  read.strict = options.strict;
  read.max_rejected_fraction = options.max_rejected_fraction;
  const core::EurocDataset dataset(options.dataset_dir, read);
  const core::EurocSummary summary = CheckDataset(dataset);
  std::optional<core::LoadedTrajectory> ground_truth;
  if (dataset.has_ground_truth()) {
    ground_truth = core::ReadTrajectory(
        dataset.ground_truth_csv(),
        {core::TrajectoryFormat::kAuto, read.max_rejected_fraction, read.strict});
  }
  const Flight flight = ReadFlight(dataset, options.max_frames, options.start_time_s);
  const std::vector<std::string> warnings = DatasetWarnings(summary, dataset, flight, config);
  for (const std::string& warning : warnings) std::cout << "warning: " << warning << "\n";
  const core::StereoRigCalibration& rig = dataset.calibration();
  // The pipeline runs its own two threads (tools/pipeline.h); OpenCV's pool on top of
  // them only oversubscribes the cores (remap and block matching slowed down 2x).
  cv::setNumThreads(1);
  Pipeline pipeline(config, rig, flight.imu);
  const fs::path out_dir(options.out_dir);
  std::vector<std::string> outputs = kOutputs;
  for (const ProducerLog& log : pipeline.producer_logs()) outputs.push_back(log.name + ".csv");
  PrepareOutputFolder(out_dir, options.force, outputs);

  RunSummary run;
  ImageChecks images_check(read, flight.frames.size());
  std::vector<frontend::StereoImages> preloaded;
  std::vector<bool> usable(flight.frames.size(), true);
  if (options.preload) {
    ProgressReporter decoding(!options.quiet, "decoding", "decoded", "frames");
    preloaded.resize(flight.frames.size());
    for (size_t i = 0; i < flight.frames.size(); ++i) {
      usable[i] = images_check.Load(flight.frames[i], rig, &preloaded[i]);
      decoding(i + 1, flight.frames.size());
    }
  }
  ProgressReporter progress(!options.quiet, "running", "processed", "frames");
  frontend::StereoImages images;
  for (size_t i = 0; i < flight.frames.size(); ++i) {
    if (options.preload) {
      images = std::move(preloaded[i]);
    } else {
      usable[i] = images_check.Load(flight.frames[i], rig, &images);
    }
    if (usable[i]) {
      const Clock::time_point frame_start = Clock::now();
      pipeline.ProcessFrame(flight.frames[i].t_ns, images);
      run.processing_s += SecondsSince(frame_start);
    }
    progress(i + 1, flight.frames.size());
  }
  const Clock::time_point finish_start = Clock::now();
  pipeline.Finish();
  run.processing_s += SecondsSince(finish_start);
  run.wall_s = SecondsSince(start);
  run.flight_s = core::NsToSeconds(flight.frames.back().t_ns - flight.frames.front().t_ns);

  core::WriteTumTrajectory(out_dir / "trajectory_frames.tum", pipeline.frames());
  if (!pipeline.dead_reckoned_frames().empty()) {
    core::WriteTumTrajectory(out_dir / "trajectory_frames_imu.tum",
                             pipeline.dead_reckoned_frames());
  }
  core::WriteTumTrajectory(out_dir / "trajectory_keyframes.tum", pipeline.keyframes());
  core::WriteFileAtomic(out_dir / "keyframe_states.csv",
                        KeyframeStatesCsv(pipeline.keyframe_states(), pipeline.time_offset_ns()));
  if (config.backend.window.covariance) {
    core::WriteFileAtomic(
        out_dir / "keyframe_covariances.csv",
        KeyframeCovariancesCsv(pipeline.keyframe_covariances(), pipeline.time_offset_ns()));
  }
  core::WriteFileAtomic(out_dir / "frames.csv", FrameLogCsv(pipeline.frame_log()));
  if (config.run.record_measurements) {
    WriteRecordedMeasurements(out_dir / "measurements", Recording(pipeline, options, dataset));
  }
  for (const ProducerLog& log : pipeline.producer_logs()) {
    if (!log.header.empty()) {
      core::WriteFileAtomic(out_dir / (log.name + ".csv"), ProducerLogCsv(log));
    }
  }
  core::WriteFileAtomic(out_dir / "config.yaml", core::ConfigToYaml(config));
  RunEvaluation evaluation;
  if (ground_truth) {
    evaluation = EvaluateRun(pipeline, dataset, ground_truth->poses, out_dir);
    for (const std::string& error : evaluation.errors) {
      std::cout << "not evaluated: " << error << "\n";
    }
    if (!evaluation.alignment) std::cout << "eval.json and eval.png not written\n";
    std::cout << "\n";
  }
  Json map;
  if (pipeline.map()) {
    map = WriteMapOutputs(*pipeline.map(), pipeline.keyframes(), out_dir);
    const fs::path truth_dir = fs::path(options.dataset_dir) / "landing_truth";
    if (evaluation.alignment && fs::exists(truth_dir / "landing_truth.yaml")) {
      map["truth"] = EvaluateMapWithTruth(pipeline, ground_truth->poses, *evaluation.alignment,
                                          sim::ReadLandingTruth(truth_dir));
    }
  }
  Json report = ReportJson(options, pipeline, run, dataset, evaluation.metrics, map);
  report["dataset_checks"] = DatasetChecksJson(summary, dataset, images_check.rejects(), warnings);
  if (!evaluation.errors.empty()) report["metrics_errors"] = evaluation.errors;
  const Json consistency = ConsistencyJson(pipeline, dataset, out_dir);
  if (!consistency.is_null()) report["consistency"] = consistency;
  core::WriteFileAtomic(out_dir / "report.json", report.dump(2) + "\n");
  const std::string text = ReportText(report);
  core::WriteFileAtomic(out_dir / "report.md", "# perch run\n\n```\n" + text + "```\n");
  std::cout << text << "\noutputs in " << out_dir.string() << "/\n";
  return kExitOk;
}

}  // namespace

void AddRunCommand(CLI::App& app, CommandRunner* run) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Estimate a recorded flight: visual frontend -> sliding window (-> batch smoothing)");
  cmd->add_option("--dataset", options->dataset_dir, "EuRoC/ASL dataset folder (with mav0/)")
      ->required();
  cmd->add_option("--config", options->config_path,
                  "pipeline config, e.g. configs/vio.yaml (see configs/)")
      ->required();
  cmd->add_option("--out", options->out_dir, "run folder for the outputs")->required();
  AddSetOption(cmd, &options->assignments);
  cmd->add_option("--max-frames", options->max_frames, "process only the first N frames (0: all)")
      ->check(Count(kMaxFrames))
      ->capture_default_str();
  cmd->add_option("--start-time", options->start_time_s,
                  "start the replay this many seconds after the first stereo frame (a flight "
                  "in the middle: IMU pipelines then start in motion)")
      ->check(FiniteRange(0.0, 1e6))
      ->capture_default_str();
  cmd->add_flag("--force", options->force,
                "write into a non-empty folder, replacing an earlier run's outputs");
  cmd->add_flag("--quiet", options->quiet, "no progress on stderr");
  cmd->add_flag("--strict", options->strict, "any rejected dataset row is an error");
  cmd->add_option("--max-rejected-fraction", options->max_rejected_fraction,
                  "largest fraction of rejected rows per dataset table")
      ->check(FiniteRange(0.0, 1.0))
      ->capture_default_str();
  cmd->add_flag("--preload", options->preload,
                "decode all images before the replay, so that the timings and the real-time "
                "factor measure the pipeline alone (memory: about 0.7 MB per 752x480 pair)");
  cmd->callback([options, run] { *run = [options] { return RunRun(*options); }; });
}

}  // namespace perch::tools
