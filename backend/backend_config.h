#pragma once
// Configuration of the backend: which factor types enter the graph (an ablation is a
// switch here), their noise and robust losses, the sliding window, the solvers, the
// health limits and the initialization thresholds. Loaded with core::LoadConfigFile
// (see core/config.h); configs/vo.yaml, vio.yaml and imu_only.yaml are the shipped
// pipelines.

#include <array>
#include <string>

#include "core/config.h"
#include "factors/imu_preintegration.h"
#include "factors/robust_loss.h"

namespace perch::backend {

enum class SolverType {
  kDenseSchur,
  kSparseSchur,
  kSparseNormalCholesky,
  kDenseNormalCholesky,
  kWindowSchur
};

struct SolverConfig {
  // window_schur (backend/window_solver.h, perch's Levenberg-Marquardt with the landmarks
  // eliminated and a dense reduced system) suits the window: the marginalization prior
  // couples all its keyframes, so the reduced system is dense anyway, and it is faster
  // than Ceres' dense_schur on it (docs/backend.md: measurements). The others are
  // Ceres' solvers; sparse_schur or sparse_normal_cholesky (SuiteSparse) suit the batch,
  // whose keyframes form a long band. window_schur ignores num_threads (one thread).
  SolverType type = SolverType::kWindowSchur;
  int max_iterations = 8;
  int num_threads = 1;
  // Relative cost change that ends a solve. For the window 1e-4: fewer iterations than
  // 1e-5 at no loss of accuracy (docs/backend.md: solver tolerances).
  double function_tolerance = 1e-4;
  // Levenberg-Marquardt's first trust-region radius (the regularizer is diag(J^T J) /
  // radius). Ceres' default 1e4 damps each state by 1e-4 of its own curvature, which
  // freezes the directions along which stiff links between keyframes (biases of a good IMU,
  // whose random walk allows little change, and its preintegrated deltas) move together:
  // their diagonal is huge, their curvature along the common motion small. With 8
  // iterations the window then never converged on a good IMU (docs/vio.md: measurements).
  // 1e12 starts close to Gauss-Newton; a step that fails still shrinks the radius.
  double initial_trust_region_radius = 1e12;
  // One thread regardless of num_threads, so equal inputs give bit-identical estimates.
  bool deterministic = true;

  template <class V>
  void Visit(V& v) {
    v.Choice("type", type,
             {{"dense_schur", SolverType::kDenseSchur},
              {"sparse_schur", SolverType::kSparseSchur},
              {"sparse_normal_cholesky", SolverType::kSparseNormalCholesky},
              {"dense_normal_cholesky", SolverType::kDenseNormalCholesky},
              {"window_schur", SolverType::kWindowSchur}});
    v("max_iterations", max_iterations);
    v("num_threads", num_threads);
    v("function_tolerance", function_tolerance);
    v("initial_trust_region_radius", initial_trust_region_radius);
    v("deterministic", deterministic);
  }
  void Validate() const;
  int EffectiveThreads() const { return deterministic ? 1 : num_threads; }
};

// Reprojection factors of the visual frontend's keyframe observations.
struct VisualFactorConfig {
  bool enabled = true;
  // Multiplies each observation's sigma_px (the frontend's estimate).
  double pixel_sigma_scale = 1.0;
  // A landmark enters the optimization once this many keyframes observe it; before that
  // its depth (mono) or its stereo-only depth is too weak to be worth a state.
  int min_observing_keyframes = 2;
  factors::RobustLossConfig loss{factors::RobustLossType::kHuber, 2.0};

  template <class V>
  void Visit(V& v) {
    v("enabled", enabled);
    v("pixel_sigma_scale", pixel_sigma_scale);
    v("min_observing_keyframes", min_observing_keyframes);
    v("loss", loss);
  }
  void Validate() const;
};

struct ImuFactorConfig {
  bool enabled = true;
  factors::ImuPreintegrationConfig preintegration;
  factors::RobustLossConfig loss;  // none: IMU factors have no outliers

  template <class V>
  void Visit(V& v) {
    v("enabled", enabled);
    v("preintegration", preintegration);
    v("loss", loss);
  }
  void Validate() const;
};

// Relative-pose factors (ICP alignments and other relative-pose producers).
struct RelativePoseFactorConfig {
  bool enabled = true;
  // Multiplies each measurement's information matrix (a scale of 0.25 doubles the sigmas).
  double information_scale = 1.0;
  factors::RobustLossConfig loss{factors::RobustLossType::kCauchy, 3.0};

  template <class V>
  void Visit(V& v) {
    v("enabled", enabled);
    v("information_scale", information_scale);
    v("loss", loss);
  }
  void Validate() const;
};

// Priors on the first keyframe (the gauge and the initial velocity and biases), also used
// for a keyframe whose IMU link to its predecessor is missing. The pose prior's rotation
// is in the world-frame left tangent, so roll/pitch (about world x, y) and yaw (about
// world z) get separate sigmas.
struct PriorFactorConfig {
  bool enabled = true;
  bool pose = true;  // off only to study the free gauge (null-space test)
  bool velocity = true;
  bool biases = true;
  double position_sigma_m = 0.01;
  double roll_pitch_sigma_rad = 0.02;
  double yaw_sigma_rad = 0.01;
  double velocity_sigma_m_s = 0.5;
  double gyro_bias_sigma_rad_s = 0.01;
  double accel_bias_sigma_m_s2 = 0.2;

  template <class V>
  void Visit(V& v) {
    v("enabled", enabled);
    v("pose", pose);
    v("velocity", velocity);
    v("biases", biases);
    v("position_sigma_m", position_sigma_m);
    v("roll_pitch_sigma_rad", roll_pitch_sigma_rad);
    v("yaw_sigma_rad", yaw_sigma_rad);
    v("velocity_sigma_m_s", velocity_sigma_m_s);
    v("gyro_bias_sigma_rad_s", gyro_bias_sigma_rad_s);
    v("accel_bias_sigma_m_s2", accel_bias_sigma_m_s2);
  }
  void Validate() const;
};

// The camera-IMU time offset td (t_imu = t_camera - td) as one state of the window, shared
// by every IMU factor (factors/imu_factor.h), with a Gaussian prior. Needs the IMU factors.
struct TimeOffsetConfig {
  bool enabled = false;
  double initial_s = 0.0;       // prior mean and first estimate
  double prior_sigma_s = 0.02;  // EuRoC-like rigs are synchronized to well under this

  template <class V>
  void Visit(V& v) {
    v("enabled", enabled);
    v("initial_s", initial_s);
    v("prior_sigma_s", prior_sigma_s);
  }
  void Validate() const;
};

// Where a factor came from: one source per measurement kind (and per producer of relative
// poses), each with its config section below; switching one off is an ablation. Reports name
// them by FactorSourceName.
enum class FactorSource { kVisual, kImu, kIcp, kPrior, kMarginalization };
constexpr int kNumFactorSources = 5;
inline constexpr std::array<const char*, kNumFactorSources> kFactorSourceNames = {
    "visual", "imu", "icp", "prior", "marginalization"};
inline const char* FactorSourceName(FactorSource source) {
  return kFactorSourceNames[static_cast<int>(source)];
}

struct FactorsConfig {
  VisualFactorConfig visual;
  ImuFactorConfig imu;
  RelativePoseFactorConfig icp;
  PriorFactorConfig priors;
  TimeOffsetConfig time_offset;

  template <class V>
  void Visit(V& v) {
    v("visual", visual);
    v("imu", imu);
    v("icp", icp);
    v("priors", priors);
    v("time_offset", time_offset);
  }
  void Validate() const;
};

struct WindowConfig {
  int size = 10;  // keyframes kept after each update
  // Off: the oldest keyframe's factors are dropped instead, and the new oldest pose is
  // held constant (the gauge).
  bool marginalization = true;
  // First-estimate Jacobians for states connected to the marginalization prior.
  bool first_estimate_jacobians = true;
  // Marginal covariance of each keyframe's pose and velocity just before it leaves the
  // window (for consistency studies): one sparse covariance computation per keyframe.
  bool covariance = false;

  template <class V>
  void Visit(V& v) {
    v("size", size);
    v("marginalization", marginalization);
    v("first_estimate_jacobians", first_estimate_jacobians);
    v("covariance", covariance);
  }
  void Validate() const;
};

struct BatchConfig {
  bool enabled = false;  // run the batch smoother after the window (tools/ reads this)
  // Past a relative cost change of 1e-4 a flight-long problem only creeps along its weakly
  // observable directions (global yaw, slow bias drift), well inside their uncertainty
  // (docs/backend.md: solver tolerances).
  SolverConfig solver{SolverType::kSparseSchur, 30, 1, 1e-4, true};

  template <class V>
  void Visit(V& v) {
    v("enabled", enabled);
    v("solver", solver);
  }
  void Validate() const;
};

// A solution beyond these limits is treated as diverged and never reaches the outputs.
struct HealthConfig {
  double max_gyro_bias_rad_s = 0.5;
  double max_accel_bias_m_s2 = 3.0;
  // Far above any small UAV; a finite but absurd IMU segment shows up here.
  double max_speed_m_s = 50.0;

  template <class V>
  void Visit(V& v) {
    v("max_gyro_bias_rad_s", max_gyro_bias_rad_s);
    v("max_accel_bias_m_s2", max_accel_bias_m_s2);
    v("max_speed_m_s", max_speed_m_s);
  }
  void Validate() const;
};

// Static start: the IMU must be still over the window.
struct StaticInitConfig {
  double window_s = 1.0;
  double max_accel_std_m_s2 = 0.3;
  double max_gyro_std_rad_s = 0.05;
  // The mean specific force must be within this of gravity (else the IMU is not at rest
  // or its scale is wrong).
  double max_gravity_error_m_s2 = 0.5;
  // The visual frontend's frames over the window must stay within this of the first (a
  // vehicle at constant velocity reads gravity on the accelerometer too).
  double max_visual_motion_m = 0.02;

  template <class V>
  void Visit(V& v) {
    v("window_s", window_s);
    v("max_accel_std_m_s2", max_accel_std_m_s2);
    v("max_gyro_std_rad_s", max_gyro_std_rad_s);
    v("max_gravity_error_m_s2", max_gravity_error_m_s2);
    v("max_visual_motion_m", max_visual_motion_m);
  }
  void Validate() const;
};

// Moving start: visual-inertial alignment of the frontend's first keyframe poses.
struct AlignmentConfig {
  int min_keyframes = 5;
  // Stereo poses are metric; a monocular frontend needs the scale estimated.
  bool estimate_scale = false;
  // Standard deviation of the segments' mean specific force, below which scale is not
  // observable (checked only when estimate_scale).
  double min_accel_excitation_m_s2 = 0.2;
  // |g| of the unconstrained solution must be within this of the configured gravity.
  double max_gravity_error_m_s2 = 1.0;
  // Gauss-Newton iterations of the inertial-only MAP refinement (gravity direction,
  // velocities, both biases, scale) after the linear solution; 0 keeps the linear solution
  // and an accel bias of 0. The problem is nearly linear from there, so a few iterations
  // suffice (docs/vio.md: start anywhere).
  int refinement_iterations = 3;
  // Zero-mean Gaussian priors on the biases in the refinement. The accel bias prior is the
  // window's first-keyframe prior (factors.priors.accel_bias_sigma_m_s2), so the start claims
  // nothing the window would not; it decides the bias only along the directions the motion
  // leaves unobserved (a bias along gravity shows in |g|, one across it only as the attitude
  // turns). The rotations observe the gyro bias directly, so its prior only has to stay out
  // of the way: 0.1 rad/s is ORB-SLAM3's (information 1e2), above the 0.08 rad/s of EuRoC's
  // ADIS16448.
  double accel_bias_prior_sigma_m_s2 = 0.2;
  double gyro_bias_prior_sigma_rad_s = 0.1;
  // Multiplies the preintegrated deltas' sigmas in the refinement, whose poses are held at
  // the visual ones as if exact. Real deltas differ from the ground truth by several
  // datasheet sigmas (vibration, ground-truth errors); weighted by the datasheet, the
  // refinement would explain those errors with an accel bias and a tilt. The margin above
  // the measured ratio is for a frontend's pose errors (docs/vio.md: start anywhere).
  double imu_sigma_scale = 10.0;

  template <class V>
  void Visit(V& v) {
    v("min_keyframes", min_keyframes);
    v("estimate_scale", estimate_scale);
    v("min_accel_excitation_m_s2", min_accel_excitation_m_s2);
    v("max_gravity_error_m_s2", max_gravity_error_m_s2);
    v("refinement_iterations", refinement_iterations);
    v("accel_bias_prior_sigma_m_s2", accel_bias_prior_sigma_m_s2);
    v("gyro_bias_prior_sigma_rad_s", gyro_bias_prior_sigma_rad_s);
    v("imu_sigma_scale", imu_sigma_scale);
  }
  void Validate() const;
};

struct InitializationConfig {
  StaticInitConfig static_start;
  AlignmentConfig moving_start;

  template <class V>
  void Visit(V& v) {
    v("static_start", static_start);
    v("moving_start", moving_start);
  }
  void Validate() const;
};

struct BackendConfig {
  FactorsConfig factors;
  WindowConfig window;
  SolverConfig solver;
  BatchConfig batch;
  HealthConfig health;
  InitializationConfig initialization;

  template <class V>
  void Visit(V& v) {
    v("factors", factors);
    v("window", window);
    v("solver", solver);
    v("batch", batch);
    v("health", health);
    v("initialization", initialization);
  }
  void Validate() const;
};

}  // namespace perch::backend
