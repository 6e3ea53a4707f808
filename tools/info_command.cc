// `perch info DATASET`: what an EuRoC dataset holds (streams, rejected rows, calibration),
// read with the same checks as `perch run`. The report is printed even when the dataset
// fails the checks, so the user sees why; the command then fails with InputError.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/euroc_dataset.h"
#include "core/time.h"
#include "tools/command.h"
#include "tools/dataset_checks.h"
#include "tools/option_checks.h"
#include "tools/text_table.h"

namespace perch::tools {
namespace {

using core::EurocSummary;
using core::RowRejects;
using core::StreamStats;

constexpr size_t kShownMessages = 3;
// A second: far beyond any stereo rig's stamp difference, and far from int64 overflow.
constexpr double kMaxPairToleranceMs = 1000.0;

struct InfoOptions {
  std::string dataset;
  core::EurocReadOptions read;
  double pair_tolerance_ms = static_cast<double>(read.stereo_pair_tolerance_ns) * 1e-6;
  std::string json_path;
};

// Shortest text that reads back as the same double (calibration values as in the file).
std::string Number(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string Scientific(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.4e", value);
  return buffer;
}

// Exact seconds from integer nanoseconds ("1403715273.262142976").
std::string Seconds(int64_t t_ns) {
  const int64_t magnitude = t_ns < 0 ? -t_ns : t_ns;
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%s%lld.%09lld", t_ns < 0 ? "-" : "",
                static_cast<long long>(magnitude / core::kNsPerSecond),
                static_cast<long long>(magnitude % core::kNsPerSecond));
  return buffer;
}

const char* LayoutName(core::GroundTruthLayout layout) {
  switch (layout) {
    case core::GroundTruthLayout::kStateEstimate:
      return "17-column state estimate: pose, velocity, biases";
    case core::GroundTruthLayout::kPose:
      return "8-column pose";
    case core::GroundTruthLayout::kPosition:
      break;
  }
  return "4-column position";
}

std::string GroundTruthFolder(const EurocSummary& summary) {
  return summary.ground_truth_csv.parent_path().filename().string();
}

double RotationAngleDeg(const core::SE3d& T) {
  const Eigen::Quaterniond& q = T.quaternion();
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w())) * 180.0 / M_PI;
}

double StereoBaselineM(const core::StereoRigCalibration& rig) {
  return (rig.left.T_body_cam.inverse() * rig.right.T_body_cam).translation().norm();
}

const char* DistortionName(core::DistortionModel model) {
  switch (model) {
    case core::DistortionModel::kRadialTangential:
      return "radial-tangential";
    case core::DistortionModel::kEquidistant:
      return "equidistant";
    case core::DistortionModel::kNone:
      break;
  }
  return "none";
}

void PrintStreams(std::ostream& out, const EurocSummary& summary) {
  out << "streams\n";
  TextTable table({"stream", "count", "first [s]", "last [s]", "duration [s]", "mean rate [Hz]",
                   "largest gap [ms]", "gaps > 1.5x"},
                  "lrrrrrrr");
  for (const NamedStream& stream : Streams(summary)) {
    const StreamStats& s = *stream.stats;
    if (s.count() == 0) {
      table.Row({stream.name, "0", "-", "-", "-", "-", "-", "-"});
      continue;
    }
    table.Row({stream.name, std::to_string(s.count()), Seconds(s.first_t_ns()),
               Seconds(s.last_t_ns()), Fixed(core::NsToSeconds(s.duration_ns()), 3),
               Fixed(s.MeanRateHz(), 3), Fixed(static_cast<double>(s.largest_gap_ns()) * 1e-6, 3),
               std::to_string(s.LongGaps())});
  }
  if (summary.ground_truth_csv.empty()) table.Row({"ground truth", "none"});
  table.Print(out);
  if (!summary.ground_truth_csv.empty()) {
    out << "  ground truth: " << GroundTruthFolder(summary) << " ("
        << LayoutName(summary.ground_truth_layout) << ")\n";
  }
}

void PrintRejects(std::ostream& out, const EurocSummary& summary) {
  out << "\nrejected rows\n";
  TextTable table({"table", "accepted", "rejected", "fraction", "by kind"}, "lrrrl");
  for (const NamedStream& stream : Streams(summary)) {
    const RowRejects& r = *stream.rejects;
    table.Row({stream.name, std::to_string(r.accepted()), std::to_string(r.rejected()),
               Fixed(r.RejectedFraction() * 100.0, 2) + " %", KindCounts(r)});
  }
  table.Print(out);
  out << "  unpaired frames: " << summary.unpaired_left << " cam0, " << summary.unpaired_right
      << " cam1\n";
  for (const NamedStream& stream : Streams(summary)) {
    const RowRejects& r = *stream.rejects;
    if (r.rejected() == 0) continue;
    out << "  " << stream.name << ":\n";
    const size_t shown = std::min(kShownMessages, r.messages().size());
    for (size_t i = 0; i < shown; ++i) out << "    " << r.messages()[i] << "\n";
    if (r.rejected() > shown) out << "    ... " << r.rejected() - shown << " more\n";
  }
}

void PrintCalibration(std::ostream& out, const core::StereoRigCalibration& rig) {
  out << "\ncalibration\n";
  TextTable cameras(
      {"camera", "resolution [px]", "rate [Hz]", "fx", "fy", "cx", "cy", "distortion"}, "lrrrrrrl");
  for (const core::CameraCalibration* camera : {&rig.left, &rig.right}) {
    std::string distortion = DistortionName(camera->distortion_model);
    for (double c : camera->distortion) distortion += " " + Number(c);
    cameras.Row({camera->name,
                 std::to_string(camera->width) + " x " + std::to_string(camera->height),
                 Number(camera->rate_hz), Number(camera->fx), Number(camera->fy),
                 Number(camera->cx), Number(camera->cy), distortion});
  }
  cameras.Print(out);

  out << "\n";
  TextTable extrinsics({"T_body_sensor", "x [m]", "y [m]", "z [m]", "rotation [deg]"}, "lrrrr");
  const std::vector<std::pair<std::string, const core::SE3d*>> sensors = {
      {rig.left.name, &rig.left.T_body_cam},
      {rig.right.name, &rig.right.T_body_cam},
      {"imu0", &rig.imu.T_body_imu}};
  for (const auto& [name, T] : sensors) {
    const Eigen::Vector3d& p = T->translation();
    extrinsics.Row(
        {name, Fixed(p.x(), 6), Fixed(p.y(), 6), Fixed(p.z(), 6), Fixed(RotationAngleDeg(*T), 3)});
  }
  extrinsics.Print(out);
  out << "  stereo baseline: " << Fixed(StereoBaselineM(rig), 6) << " m\n\n";

  TextTable imu({"imu0 (rate " + Number(rig.imu.rate_hz) + " Hz)", "value", "unit"}, "lrl");
  imu.Row({"gyroscope noise density", Scientific(rig.imu.gyro_noise_density), "rad/s/sqrt(Hz)"});
  imu.Row({"gyroscope random walk", Scientific(rig.imu.gyro_random_walk), "rad/s^2/sqrt(Hz)"});
  imu.Row(
      {"accelerometer noise density", Scientific(rig.imu.accel_noise_density), "m/s^2/sqrt(Hz)"});
  imu.Row({"accelerometer random walk", Scientific(rig.imu.accel_random_walk), "m/s^3/sqrt(Hz)"});
  imu.Print(out);
}

nlohmann::json StreamJson(const StreamStats& s) {
  return {{"count", s.count()},
          {"first_t_ns", s.first_t_ns()},
          {"last_t_ns", s.last_t_ns()},
          {"duration_s", core::NsToSeconds(s.duration_ns())},
          {"mean_rate_hz", s.MeanRateHz()},
          {"nominal_period_ns", s.NominalPeriodNs()},
          {"largest_gap_ns", s.largest_gap_ns()},
          {"gaps_over_1_5_nominal", s.LongGaps()}};
}

nlohmann::json TransformJson(const core::SE3d& T) {
  const Eigen::Vector3d& p = T.translation();
  const Eigen::Quaterniond& q = T.quaternion();
  return {{"translation_m", {p.x(), p.y(), p.z()}},
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
          {"rotation_deg", RotationAngleDeg(T)}};
}

nlohmann::json CameraJson(const core::CameraCalibration& c) {
  return {{"resolution", {c.width, c.height}},
          {"rate_hz", c.rate_hz},
          {"intrinsics", {c.fx, c.fy, c.cx, c.cy}},
          {"distortion_model", DistortionName(c.distortion_model)},
          {"distortion_coefficients", c.distortion},
          {"T_body_cam", TransformJson(c.T_body_cam)}};
}

nlohmann::json ReportJson(const core::EurocDataset& dataset, const EurocSummary& summary,
                          const std::string& failure) {
  const core::StereoRigCalibration& rig = dataset.calibration();
  const core::EurocReadOptions& read = dataset.options();
  nlohmann::json streams = nlohmann::json::object();
  for (const NamedStream& stream : Streams(summary))
    streams[stream.name] = StreamJson(*stream.stats);
  nlohmann::json ground_truth = nullptr;
  if (!summary.ground_truth_csv.empty()) {
    ground_truth = {{"folder", GroundTruthFolder(summary)},
                    {"layout", LayoutName(summary.ground_truth_layout)}};
  }
  return {{"dataset", dataset.mav0_dir().string()},
          {"options",
           {{"stereo_pair_tolerance_ns", read.stereo_pair_tolerance_ns},
            {"max_rejected_fraction", read.max_rejected_fraction},
            {"strict", read.strict},
            {"check_image_files", read.check_image_files}}},
          {"streams", streams},
          {"ground_truth", ground_truth},
          {"rejects", RejectsByTableJson(summary)},
          {"unpaired", {{"cam0", summary.unpaired_left}, {"cam1", summary.unpaired_right}}},
          {"warnings", core::RateWarnings(summary, rig)},
          {"calibration",
           {{"cam0", CameraJson(rig.left)},
            {"cam1", CameraJson(rig.right)},
            {"stereo_baseline_m", StereoBaselineM(rig)},
            {"imu0",
             {{"rate_hz", rig.imu.rate_hz},
              {"gyroscope_noise_density", rig.imu.gyro_noise_density},
              {"gyroscope_random_walk", rig.imu.gyro_random_walk},
              {"accelerometer_noise_density", rig.imu.accel_noise_density},
              {"accelerometer_random_walk", rig.imu.accel_random_walk},
              {"T_body_imu", TransformJson(rig.imu.T_body_imu)}}}}},
          {"checks", {{"passed", failure.empty()}, {"error", failure}}}};
}

int RunInfo(const InfoOptions& options) {
  core::EurocReadOptions read = options.read;
  read.stereo_pair_tolerance_ns = std::llround(options.pair_tolerance_ms * 1e6);
  const core::EurocDataset dataset(options.dataset, read);
  const EurocSummary summary = dataset.Summarize();
  std::string failure;
  try {
    summary.Enforce(read);
  } catch (const core::InputError& e) {
    failure = e.what();
  }

  std::ostringstream out;
  out << "dataset: " << dataset.mav0_dir().string() << "\n\n";
  PrintStreams(out, summary);
  for (const std::string& warning : core::RateWarnings(summary, dataset.calibration())) {
    out << "  warning: " << warning << "\n";
  }
  PrintRejects(out, summary);
  PrintCalibration(out, dataset.calibration());
  out << "\nchecks: " << (failure.empty() ? "passed" : "FAILED") << " (max rejected fraction "
      << Number(read.max_rejected_fraction) << " per table, strict " << (read.strict ? "on" : "off")
      << ", stereo pair tolerance " << Number(options.pair_tolerance_ms) << " ms)\n";
  std::cout << out.str() << std::flush;

  if (!options.json_path.empty()) {
    core::WriteFileAtomic(options.json_path, ReportJson(dataset, summary, failure).dump(2) + "\n");
  }
  if (!failure.empty()) throw core::InputError(failure);
  return kExitOk;
}

}  // namespace

void AddInfoCommand(CLI::App& app, CommandRunner* run) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* info = app.add_subcommand(
      "info",
      "Show what an EuRoC dataset holds (streams, rejected rows, calibration); exits "
      "with 3 after the report when the dataset fails the checks");
  info->add_option("DATASET", options->dataset, "dataset folder (the one holding mav0, or mav0)")
      ->required();
  info->add_flag("--strict", options->read.strict, "fail on any rejected row or unpaired frame");
  info->add_option("--max-rejected-fraction", options->read.max_rejected_fraction,
                   "largest fraction of rejected rows per table")
      ->check(FiniteRange(0.0, 1.0))
      ->capture_default_str();
  info->add_option("--pair-tolerance-ms", options->pair_tolerance_ms,
                   "largest cam0/cam1 stamp difference of a stereo pair [ms]")
      ->check(FiniteRange(0.0, kMaxPairToleranceMs))
      ->capture_default_str();
  info->add_option("--json", options->json_path, "also write the report as JSON to this file");
  info->callback([options, run] { *run = [options] { return RunInfo(*options); }; });
}

}  // namespace perch::tools
