#pragma once
// Initial gravity direction, velocity and biases, from the first frames of a flight.
//
// World frame: z up, gravity g_world = (0, 0, -g). Yaw is unobservable from the IMU; both
// methods pick the rotation that tilts the measured "up" onto world z with no rotation
// about it (the shortest arc), so the world x axis follows the body (static) or the
// visual frame (moving) as closely as the tilt allows.
//
// Static start: over the last window_s of samples the IMU must be still (standard
// deviation of the accelerometer and gyro vectors below thresholds) and the mean specific
// force within max_gravity_error_m_s2 of g. At rest f = R_world_imu^T (0, 0, g), so the
// mean accelerometer gives roll and pitch; the mean gyro is the gyro bias; v = 0; the
// accel bias stays 0 (at rest it cannot be told apart from a tilt).
//
// Moving start (visual-inertial alignment, after VINS-Mono, Qin et al., T-RO 2018, and
// ORB-SLAM3's inertial initialization): given the frontend's keyframe poses
// T_visual_body in an arbitrary visual frame and the IMU segments between them,
//   1. gyro bias: least squares on the rotation residuals Log(dR(b_g)^T R_i^T R_j) with the
//      preintegration's bias Jacobian (a few Gauss-Newton steps);
//   2. velocities, gravity (and the scale s when estimate_scale), linear least squares on
//      the preintegrated deltas of consecutive keyframes, IMU states in the visual frame:
//        s (p_j - p_i) + (R_j - R_i) p_b_i = v_i dt + g dt^2 / 2 + R_i dp,
//        v_j = v_i + g dt + R_i dv;
//   3. |g| = gravity: the direction is refined on its 2-dof tangent with the magnitude
//      fixed (VINS-Mono's RefineGravity), re-solving the velocities;
//   4. inertial-only MAP (ORB-SLAM3's inertial optimization, Campos et al., T-RO 2021):
//      refinement_iterations Gauss-Newton steps from there over the gravity direction (2 dof
//      on the sphere, |g| fixed), the velocities, the gyro and accel biases (and s), the
//      poses held at the visual ones. Residuals: each pair's [r_rot, r_v, r_p] of the IMU
//      factor (factors/imu_factor.h) with the first-order bias-corrected deltas, weighted by
//      the deltas' 9x9 covariance with its sigmas times imu_sigma_scale, and zero-mean
//      Gaussian priors on both biases (accel_bias_prior_sigma_m_s2,
//      gyro_bias_prior_sigma_rad_s). An accel bias along gravity shows in |g|; one across
//      gravity looks like a tilt of g until the attitude changes, so with little rotation its
//      prior holds it near 0 and the tilt absorbs it (the posterior sigmas say so);
//   5. R_world_visual turns g onto -z; the states are rotated into the world frame and
//      carry both biases.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "backend/backend_config.h"
#include "backend/states.h"
#include "core/calibration.h"
#include "core/imu_segment.h"
#include "core/se3.h"
#include "core/sensor_types.h"
#include "factors/imu_preintegration.h"

namespace perch::backend {

struct StaticInitialization {
  bool ok = false;
  std::string reason;   // why not (yet), when !ok
  KeyframeState state;  // at the last sample: R_world_body, p = 0, v = 0, b_g, b_a = 0
  double accel_std_m_s2 = 0.0;
  double gyro_std_rad_s = 0.0;
};

// `samples` in time order; the last window_s seconds are used. gravity_m_s2 is g.
StaticInitialization InitializeStatic(const std::vector<core::ImuSample>& samples,
                                      const core::ImuCalibration& imu,
                                      const StaticInitConfig& config, double gravity_m_s2);

struct AlignmentFrame {
  int64_t t_ns = 0;
  core::SE3d T_visual_body;
};

struct VisualInertialAlignment {
  bool ok = false;
  std::string reason;  // why not (yet), when !ok
  Eigen::Quaterniond q_world_visual = Eigen::Quaterniond::Identity();
  double scale = 1.0;                                   // metric / visual (1 unless estimate_scale)
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();  // IMU frame
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();      // IMU frame
  Eigen::Vector3d gravity_visual = Eigen::Vector3d::Zero();  // step 2's unconstrained estimate
  // Posterior standard deviations of step 4 along their worst direction (the square root of
  // the largest eigenvalue of the marginal covariance): near accel_bias_prior_sigma_m_s2 the
  // motion did not observe the accel bias, and the gravity direction carries its tilt.
  double gravity_sigma_rad = 0.0;
  double accel_bias_sigma_m_s2 = 0.0;
  std::vector<KeyframeState> states;  // one per frame, world frame (T_world_body, v_world, b)
};

// segments[k] spans frames[k].t_ns to frames[k + 1].t_ns (one fewer than frames).
// Throws core::DegenerateInputError when the segments do not match the frames or cannot
// be preintegrated.
VisualInertialAlignment AlignVisualInertial(const std::vector<AlignmentFrame>& frames,
                                            const std::vector<core::ImuSegment>& segments,
                                            const core::ImuCalibration& imu,
                                            const AlignmentConfig& config,
                                            const factors::ImuPreintegrationConfig& preintegration);

// Visual-inertial initialization from what the data shows (the start of `perch run`): the
// first keyframes, tracked visual-only in an arbitrary visual frame, and the IMU.
//   static: the frames since the oldest keyframe span at least static_start.window_s and
//     move less than static_start.max_visual_motion_m, and the IMU over the same span passes
//     InitializeStatic: v = 0, b_g the mean gyro, gravity from the mean accelerometer;
//   moving: otherwise, with at least moving_start.min_keyframes keyframes,
//     AlignVisualInertial (velocities, gravity, gyro and accel bias).
// A vehicle at constant velocity reads gravity on its accelerometer, so the IMU alone
// would call it static; the visual motion tells the two apart.
struct InertialStart {
  bool ok = false;
  std::string mode;    // "static" or "moving" when ok
  std::string reason;  // why not (yet), when !ok
  Eigen::Quaterniond q_world_visual = Eigen::Quaterniond::Identity();  // tilt only, no yaw
  std::vector<KeyframeState> states;  // one per keyframe, world frame
};

// `keyframes` and `frames` (every frame since the first keyframe) in time order, poses in
// the visual frame; `imu` in time order, covering them. Throws core::DegenerateInputError
// when the IMU does not cover the keyframes or cannot be preintegrated.
InertialStart InitializeInertial(const std::vector<AlignmentFrame>& keyframes,
                                 const std::vector<AlignmentFrame>& frames,
                                 const std::vector<core::ImuSample>& imu,
                                 const core::ImuCalibration& calibration,
                                 const InitializationConfig& config,
                                 const factors::ImuPreintegrationConfig& preintegration);

}  // namespace perch::backend
