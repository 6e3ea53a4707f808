#pragma once
// A synthetic visual-inertial flight for backend tests and benchmarks: a stereo rig
// looking down at landmarks scattered over the ground, ideal IMU readings of a parametric
// motion with white noise and constant biases, and the KeyframeInputs a frontend would
// deliver (pixel noise, noisy triangulated landmarks, noisy pose guesses).
//
// Header-only and templated on the motion, so benchmarks (which do not link the test
// support library) can use it with their own motion. A Motion has
//   MotionState StateAt(double t_s) const;
//   core::ImuSample ImuAt(int64_t t_ns, const core::SE3d& T_body_imu, const ImuBiases&) const;
// as test::SyntheticMotion does (tests/support/synthetic_motion.h).
//
// Tracks: a landmark that leaves the view and comes back gets a new track id (as a
// frontend would), id = 1000 * landmark index + track number (so at most 1000 tracks).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "backend/keyframe_input.h"
#include "backend/states.h"
#include "core/calibration.h"
#include "core/camera_model.h"
#include "core/imu_segment.h"
#include "core/lie.h"
#include "core/time.h"
#include "core/trajectory_alignment.h"
#include "tests/support/downward_stereo_rig.h"
#include "tests/support/synthetic_motion.h"

namespace perch::test {

struct SyntheticVioOptions {
  double duration_s = 3.0;
  double keyframe_interval_s = 0.1;
  bool imu_noise = true;
  ImuBiases biases;
  double pixel_sigma_px = 0.5;     // noise added to pixels (0: exact, reported as 1 px)
  double landmark_sigma_m = 0.03;  // noise of the new landmarks' initial positions
  double guess_position_sigma_m = 0.02;
  double guess_rotation_sigma_rad = 0.005;
  int num_landmarks = 600;
  Eigen::Vector2d area_min{-3.5, -2.5};
  Eigen::Vector2d area_max{3.5, 2.5};
  double ground_relief_m = 0.2;  // landmarks at z in [-relief, relief]
  bool stereo = true;
  // A track longer than this many keyframes is split into a new landmark (new id), as a
  // frontend re-declares landmarks whose anchor keyframe left the backend's window; 0:
  // never.
  int max_track_keyframes = 0;
  uint32_t seed = 1;
};

struct SyntheticVio {
  core::StereoRigCalibration rig;
  std::vector<backend::KeyframeInput> inputs;
  std::vector<backend::KeyframeState> truth;  // one per input
  std::vector<Eigen::Vector3d> landmarks;
};

inline backend::KeyframeState TruthState(const MotionState& state, int64_t t_ns,
                                         const ImuBiases& biases) {
  backend::KeyframeState truth;
  truth.t_ns = t_ns;
  truth.SetPose(state.T_world_body());
  truth.SetVelocity(state.v_world);
  truth.SetGyroBias(biases.gyro);
  truth.SetAccelBias(biases.accel);
  return truth;
}

template <class Motion>
SyntheticVio MakeSyntheticVio(const Motion& motion, const SyntheticVioOptions& options) {
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const auto noise3 = [&](double sigma) -> Eigen::Vector3d {
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * sigma;
  };

  SyntheticVio vio;
  vio.rig = DownwardStereoRig();
  if (!options.stereo) vio.rig.right = core::CameraCalibration();
  const core::ImuCalibration& imu = vio.rig.imu;
  for (int i = 0; i < options.num_landmarks; ++i) {
    const Eigen::Vector2d xy =
        options.area_min + (options.area_max - options.area_min)
                               .cwiseProduct(Eigen::Vector2d(uniform(rng), uniform(rng)));
    vio.landmarks.emplace_back(xy.x(), xy.y(), options.ground_relief_m * (2 * uniform(rng) - 1));
  }

  const int64_t keyframe_ns = core::SecondsToNs(options.keyframe_interval_s);
  const int num_keyframes = static_cast<int>(options.duration_s / options.keyframe_interval_s) + 1;
  const int64_t end_ns = keyframe_ns * (num_keyframes - 1);

  // One sample stream, cut into segments, so neighbouring segments share their end sample.
  const int64_t period_ns = core::SecondsToNs(1.0 / imu.rate_hz);
  const double gyro_sigma = imu.gyro_noise_density * std::sqrt(imu.rate_hz);
  const double accel_sigma = imu.accel_noise_density * std::sqrt(imu.rate_hz);
  std::vector<core::ImuSample> samples;
  for (int64_t t_ns = 0; t_ns <= end_ns; t_ns += period_ns) {
    core::ImuSample sample = motion.ImuAt(t_ns, imu.T_body_imu, options.biases);
    if (options.imu_noise) {
      sample.gyro += noise3(gyro_sigma);
      sample.accel += noise3(accel_sigma);
    }
    samples.push_back(sample);
  }

  const core::CameraModel left(vio.rig.left);
  const std::unique_ptr<core::CameraModel> right =
      options.stereo ? std::make_unique<core::CameraModel>(vio.rig.right) : nullptr;
  const double reported_sigma = options.pixel_sigma_px > 0.0 ? options.pixel_sigma_px : 1.0;
  std::vector<int> track(vio.landmarks.size(), -1);  // current track number, -1 when lost
  std::vector<int> tracks_started(vio.landmarks.size(), 0);
  std::vector<int> track_length(vio.landmarks.size(), 0);
  for (int k = 0; k < num_keyframes; ++k) {
    const int64_t t_ns = k * keyframe_ns;
    const MotionState state = motion.StateAt(core::NsToSeconds(t_ns));
    const core::SE3d T_world_body = state.T_world_body();
    vio.truth.push_back(TruthState(state, t_ns, options.biases));

    backend::KeyframeInput input;
    input.t_ns = t_ns;
    input.observations.t_ns = t_ns;
    if (k > 0) input.imu = core::CutImuSegment(samples, t_ns - keyframe_ns, t_ns);
    const core::SE3d noise(core::ExpSO3(noise3(options.guess_rotation_sigma_rad)),
                           noise3(options.guess_position_sigma_m));
    input.T_world_body_guess = core::SE3d(noise.quaternion() * T_world_body.quaternion(),
                                          T_world_body.translation() + noise.translation());

    const core::SE3d T_cam0_world = (T_world_body * vio.rig.left.T_body_cam).inverse();
    const core::SE3d T_cam1_world = (T_world_body * vio.rig.right.T_body_cam).inverse();
    const auto project = [](const core::CameraModel& camera, const core::SE3d& T_cam_world,
                            const Eigen::Vector3d& p_world, Eigen::Vector2d* uv) {
      const Eigen::Vector3d p_cam = T_cam_world * p_world;
      return p_cam.z() > 0.2 && camera.Project(p_cam, uv) && camera.IsInImage(*uv, 2.0);
    };
    for (size_t i = 0; i < vio.landmarks.size(); ++i) {
      const Eigen::Vector3d& p_world = vio.landmarks[i];
      // Cheap reject before projecting: the footprint is a few metres wide.
      if ((p_world.head<2>() - T_world_body.translation().head<2>()).squaredNorm() > 36.0) {
        track[i] = -1;
        continue;
      }
      Eigen::Vector2d uv_left;
      if (!project(left, T_cam0_world, p_world, &uv_left)) {
        track[i] = -1;
        continue;
      }
      const bool new_track = track[i] < 0 || (options.max_track_keyframes > 0 &&
                                              track_length[i] >= options.max_track_keyframes);
      if (new_track) {
        track[i] = tracks_started[i]++;
        track_length[i] = 0;
      }
      ++track_length[i];
      const uint64_t id = 1000 * static_cast<uint64_t>(i) + static_cast<uint64_t>(track[i]);
      if (new_track) {
        core::NewLandmark landmark;
        landmark.id = id;
        landmark.p_world_initial = p_world + noise3(options.landmark_sigma_m);
        landmark.covariance =
            Eigen::Matrix3d::Identity() * options.landmark_sigma_m * options.landmark_sigma_m;
        input.new_landmarks.push_back(landmark);
      }
      core::FeatureObservation observation;
      observation.landmark_id = id;
      observation.sigma_px = reported_sigma;
      observation.uv_px =
          uv_left + Eigen::Vector2d(normal(rng), normal(rng)) * options.pixel_sigma_px;
      input.observations.observations.push_back(observation);
      Eigen::Vector2d uv_right;
      if (right != nullptr && project(*right, T_cam1_world, p_world, &uv_right)) {
        observation.camera_index = 1;
        observation.uv_px =
            uv_right + Eigen::Vector2d(normal(rng), normal(rng)) * options.pixel_sigma_px;
        input.observations.observations.push_back(observation);
      }
    }
    vio.inputs.push_back(std::move(input));
  }
  return vio;
}

// The initial state of the first keyframe: the truth perturbed within the default prior
// sigmas, so that the prior is consistent with the actual error.
inline backend::KeyframeState PerturbedFirstState(const backend::KeyframeState& truth,
                                                  uint32_t seed) {
  std::mt19937 rng(seed + 7919);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto noise3 = [&](double sigma) -> Eigen::Vector3d {
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * sigma;
  };
  backend::KeyframeState state = truth;
  const core::SE3d T = truth.T_world_body();
  const Eigen::Vector3d rotation(0.02 * normal(rng), 0.02 * normal(rng), 0.01 * normal(rng));
  state.SetPose(
      core::SE3d(core::ExpSO3(rotation) * T.quaternion(), T.translation() + noise3(0.01)));
  state.SetVelocity(truth.v_world() + noise3(0.5));
  state.SetGyroBias(Eigen::Vector3d::Zero());
  state.SetAccelBias(Eigen::Vector3d::Zero());
  return state;
}

// Root-mean-square distance of estimated keyframe positions from the truth (no
// alignment: the first-pose prior fixes the gauge near the truth).
inline double PositionRmse(const std::vector<backend::KeyframeState>& estimates,
                           const std::vector<backend::KeyframeState>& truth) {
  double sum = 0.0;
  int count = 0;
  for (const backend::KeyframeState& estimate : estimates) {
    for (const backend::KeyframeState& reference : truth) {
      if (reference.t_ns != estimate.t_ns) continue;
      sum += (estimate.T_world_body().translation() - reference.T_world_body().translation())
                 .squaredNorm();
      ++count;
    }
  }
  return count == 0 ? 0.0 : std::sqrt(sum / count);
}

// Keyframe position RMSE after aligning the estimate to the truth in position and yaw,
// the four directions VIO cannot observe (the usual ATE for VIO).
inline double AlignedPositionRmse(const std::vector<backend::KeyframeState>& estimates,
                                  const std::vector<backend::KeyframeState>& truth) {
  core::MatchedTrajectories matched;
  for (const backend::KeyframeState& estimate : estimates) {
    for (const backend::KeyframeState& reference : truth) {
      if (reference.t_ns != estimate.t_ns) continue;
      matched.estimate.push_back({estimate.t_ns, estimate.T_world_body()});
      matched.ground_truth.push_back({reference.t_ns, reference.T_world_body()});
    }
  }
  core::AlignmentOptions options;
  options.mode = core::AlignmentMode::kPositionYaw;
  const core::Trajectory aligned =
      core::ApplyAlignment(core::EstimateAlignment(matched, options), matched.estimate);
  double sum = 0.0;
  for (size_t k = 0; k < aligned.size(); ++k) {
    sum +=
        (aligned[k].T_world_body.translation() - matched.ground_truth[k].T_world_body.translation())
            .squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(aligned.size()));
}

}  // namespace perch::test
