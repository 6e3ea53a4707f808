#include "sim/simulation.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "core/euroc_dataset.h"
#include "core/lie.h"
#include "core/sensor_yaml.h"
#include "core/time.h"
#include "core/trajectory_io.h"
#include "sim/imu_residual.h"
#include "sim/imu_simulator.h"
#include "sim/trajectory.h"
#include "tests/support/test_data.h"

namespace perch::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A 1.5 s flight over a 16 x 16 m scene with small images, so a run takes well under 1 s.
SimulationConfig TinyConfig() {
  SimulationConfig config;
  config.seed = 3;
  TerrainConfig& terrain = config.scene.terrain;
  terrain.size_x_m = terrain.size_y_m = 16.0;
  terrain.cell_size_m = 0.05;
  config.scene.texture.texel_size_m = 0.02;
  ObstacleConfig& obstacles = config.scene.obstacles;
  obstacles.num_boxes = obstacles.num_ramps = obstacles.num_pads = 1;
  obstacles.num_tables = obstacles.num_rock_patches = obstacles.num_vegetation_patches = 0;
  config.landing_truth.cell_size_m = 0.5;
  FlightConfig& flight = config.flight;
  flight.duration_s = 1.5;
  flight.altitude = flight.start_altitude = flight.descent_altitude = 4.0;
  flight.initial_hover_s = flight.final_hover_s = 0.2;
  flight.knot_spacing_s = 0.3;
  flight.speed = 1.5;
  flight.lawnmower.lanes = 1;
  flight.lawnmower.lane_length = 4.0;
  flight.start = {-2.0, 0.0};
  SensorConfig& sensors = config.sensors;
  sensors.width = 160;
  sensors.height = 100;
  sensors.fx = sensors.fy = 100.0;
  sensors.cx = 79.5;
  sensors.cy = 49.5;
  return config;
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Relative path -> bytes of every file under `dir`.
std::map<std::string, std::string> ReadTree(const std::filesystem::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      files[std::filesystem::relative(entry.path(), dir).string()] = ReadFile(entry.path());
    }
  }
  return files;
}

size_t DataRows(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  size_t rows = 0;
  while (std::getline(in, line)) rows += !line.empty() && line[0] != '#';
  return rows;
}

TEST(SimulationTest, WritesAnEurocDatasetThatTheReadersAccept) {
  const SimulationConfig config = TinyConfig();
  const std::filesystem::path dir = test::MakeTempDir() / "flight";
  const SimulationSummary summary = RunSimulation(config, dir);
  EXPECT_EQ(summary.frames, 31u);  // 1.5 s at 20 Hz, both ends included
  EXPECT_EQ(summary.left_images, 31u);
  EXPECT_EQ(summary.right_images, 31u);
  EXPECT_EQ(summary.imu_samples, 301u);
  EXPECT_EQ(summary.ground_truth_rows, 301u);
  EXPECT_GT(summary.landing_cells, 0u);

  const core::EurocDataset dataset(dir);
  const core::EurocSummary streams = dataset.Summarize();
  EXPECT_NO_THROW(streams.Enforce(dataset.options()));
  EXPECT_EQ(streams.stereo.count(), 31u);
  EXPECT_EQ(streams.imu.count(), 301u);
  EXPECT_EQ(streams.ground_truth.count(), 301u);
  EXPECT_EQ(streams.ground_truth_layout, core::GroundTruthLayout::kStateEstimate);
  EXPECT_EQ(streams.stereo.first_t_ns(), config.start_time_ns);
  EXPECT_EQ(streams.imu.NominalPeriodNs(), 5'000'000);
  const core::StereoRigCalibration& rig = dataset.calibration();
  EXPECT_EQ(rig.left.width, 160);
  EXPECT_DOUBLE_EQ(rig.left.fx, 100.0);
  EXPECT_NEAR((rig.left.T_body_cam.inverse() * rig.right.T_body_cam).translation().x(), 0.11,
              1e-12);
  EXPECT_DOUBLE_EQ(rig.imu.gyro_noise_density, config.sensors.gyro_noise_density);

  // Ground truth: the planned trajectory at the IMU stamps, with the true biases.
  const FlightTrajectory trajectory = PlanFlight(config.flight);
  core::GroundTruthCsvReader truth(dataset.ground_truth_csv());
  core::GroundTruthState state;
  ASSERT_TRUE(truth.Next(&state));
  const auto expected = trajectory.At(0);
  EXPECT_EQ(state.t_ns, config.start_time_ns);
  EXPECT_NEAR((state.T_world_body.translation() - expected.p_world).norm(), 0.0, 1e-12);
  EXPECT_NEAR((state.T_world_body.rotationMatrix() - expected.R_world_body).norm(), 0.0, 1e-12);
  EXPECT_NEAR((state.gyro_bias - Eigen::Vector3d(0.002, -0.001, 0.0015)).norm(), 0.0, 1e-15);
  const core::LoadedTrajectory poses = core::ReadTrajectory(dataset.ground_truth_csv());
  EXPECT_EQ(poses.format, core::TrajectoryFormat::kEuroc);
  EXPECT_EQ(poses.poses.size(), 301u);

  // Images: the configured size, with texture in them.
  core::StereoFrame frame;
  auto stereo = dataset.ReadStereo();
  ASSERT_TRUE(stereo.Next(&frame));
  const cv::Mat left = cv::imread(frame.left_path.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(left.type(), CV_8UC1);
  EXPECT_EQ(left.cols, 160);
  EXPECT_EQ(left.rows, 100);
  cv::Scalar mean, stddev;
  cv::meanStdDev(left, mean, stddev);
  EXPECT_GT(stddev[0], 5.0);

  // The scenario file reads back as the same config; the landing truth is there.
  const auto scenario = core::LoadConfigFile<SimulationConfig>(dir / "scenario.yaml");
  EXPECT_EQ(core::ConfigToYaml(scenario), core::ConfigToYaml(config));
  EXPECT_TRUE(std::filesystem::exists(dir / "landing_truth" / "landing_truth.yaml"));
  EXPECT_TRUE(std::filesystem::exists(dir / "landing_truth" / "safe.png"));
}

TEST(SimulationTest, SameSeedWritesIdenticalBytesAndOtherSeedsDiffer) {
  const std::filesystem::path root = test::MakeTempDir();
  SimulationConfig config = TinyConfig();
  RunSimulation(config, root / "a");
  RunSimulation(config, root / "b");
  config.seed = 4;
  RunSimulation(config, root / "c");

  const auto a = ReadTree(root / "a");
  const auto b = ReadTree(root / "b");
  const auto c = ReadTree(root / "c");
  ASSERT_GT(a.size(), 70u);  // 62 images, 3 tables, 3 calibrations, ground truth, ...
  EXPECT_TRUE(a == b);
  for (const char* file : {"mav0/imu0/data.csv", "mav0/state_groundtruth_estimate0/data.csv",
                           "mav0/cam0/data/1000000000000000000.png",
                           "mav0/cam1/data/1000000000000000000.png", "landing_truth/height.tiff"}) {
    ASSERT_EQ(a.count(file), 1u) << file;
    EXPECT_NE(a.at(file), c.at(file)) << file;
  }
  // Only the seed line of the scenario differs.
  EXPECT_NE(a.at("scenario.yaml"), c.at("scenario.yaml"));
}

TEST(SimulationTest, FaultsDropFramesAndImuSamplesAndShiftStamps) {
  SimulationConfig config = TinyConfig();
  config.flight.duration_s = 2.0;
  config.faults.drop_frame_probability = 0.2;
  config.faults.drop_right_probability = 0.2;
  config.faults.imu_gaps = 2;
  config.faults.imu_gap_duration_s = 0.1;
  config.faults.camera_time_offset_s = 0.004;
  config.faults.timestamp_jitter_s = 0.001;
  const std::filesystem::path dir = test::MakeTempDir() / "faults";
  const SimulationSummary summary = RunSimulation(config, dir);
  EXPECT_EQ(summary.frames, 41u);
  EXPECT_GT(summary.dropped_frames, 0u);
  EXPECT_GT(summary.dropped_right, 0u);
  EXPECT_EQ(summary.left_images, summary.frames - summary.dropped_frames);
  EXPECT_EQ(summary.right_images, summary.left_images - summary.dropped_right);
  EXPECT_GE(summary.imu_gap_samples, 20u);  // two gaps of 20 samples, perhaps overlapping
  EXPECT_LE(summary.imu_gap_samples, 40u);
  EXPECT_EQ(summary.imu_samples + summary.imu_gap_samples, 401u);
  EXPECT_EQ(summary.ground_truth_rows, 401u);  // ground truth has no gaps

  EXPECT_EQ(DataRows(dir / "mav0/cam0/data.csv"), summary.left_images);
  EXPECT_EQ(DataRows(dir / "mav0/cam1/data.csv"), summary.right_images);
  EXPECT_EQ(DataRows(dir / "mav0/imu0/data.csv"), summary.imu_samples);
  core::EurocReadOptions options;
  options.max_rejected_fraction = 0.5;  // unpaired left frames are expected here
  const core::EurocDataset dataset(dir, options);
  const core::EurocSummary streams = dataset.Summarize();
  EXPECT_EQ(streams.stereo.count(), summary.right_images);
  EXPECT_EQ(streams.unpaired_left, summary.dropped_right);
  EXPECT_GE(streams.imu.LongGaps(), 1u);
  // Camera stamps: true time + 4 ms offset + jitter clipped at 3 ms.
  core::CameraCsvReader cam0(dir / "mav0" / "cam0", true);
  int64_t t_ns = 0;
  std::filesystem::path image;
  while (cam0.Next(&t_ns, &image)) {
    const int64_t from_start = t_ns - config.start_time_ns;
    const int64_t nearest_trigger = (from_start + 25'000'000) / 50'000'000 * 50'000'000;
    EXPECT_NEAR(static_cast<double>(from_start - nearest_trigger), 4e6, 3e6 + 1);
  }
}

TEST(SimulationTest, DepthIsTheDisparityOfTheGround) {
  SimulationConfig config = TinyConfig();
  config.output.depth = true;
  config.flight.initial_hover_s = 1.0;  // longer than the spline's reach: level at t = 0
  config.scene.terrain.relief_m = 0.0;
  config.scene.obstacles.num_boxes = config.scene.obstacles.num_ramps = 0;
  config.scene.obstacles.num_pads = 0;
  const std::filesystem::path dir = test::MakeTempDir() / "depth";
  RunSimulation(config, dir);
  const cv::Mat disparity =
      cv::imread((dir / "mav0/cam0/depth/1000000000000000000.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(disparity.type(), CV_16UC1);
  // Level ground 3.95 m below cam0 (the camera sits 5 cm below the body).
  const double expected = 100.0 * 0.11 / 3.95 * 256.0;
  EXPECT_NEAR(disparity.at<uint16_t>(50, 80), expected, 0.01 * expected);
}

TEST(SimulationTest, PresetsLoadAndPlanTheirDurations) {
  for (const auto& [name, duration_s] :
       std::vector<std::pair<std::string, double>>{{"short", 12.0},
                                                   {"survey", 90.0},
                                                   {"long", 300.0},
                                                   {"realistic", 40.0},
                                                   {"inflight", 40.0},
                                                   {"takeoff", 40.0}}) {
    const auto config = core::LoadConfigFile<SimulationConfig>(test::SourceDir() / "configs" /
                                                               "sim" / (name + ".yaml"));
    EXPECT_DOUBLE_EQ(config.flight.duration_s, duration_s) << name;
    EXPECT_EQ(PlanFlight(config.flight).duration_ns(), core::SecondsToNs(duration_s)) << name;
  }
  // The built-in defaults are the survey preset.
  EXPECT_EQ(core::ConfigToYaml(core::LoadConfigFile<SimulationConfig>(
                test::SourceDir() / "configs" / "sim" / "survey.yaml")),
            core::ConfigToYaml(SimulationConfig{}));
}

TEST(SimulationTest, RealismKeysAreValidatedWithKeyAndValue) {
  const auto error = [](const std::string& yaml) {
    SimulationConfig config;
    try {
      core::ApplyConfigYaml(yaml, "sim.yaml", &config);
    } catch (const core::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("sensors:\n  vibration:\n    accel_amplitudes: [1, 2]\n"),
            "sim.yaml:3:23: sensors.vibration.accel_amplitudes: must hold x y z per harmonic, a "
            "multiple of 3 numbers (got 2)");
  EXPECT_EQ(error("sensors:\n  motion_blur_max_samples: 4\n"),
            "sim.yaml:2:28: sensors.motion_blur_max_samples: must be an odd number, at least 1 "
            "(got 4)");
  EXPECT_EQ(error("sensors:\n  exposure_time_s: 0.06\n"),
            "sim.yaml:2:20: sensors.exposure_time_s: must be shorter than the camera period, 0.05 "
            "s (got 0.06)");
  EXPECT_EQ(error("flight:\n  start_offset_s: -1\n"),
            "sim.yaml:2:19: flight.start_offset_s: must be at least 0 (got -1)");
  EXPECT_EQ(error("faults:\n  calibration_rotation_error_deg: [1, 2]\n"),
            "sim.yaml:2:35: faults.calibration_rotation_error_deg: must have 3 numbers (got 2)");
}

TEST(SimulationTest, RefusesAFlightOffTheTerrainBeforeWritingAnything) {
  SimulationConfig config = TinyConfig();
  config.flight.lawnmower.lane_length = 30.0;
  config.flight.knot_spacing_s = 0.5;
  config.flight.speed = 2.0;
  config.flight.duration_s = 6.0;
  const std::filesystem::path dir = test::MakeTempDir() / "off_terrain";
  try {
    RunSimulation(config, dir);
    FAIL() << "expected DegenerateInputError";
  } catch (const core::DegenerateInputError& e) {
    EXPECT_NE(std::string(e.what()).find("outside the terrain"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir));
}

std::vector<core::ImuSample> ReadImu(const std::filesystem::path& dir) {
  core::ImuCsvReader reader(dir / "mav0/imu0/data.csv");
  std::vector<core::ImuSample> samples;
  core::ImuSample sample;
  while (reader.Next(&sample)) samples.push_back(sample);
  return samples;
}

TEST(SimulationTest, VibrationAndResidualAddOntoTheReadingsOnly) {
  SimulationConfig config = TinyConfig();
  config.output.images = false;
  const std::filesystem::path root = test::MakeTempDir();
  RunSimulation(config, root / "plain");
  // A residual of 7 samples, replayed from its sample 3 (0.015 s at 200 Hz), cycling.
  Random random(1);
  std::vector<core::ImuSample> residual(7);
  for (size_t k = 0; k < residual.size(); ++k) {
    residual[k].t_ns = static_cast<int64_t>(k) * 5'000'000;
    residual[k].gyro = 0.01 * random.Gaussian3();
    residual[k].accel = 0.5 * random.Gaussian3();
  }
  WriteImuResidual(root / "residual.csv", residual);
  SimulationConfig replayed = config;
  replayed.sensors.imu_residual_file = (root / "residual.csv").string();
  replayed.sensors.imu_residual_start_s = 0.015;
  RunSimulation(replayed, root / "replayed");
  SimulationConfig vibrating = config;
  vibrating.sensors.vibration.accel_amplitudes = {1.0, 0.5, 0.8};
  vibrating.sensors.vibration.gyro_amplitudes = {0.01, 0.05, 0.01};
  RunSimulation(vibrating, root / "vibrating");

  const std::vector<core::ImuSample> plain = ReadImu(root / "plain");
  const std::vector<core::ImuSample> with_residual = ReadImu(root / "replayed");
  const std::vector<core::ImuSample> with_vibration = ReadImu(root / "vibrating");
  ASSERT_EQ(with_residual.size(), plain.size());
  ASSERT_EQ(with_vibration.size(), plain.size());
  double vibration_sq = 0.0;
  for (size_t k = 0; k < plain.size(); ++k) {
    const core::ImuSample& r = residual[(3 + k) % residual.size()];
    EXPECT_NEAR((with_residual[k].gyro - plain[k].gyro - r.gyro).norm(), 0.0, 1e-12) << k;
    EXPECT_NEAR((with_residual[k].accel - plain[k].accel - r.accel).norm(), 0.0, 1e-12) << k;
    vibration_sq += (with_vibration[k].accel - plain[k].accel).x() *
                    (with_vibration[k].accel - plain[k].accel).x();
  }
  EXPECT_NEAR(std::sqrt(vibration_sq / plain.size()), 1.0 / std::sqrt(2.0), 0.1);
  // The noise streams, the ground truth and its biases do not change.
  for (const char* dir : {"replayed", "vibrating"}) {
    EXPECT_EQ(ReadFile(root / dir / "mav0/state_groundtruth_estimate0/data.csv"),
              ReadFile(root / "plain/mav0/state_groundtruth_estimate0/data.csv"))
        << dir;
  }
}

TEST(SimulationTest, MissingResidualFileStopsBeforeWritingAnything) {
  SimulationConfig config = TinyConfig();
  const std::filesystem::path root = test::MakeTempDir();
  config.sensors.imu_residual_file = (root / "missing.csv").string();
  try {
    RunSimulation(config, root / "out");
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "sensors.imu_residual_file: " + (root / "missing.csv").string() +
                  ": no such file or folder (an IMU residual CSV or an EuRoC dataset) (relative "
                  "paths start at the working directory)");
  }
  EXPECT_FALSE(std::filesystem::exists(root / "out"));
}

TEST(SimulationTest, CalibrationErrorsChangeOnlyTheWrittenCalibration) {
  SimulationConfig config = TinyConfig();
  const std::filesystem::path root = test::MakeTempDir();
  RunSimulation(config, root / "true");
  FaultConfig& faults = config.faults;
  faults.calibration_focal_error_px = 1.5;
  faults.calibration_principal_point_error_px = {0.5, -0.25};
  faults.calibration_distortion_error = {0.01, 0.0, 0.0, 0.0};
  faults.calibration_rotation_error_deg = {0.0, 0.0, 0.5};
  faults.calibration_translation_error_m = {0.01, 0.0, -0.02};
  faults.calibration_baseline_error_m = 0.002;
  faults.calibration_stereo_rotation_error_deg = {0.1, 0.0, 0.0};
  RunSimulation(config, root / "miscalibrated");

  const auto truth = ReadTree(root / "true");
  const auto written = ReadTree(root / "miscalibrated");
  for (const auto& [file, bytes] : truth) {
    if (file.find("sensor.yaml") != std::string::npos || file == "scenario.yaml") continue;
    EXPECT_TRUE(written.at(file) == bytes) << file;  // images rendered with the true calibration
  }
  const core::StereoRigCalibration true_rig = core::EurocDataset(root / "true").calibration();
  const core::StereoRigCalibration rig = core::EurocDataset(root / "miscalibrated").calibration();
  EXPECT_DOUBLE_EQ(rig.left.fx, true_rig.left.fx + 1.5);
  EXPECT_DOUBLE_EQ(rig.right.fy, true_rig.right.fy + 1.5);
  EXPECT_DOUBLE_EQ(rig.left.cy, true_rig.left.cy - 0.25);
  ASSERT_EQ(rig.left.distortion.size(), 4u);
  EXPECT_DOUBLE_EQ(rig.left.distortion[0], 0.01);
  const core::SE3d left_error = true_rig.left.T_body_cam.inverse() * rig.left.T_body_cam;
  EXPECT_NEAR(core::AngleBetween(left_error.quaternion(), Eigen::Quaterniond::Identity()),
              0.5 * kPi / 180.0, 1e-12);
  EXPECT_NEAR((rig.left.T_body_cam.translation() - true_rig.left.T_body_cam.translation() -
               Eigen::Vector3d(0.01, 0.0, -0.02))
                  .norm(),
              0.0, 1e-12);
  const core::SE3d stereo = rig.left.T_body_cam.inverse() * rig.right.T_body_cam;
  EXPECT_NEAR(stereo.translation().x(), 0.112, 1e-12);
  EXPECT_NEAR(core::AngleBetween(stereo.quaternion(), Eigen::Quaterniond::Identity()),
              0.1 * kPi / 180.0, 1e-12);
}

TEST(SimulationTest, MotionBlurChangesTheImagesOnly) {
  SimulationConfig config = TinyConfig();
  config.flight.duration_s = 3.0;
  config.flight.initial_hover_s = 1.0;  // longer than the spline's reach: at rest at t = 0
  const std::filesystem::path root = test::MakeTempDir();
  RunSimulation(config, root / "sharp");
  config.sensors.exposure_time_s = 0.04;  // 1.5 m/s at 4 m, f = 100 px: 1.5 px
  RunSimulation(config, root / "blurred");
  const auto sharp = ReadTree(root / "sharp");
  const auto blurred = ReadTree(root / "blurred");
  EXPECT_TRUE(blurred.at("mav0/imu0/data.csv") == sharp.at("mav0/imu0/data.csv"));
  // At rest: one render, the same image. Mid-lane: blurred, in both cameras.
  const std::string rest = "1000000000000000000.png", moving = "1000000001500000000.png";
  EXPECT_TRUE(blurred.at("mav0/cam0/data/" + rest) == sharp.at("mav0/cam0/data/" + rest));
  EXPECT_FALSE(blurred.at("mav0/cam0/data/" + moving) == sharp.at("mav0/cam0/data/" + moving));
  EXPECT_FALSE(blurred.at("mav0/cam1/data/" + moving) == sharp.at("mav0/cam1/data/" + moving));
}

TEST(SimulationTest, TakeOffStartsBelowTheClearanceButCruisesAboveIt) {
  SimulationConfig config = TinyConfig();
  config.output.images = false;
  config.scene.terrain.relief_m = 0.0;
  config.scene.terrain.micro_relief_m = 0.0;  // level ground at z = 0 around the start
  FlightConfig& flight = config.flight;
  flight.start = {0.0, 0.0};
  flight.duration_s = 5.0;
  flight.start_altitude = 0.15;
  flight.altitude = flight.descent_altitude = 2.0;
  flight.vertical_speed = 2.0;
  const std::filesystem::path root = test::MakeTempDir();
  EXPECT_EQ(RunSimulation(config, root / "takeoff").ground_truth_rows, 1001u);
  // Cruising low is refused.
  flight.altitude = flight.descent_altitude = 0.15;
  try {
    RunSimulation(config, root / "low");
    FAIL() << "expected DegenerateInputError";
  } catch (const core::DegenerateInputError& e) {
    EXPECT_NE(std::string(e.what()).find("less than 0.30 m above the ground"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace perch::sim
