#include "sim/simulation.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/atomic_file.h"
#include "core/camera_model.h"
#include "core/config.h"
#include "core/error.h"
#include "core/time.h"
#include "sim/dataset_writer.h"
#include "sim/imu_residual.h"
#include "sim/imu_simulator.h"
#include "sim/landing_truth.h"
#include "sim/motion_blur.h"
#include "sim/renderer.h"
#include "sim/rotor_vibration.h"
#include "sim/terrain.h"
#include "sim/trajectory.h"

namespace perch::sim {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;
// The body must stay this far above the terrain (obstacles included) for the whole flight,
// except for a take-off: until it first gets there, it may be lower (but above the ground)
// within kTakeOffRadius of where it starts.
constexpr double kMinClearance = 0.3;
constexpr double kTakeOffRadius = 0.5;

// A replayed residual's mean rate may differ this much (relative) from sensors.imu_rate_hz;
// real stamps jitter, a different nominal rate is far outside.
constexpr double kResidualRateTolerance = 0.01;

// Random streams of one seed (DeriveSeed); fixed numbers, so outputs stay reproducible. New
// consumers get new numbers at the end, so the existing streams do not change.
enum Stream : uint64_t {
  kScene,
  kImu,
  kFaults,
  kLeftNoise,
  kRightNoise,
  kExposure,
  kImuGaps,
  kVibration,
  kImuResidual
};

int64_t SampleTime(int64_t k, double rate_hz) {
  return std::llround(static_cast<double>(k) * 1e9 / rate_hz);
}

std::string Fixed(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f", value);
  return text;
}

struct CameraFrame {
  int64_t t_ns = 0;      // true capture time, from the start of the flight
  int64_t stamp_ns = 0;  // written stamp
  bool left = true;
  bool right = true;
};

// Trigger times with the faults of `config` applied. Each frame draws its three numbers
// whether or not a fault uses them, so one probability does not shift the others' draws.
std::vector<CameraFrame> PlanFrames(const SimulationConfig& config, int64_t duration_ns) {
  const FaultConfig& faults = config.faults;
  Random random(DeriveSeed(static_cast<uint64_t>(config.seed), kFaults));
  const int64_t offset_ns = core::SecondsToNs(faults.camera_time_offset_s);
  std::vector<CameraFrame> frames;
  for (int64_t k = 0;; ++k) {
    CameraFrame frame;
    frame.t_ns = SampleTime(k, config.sensors.camera_rate_hz);
    if (frame.t_ns > duration_ns) break;
    const double drop = random.Uniform();
    const double drop_right = random.Uniform();
    const double jitter = std::clamp(random.Gaussian(), -3.0, 3.0) * faults.timestamp_jitter_s;
    frame.left = drop >= faults.drop_frame_probability;
    frame.right = frame.left && drop_right >= faults.drop_right_probability;
    frame.stamp_ns = config.start_time_ns + frame.t_ns + offset_ns + core::SecondsToNs(jitter);
    frames.push_back(frame);
  }
  return frames;
}

// Removes the samples inside `faults.imu_gaps` random gaps; returns how many it removed.
size_t ApplyImuGaps(const SimulationConfig& config, int64_t duration_ns,
                    std::vector<core::ImuSample>* samples) {
  const FaultConfig& faults = config.faults;
  if (faults.imu_gaps == 0) return 0;
  Random random(DeriveSeed(static_cast<uint64_t>(config.seed), kImuGaps));
  const int64_t gap_ns = core::SecondsToNs(faults.imu_gap_duration_s);
  std::vector<std::pair<int64_t, int64_t>> gaps;
  for (int g = 0; g < faults.imu_gaps; ++g) {
    const int64_t begin =
        config.start_time_ns +
        static_cast<int64_t>(random.Uniform() * std::max<int64_t>(duration_ns - gap_ns, 0));
    gaps.emplace_back(begin, begin + gap_ns);
  }
  const size_t before = samples->size();
  samples->erase(std::remove_if(samples->begin(), samples->end(),
                                [&](const core::ImuSample& s) {
                                  return std::any_of(
                                      gaps.begin(), gaps.end(), [&](const auto& gap) {
                                        return s.t_ns >= gap.first && s.t_ns < gap.second;
                                      });
                                }),
                 samples->end());
  return before - samples->size();
}

void CheckFlightOverTerrain(const FlightTrajectory& trajectory, const Scene& scene) {
  constexpr int64_t kStepNs = 100'000'000;
  const Heightfield& terrain = scene.terrain;
  const Eigen::Vector3d start = trajectory.At(0).p_world;
  bool cleared = false;  // has reached kMinClearance
  for (int64_t t_ns = 0; t_ns <= trajectory.duration_ns(); t_ns += kStepNs) {
    const Eigen::Vector3d p = trajectory.At(t_ns).p_world;
    const std::string where = "at t = " + Fixed(core::NsToSeconds(t_ns)) + " s the flight is at (" +
                              Fixed(p.x()) + ", " + Fixed(p.y()) + ", " + Fixed(p.z()) + ")";
    if (!terrain.Contains(p.x(), p.y())) {
      throw core::DegenerateInputError(
          where + ", outside the terrain [" + Fixed(terrain.origin_x_m()) + ", " +
          Fixed(terrain.max_x_m()) + "] x [" + Fixed(terrain.origin_y_m()) + ", " +
          Fixed(terrain.max_y_m()) + "]; enlarge scene.terrain or shrink the flight pattern");
    }
    const double ground = terrain.Height(p.x(), p.y());
    const double clearance = p.z() - ground;
    cleared = cleared || clearance >= kMinClearance;
    const bool taking_off = !cleared && (p - start).head<2>().norm() <= kTakeOffRadius;
    if (clearance < kMinClearance && !taking_off) {
      throw core::DegenerateInputError(where + ", less than " + Fixed(kMinClearance) +
                                       " m above the ground at " + Fixed(ground) +
                                       " m; raise the flight altitudes");
    }
    if (clearance <= 0.0) {
      throw core::DegenerateInputError(where + ", not above the ground at " + Fixed(ground) +
                                       " m; raise flight.start_altitude");
    }
  }
}

// Encodes and writes images on a worker thread, so PNG encoding overlaps rendering. The
// queue is bounded; a write error stops the worker and is rethrown by Push or Finish.
class ImageSink {
 public:
  struct Job {
    int camera = 0;  // 0, 1, or -1 for the disparity of cam0
    int64_t stamp_ns = 0;
    cv::Mat image;
  };

  ImageSink(const DatasetWriter& writer, double fx_times_baseline)
      : writer_(writer), fx_times_baseline_(fx_times_baseline), worker_([this] { Run(); }) {}
  ~ImageSink() {
    if (worker_.joinable()) Stop();
  }

  void Push(Job job) {
    std::unique_lock<std::mutex> lock(mutex_);
    space_.wait(lock, [this] { return jobs_.size() < kCapacity || error_ != nullptr; });
    if (error_ != nullptr) std::rethrow_exception(error_);
    jobs_.push_back(std::move(job));
    ready_.notify_one();
  }

  // Waits for the queue to drain; rethrows the worker's error.
  void Finish() {
    Stop();
    if (error_ != nullptr) std::rethrow_exception(error_);
  }

 private:
  static constexpr size_t kCapacity = 8;

  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    ready_.notify_one();
    worker_.join();
  }

  void Run() {
    for (;;) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait(lock, [this] { return !jobs_.empty() || done_; });
        if (jobs_.empty()) return;
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      space_.notify_one();
      try {
        if (job.camera < 0) {
          writer_.WriteDisparity(job.stamp_ns,
                                 writer_.EncodeDisparity(job.image, fx_times_baseline_));
        } else {
          writer_.WriteImage(job.camera, job.stamp_ns, writer_.EncodeImage(job.image));
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        error_ = std::current_exception();
        jobs_.clear();
        space_.notify_all();
        return;
      }
    }
  }

  const DatasetWriter& writer_;
  double fx_times_baseline_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::condition_variable space_;
  std::deque<Job> jobs_;
  bool done_ = false;
  std::exception_ptr error_;
  std::thread worker_;  // last: starts after the members it uses exist
};

void RenderFrames(const SimulationConfig& config, const Scene& scene,
                  const FlightTrajectory& trajectory, const std::vector<CameraFrame>& frames,
                  const DatasetWriter& writer, const SimulationProgress& progress) {
  const SensorConfig& sensors = config.sensors;
  const core::CameraCalibration left_calibration = sensors.Camera(0);
  const core::CameraCalibration right_calibration = sensors.Camera(1);
  const Renderer left(scene, left_calibration);
  const Renderer right(scene, right_calibration);
  const core::CameraModel left_camera(left_calibration);
  const uint64_t seed = static_cast<uint64_t>(config.seed);
  const double exposure_phase = kTwoPi * Random(DeriveSeed(seed, kExposure)).Uniform();

  ImageSink sink(writer, sensors.fx * sensors.baseline);
  for (size_t k = 0; k < frames.size(); ++k) {
    const CameraFrame& frame = frames[k];
    if (frame.left) {
      // Both cameras expose together; cam0's image motion sets the number of renders.
      const std::vector<int64_t> exposure =
          ExposureTimes(trajectory, scene.terrain, left_camera, left_calibration.T_body_cam,
                        frame.t_ns, sensors.exposure_time_s, sensors.motion_blur_max_samples);
      std::vector<core::SE3d> T_world_body;
      for (const int64_t t_ns : exposure) {
        T_world_body.push_back(trajectory.At(t_ns).T_world_body());
      }
      const auto camera_poses = [&](const core::SE3d& T_body_cam) {
        std::vector<core::SE3d> T_world_cam;
        for (const core::SE3d& T : T_world_body) T_world_cam.push_back(T * T_body_cam);
        return T_world_cam;
      };
      RenderOptions options;
      options.gain =
          1.0 + sensors.exposure_variation *
                    std::sin(kTwoPi * core::NsToSeconds(frame.t_ns) / sensors.exposure_period_s +
                             exposure_phase);
      options.noise_sigma_gray = sensors.photometric_noise_sigma;
      options.frame_index = static_cast<int64_t>(k);
      options.noise_seed = DeriveSeed(seed, kLeftNoise);
      cv::Mat image, depth;
      left.RenderExposure(camera_poses(left_calibration.T_body_cam), options, &image,
                          config.output.depth ? &depth : nullptr);
      sink.Push({0, frame.stamp_ns, image});
      if (config.output.depth) sink.Push({-1, frame.stamp_ns, depth});
      if (frame.right) {
        options.noise_seed = DeriveSeed(seed, kRightNoise);
        cv::Mat right_image;
        right.RenderExposure(camera_poses(right_calibration.T_body_cam), options, &right_image);
        sink.Push({1, frame.stamp_ns, right_image});
      }
    }
    if (progress) progress(k + 1, frames.size());
  }
  sink.Finish();
}

std::vector<core::GroundTruthState> GroundTruth(const FlightTrajectory& trajectory,
                                                const SimulatedImu& imu, int64_t start_time_ns) {
  std::vector<core::GroundTruthState> states;
  states.reserve(imu.samples.size());
  for (size_t k = 0; k < imu.samples.size(); ++k) {
    const FlightTrajectory::State state = trajectory.At(imu.samples[k].t_ns);
    core::GroundTruthState truth;
    truth.t_ns = start_time_ns + state.t_ns;
    truth.T_world_body = state.T_world_body();
    truth.v_world = state.v_world;
    truth.gyro_bias = imu.gyro_bias[k];
    truth.accel_bias = imu.accel_bias[k];
    states.push_back(truth);
  }
  return states;
}

Eigen::Vector3d ToVector3(const std::vector<double>& values) {
  return Eigen::Vector3d(values[0], values[1], values[2]);
}

// The replayed residual of sensors.imu_residual_file (empty when there is none), checked
// against the IMU rate. Throws core::InputError naming the key.
std::vector<core::ImuSample> LoadResidual(const SensorConfig& sensors) {
  if (sensors.imu_residual_file.empty()) return {};
  const std::string key = "sensors.imu_residual_file: ";
  std::vector<core::ImuSample> residual;
  try {
    residual = LoadImuResidual(sensors.imu_residual_file);
  } catch (const core::InputError& e) {
    throw core::InputError(key + e.what() + " (relative paths start at the working directory)");
  }
  const double rate_hz = static_cast<double>(residual.size() - 1) /
                         core::NsToSeconds(residual.back().t_ns - residual.front().t_ns);
  if (std::abs(rate_hz / sensors.imu_rate_hz - 1.0) > kResidualRateTolerance) {
    throw core::InputError(key + sensors.imu_residual_file + ": sampled at " + Fixed(rate_hz) +
                           " Hz, but sensors.imu_rate_hz is " + Fixed(sensors.imu_rate_hz));
  }
  return residual;
}

// Index of the residual sample replayed at t = 0: imu_residual_start_s into it (wrapping), or
// drawn from the seed when that is negative.
size_t ResidualStart(const SimulationConfig& config, size_t residual_size) {
  const double start_s = config.sensors.imu_residual_start_s;
  if (start_s >= 0.0) {
    return static_cast<size_t>(std::llround(start_s * config.sensors.imu_rate_hz)) % residual_size;
  }
  Random random(DeriveSeed(static_cast<uint64_t>(config.seed), kImuResidual));
  return std::min(static_cast<size_t>(random.Uniform() * static_cast<double>(residual_size)),
                  residual_size - 1);
}

}  // namespace

SimulationSummary RunSimulation(const SimulationConfig& config,
                                const std::filesystem::path& out_dir,
                                const SimulationProgress& progress) {
  const uint64_t seed = static_cast<uint64_t>(config.seed);
  const FlightTrajectory trajectory = PlanFlight(config.flight);
  const uint64_t scene_seed =
      config.scene_seed >= 0 ? static_cast<uint64_t>(config.scene_seed) : DeriveSeed(seed, kScene);
  const Scene scene = BuildScene(config.scene, scene_seed);
  CheckFlightOverTerrain(trajectory, scene);
  const LandingTruth landing_truth = ComputeLandingTruth(scene, config.landing_truth);

  ImuSimulatorOptions imu_options;
  imu_options.calibration = config.sensors.Imu();
  imu_options.noise = config.sensors.imu_noise;
  imu_options.initial_gyro_bias = ToVector3(config.sensors.initial_gyro_bias);
  imu_options.initial_accel_bias = ToVector3(config.sensors.initial_accel_bias);
  Random imu_random(DeriveSeed(seed, kImu));
  SimulatedImu imu = SimulateImu(trajectory, imu_options, &imu_random);
  if (config.sensors.vibration.enabled()) {
    Random vibration_random(DeriveSeed(seed, kVibration));
    AddRotorVibration(config.sensors.vibration, trajectory, &vibration_random, &imu.samples);
  }
  const std::vector<core::ImuSample> residual = LoadResidual(config.sensors);
  if (!residual.empty()) {
    AddImuResidual(residual, ResidualStart(config, residual.size()), &imu.samples);
  }
  std::vector<core::ImuSample> imu_samples = imu.samples;
  for (core::ImuSample& sample : imu_samples) sample.t_ns += config.start_time_ns;

  SimulationSummary summary;
  summary.duration_s = core::NsToSeconds(trajectory.duration_ns());
  summary.imu_gap_samples = ApplyImuGaps(config, trajectory.duration_ns(), &imu_samples);
  summary.imu_samples = imu_samples.size();
  const std::vector<core::GroundTruthState> ground_truth =
      GroundTruth(trajectory, imu, config.start_time_ns);
  summary.ground_truth_rows = ground_truth.size();
  const std::vector<CameraFrame> frames = PlanFrames(config, trajectory.duration_ns());
  summary.frames = frames.size();
  summary.landing_cells = landing_truth.safe.size();
  summary.safe_landing_cells = static_cast<size_t>(
      std::count(landing_truth.safe.begin(), landing_truth.safe.end(), uint8_t{1}));

  // Output: small files first, the camera tables last, once their images exist.
  const DatasetWriter writer(out_dir, config.output.png_compression, config.output.depth);
  core::WriteFileAtomic(out_dir / "scenario.yaml", core::ConfigToYaml(config));
  for (int camera = 0; camera < 2; ++camera) {
    writer.WriteCameraCalibration(camera, config.WrittenCamera(camera));
  }
  writer.WriteImu(imu_options.calibration, imu_samples);
  writer.WriteGroundTruth(ground_truth);
  WriteLandingTruth(landing_truth, out_dir / "landing_truth");

  std::vector<int64_t> left_stamps, right_stamps;
  if (config.output.images) {
    RenderFrames(config, scene, trajectory, frames, writer, progress);
    for (const CameraFrame& frame : frames) {
      if (frame.left) left_stamps.push_back(frame.stamp_ns);
      if (frame.right) right_stamps.push_back(frame.stamp_ns);
    }
  }
  for (const CameraFrame& frame : frames) {
    summary.dropped_frames += frame.left ? 0 : 1;
    summary.dropped_right += frame.left && !frame.right ? 1 : 0;
  }
  summary.left_images = left_stamps.size();
  summary.right_images = right_stamps.size();
  writer.WriteCameraTable(0, left_stamps);
  writer.WriteCameraTable(1, right_stamps);
  return summary;
}

}  // namespace perch::sim
