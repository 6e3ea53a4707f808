// `perch simulate --out DIR [--config FILE] ...`: writes a synthetic flight (stereo images,
// IMU, ground truth, landing truth) as an EuRoC dataset that `perch info` and `perch run`
// read. The config and the command-line overrides are checked before anything is written;
// a non-empty DIR is refused unless --force.

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <system_error>

#include "core/config.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "sim/flight_config.h"
#include "sim/simulation.h"
#include "sim/trajectory.h"
#include "tools/command.h"
#include "tools/option_checks.h"
#include "tools/progress.h"
#include "tools/run_outputs.h"

namespace perch::tools {
namespace {

using Clock = core::SteadyClock;

struct SimulateOptions {
  std::string config_path;
  std::vector<std::string> assignments;  // --set
  std::string out_dir;
  std::optional<int64_t> seed;
  std::optional<double> duration_s;
  bool no_images = false;
  bool depth = false;
  bool force = false;
  bool quiet = false;
};

using core::SecondsSince;

sim::SimulationConfig LoadConfig(const SimulateOptions& options) {
  sim::SimulationConfig config;
  if (!options.config_path.empty()) {
    config = core::LoadConfigFile<sim::SimulationConfig>(options.config_path);
  }
  core::ApplyConfigAssignments(options.assignments, &config);
  if (options.seed) config.seed = *options.seed;
  if (options.duration_s) config.flight.duration_s = *options.duration_s;
  if (options.no_images) config.output.images = false;
  if (options.depth) config.output.depth = true;
  try {
    config.Validate();
  } catch (const core::ConfigValueError& e) {
    throw core::ConfigError("command line: " + e.key() + ": " + e.what());
  }
  return config;
}

int RunSimulate(const SimulateOptions& options) {
  const Clock::time_point start = Clock::now();
  const sim::SimulationConfig config = LoadConfig(options);
  sim::PlanFlight(config.flight);  // plan errors before touching the output folder
  const std::filesystem::path out_dir(options.out_dir);
  PrepareOutputFolder(out_dir, options.force, {"mav0", "landing_truth", "scenario.yaml"});

  if (!options.quiet) {
    std::fprintf(stderr, "simulating a %.1f s flight: building the scene, IMU and ground truth\n",
                 config.flight.duration_s);
  }
  ProgressReporter progress(!options.quiet, "rendering", "rendered", "frames");
  const sim::SimulationSummary summary = sim::RunSimulation(
      config, out_dir, [&](size_t done, size_t total) { progress(done, total); });
  std::printf(
      "wrote %s: %.1f s flight, %zu frames (%zu cam0 and %zu cam1 images, %zu pairs and %zu right "
      "images dropped), %zu IMU samples (%zu in gaps), %zu ground-truth rows, %zu of %zu "
      "landing cells safe, in %.1f s\n",
      out_dir.string().c_str(), summary.duration_s, summary.frames, summary.left_images,
      summary.right_images, summary.dropped_frames, summary.dropped_right, summary.imu_samples,
      summary.imu_gap_samples, summary.ground_truth_rows, summary.safe_landing_cells,
      summary.landing_cells, SecondsSince(start));
  return kExitOk;
}

}  // namespace

void AddSimulateCommand(CLI::App& app, CommandRunner* run) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* simulate = app.add_subcommand(
      "simulate",
      "Write a synthetic flight over procedural terrain (stereo images, IMU, ground truth, "
      "landing truth, scenario.yaml) as an EuRoC dataset; the same config and seed give "
      "byte-identical files");
  simulate
      ->add_option("--config", options->config_path,
                   "scenario YAML (configs/sim/short.yaml, survey.yaml, long.yaml); "
                   "default: the built-in 90 s survey")
      ->check(CLI::ExistingFile);
  AddSetOption(simulate, &options->assignments);
  simulate
      ->add_option("--out", options->out_dir,
                   "output folder (gets mav0/, landing_truth/, "
                   "scenario.yaml)")
      ->required();
  simulate
      ->add_option("--seed", options->seed,
                   "seed of all randomness (scene, noise, faults); overrides the config's")
      ->check(CLI::NonNegativeNumber);
  simulate
      ->add_option("--duration", options->duration_s,
                   "flight length [s]; the survey pattern fills what the hovers, climb and "
                   "descent leave; overrides flight.duration_s")
      ->check(PositiveFinite(sim::FlightConfig::kMaxDurationS));
  simulate->add_flag("--no-images", options->no_images,
                     "skip rendering: calibration, IMU, ground truth and landing truth only "
                     "(camera tables stay empty)");
  simulate->add_flag("--depth", options->depth,
                     "also write cam0 ground-truth disparity: mav0/cam0/depth/<t>.png, uint16 "
                     "disparity * 256, 0 = no surface");
  simulate->add_flag("--force", options->force,
                     "write into a non-empty folder, replacing an earlier simulation's mav0/, "
                     "landing_truth/ and scenario.yaml");
  simulate->add_flag("--quiet", options->quiet, "no progress on stderr");
  simulate->callback([options, run] { *run = [options] { return RunSimulate(*options); }; });
}

}  // namespace perch::tools
