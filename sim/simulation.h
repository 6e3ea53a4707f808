#pragma once
// A whole simulated flight: plans the trajectory, builds the scene, simulates the IMU and
// the faults, renders the stereo frames and writes everything as an EuRoC dataset
// (sim/dataset_writer.h) plus
//   <dir>/landing_truth/   the scene's landing map (sim/landing_truth.h)
//   <dir>/scenario.yaml    the effective SimulationConfig (core::ConfigToYaml)
//
// Timing: true capture times are t_k = round(k * 1e9 / rate) ns from the start of the
// flight for cameras and IMU alike; stamps add config.start_time_ns. Camera stamps also
// carry the configured time offset and jitter (sim/flight_config.h FaultConfig); images
// are rendered at the true capture time (with sensors.exposure_time_s, over the exposure
// centred on it; sim/motion_blur.h). Ground truth is written at every IMU time, including
// those an IMU gap removed from imu0; its biases are the random walk's, without the
// vibration and replayed residual that the readings also carry. Images are rendered with
// the true calibration (sensors), sensor.yaml gets it with the configured calibration errors
// (SimulationConfig::WrittenCamera).
//
// Determinism: every random number comes from streams derived from config.seed, and image
// noise is a function of (seed, frame, pixel), so the same config writes byte-identical
// files whatever the thread count.

#include <cstddef>
#include <filesystem>
#include <functional>

#include "sim/flight_config.h"

namespace perch::sim {

struct SimulationSummary {
  double duration_s = 0.0;
  size_t frames = 0;       // camera trigger times
  size_t left_images = 0;  // images written (0 without images)
  size_t right_images = 0;
  size_t dropped_frames = 0;
  size_t dropped_right = 0;  // right images dropped from pairs that were kept
  size_t imu_samples = 0;    // written to imu0
  size_t imu_gap_samples = 0;
  size_t ground_truth_rows = 0;
  size_t landing_cells = 0;
  size_t safe_landing_cells = 0;
};

// Called after each rendered frame with (frames done, frames to render).
using SimulationProgress = std::function<void(size_t, size_t)>;

// Writes the flight of `config` (Validate()d) into `out_dir`, created if missing; files of
// the same names are replaced. All checks that can fail on the config (the plan, the
// scene, the flight staying over the terrain, the landing truth, the IMU residual) run
// before the first file is written. Throws core::DegenerateInputError for a flight that
// cannot be simulated, core::InputError for an unreadable texture image or IMU residual,
// core::OutputError on write failure.
SimulationSummary RunSimulation(const SimulationConfig& config,
                                const std::filesystem::path& out_dir,
                                const SimulationProgress& progress = {});

}  // namespace perch::sim
