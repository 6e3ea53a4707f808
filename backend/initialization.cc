#include "backend/initialization.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "core/error.h"
#include "core/lie.h"
#include "core/time.h"
#include "factors/imu_preintegration.h"

namespace perch::backend {
namespace {

std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, value);
  return buffer;
}

// Root-mean-square distance of the vectors from their mean.
double VectorStd(const std::vector<Eigen::Vector3d>& values, const Eigen::Vector3d& mean) {
  double sum = 0.0;
  for (const Eigen::Vector3d& value : values) sum += (value - mean).squaredNorm();
  return std::sqrt(sum / static_cast<double>(values.size()));
}

Eigen::Vector3d Mean(const std::vector<Eigen::Vector3d>& values) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& value : values) sum += value;
  return sum / static_cast<double>(values.size());
}

// Two unit vectors orthogonal to the unit vector n and to each other.
Eigen::Matrix<double, 3, 2> TangentBasis(const Eigen::Vector3d& n) {
  const Eigen::Vector3d helper =
      std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  Eigen::Matrix<double, 3, 2> basis;
  basis.col(0) = n.cross(helper).normalized();
  basis.col(1) = n.cross(basis.col(0));
  return basis;
}

struct AlignmentPair {
  const factors::ImuPreintegration* imu = nullptr;
  Eigen::Matrix3d R_visual_imu_i;
  Eigen::Vector3d dp_body;    // p_visual_body_j - p_visual_body_i (visual units)
  Eigen::Vector3d lever_arm;  // (R_visual_body_j - R_visual_body_i) p_body_imu
};

// Solves the linear system of step 2 (see the header). With a fixed |g| the gravity is
// g0 + basis * w and the unknowns are [v_0 .. v_n-1, w (2), s?]; otherwise g is free.
struct LinearSolution {
  std::vector<Eigen::Vector3d> velocities;
  Eigen::Vector3d gravity;
  double scale = 1.0;
};

LinearSolution SolveVelocitiesAndGravity(const std::vector<AlignmentPair>& pairs,
                                         bool estimate_scale, const Eigen::Vector3d* g0,
                                         const Eigen::Matrix<double, 3, 2>* basis) {
  const int num_frames = static_cast<int>(pairs.size()) + 1;
  const int gravity_size = g0 == nullptr ? 3 : 2;
  const int gravity_col = 3 * num_frames;
  const int scale_col = gravity_col + gravity_size;
  const int unknowns = scale_col + (estimate_scale ? 1 : 0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6 * (num_frames - 1), unknowns);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(A.rows());
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  for (int k = 0; k + 1 < num_frames; ++k) {
    const AlignmentPair& pair = pairs[k];
    const factors::PreintegratedImu& d = pair.imu->preintegrated();
    const double dt = d.dt_s;
    const int row = 6 * k;
    // Gravity enters as G * g; G = coefficient, with g = g0 + basis w when refined.
    const auto add_gravity = [&](int r, const Eigen::Matrix3d& G) {
      if (g0 == nullptr) {
        A.block<3, 3>(r, gravity_col) = G;
      } else {
        A.block<3, 2>(r, gravity_col) = G * *basis;
        b.segment<3>(r) -= G * *g0;
      }
    };
    // v_i dt + g dt^2 / 2 - s dp_body = lever - R_i dp
    A.block<3, 3>(row, 3 * k) = dt * I;
    add_gravity(row, 0.5 * dt * dt * I);
    b.segment<3>(row) += pair.lever_arm - pair.R_visual_imu_i * d.delta_p;
    if (estimate_scale) {
      A.block<3, 1>(row, scale_col) = -pair.dp_body;
    } else {
      b.segment<3>(row) += pair.dp_body;
    }
    // v_j - v_i - g dt = R_i dv
    A.block<3, 3>(row + 3, 3 * k) = -I;
    A.block<3, 3>(row + 3, 3 * (k + 1)) = I;
    add_gravity(row + 3, -dt * I);
    b.segment<3>(row + 3) += pair.R_visual_imu_i * d.delta_v;
  }
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  LinearSolution solution;
  for (int k = 0; k < num_frames; ++k) solution.velocities.push_back(x.segment<3>(3 * k));
  solution.gravity = g0 == nullptr ? Eigen::Vector3d(x.segment<3>(gravity_col))
                                   : Eigen::Vector3d(*g0 + *basis * x.segment<2>(gravity_col));
  if (estimate_scale) solution.scale = x(scale_col);
  return solution;
}

// Gauss-Newton on sum |Log(dR(b_g)^T R_i^T R_j)|^2 with dR(b_g) ~ dR Exp(J (b_g - b_lin)).
Eigen::Vector3d EstimateGyroBias(const std::vector<AlignmentPair>& pairs,
                                 const std::vector<Eigen::Matrix3d>& R_visual_imu) {
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  for (int iteration = 0; iteration < 3; ++iteration) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < pairs.size(); ++k) {
      const factors::PreintegratedImu& d = pairs[k].imu->preintegrated();
      const Eigen::Quaterniond dR = d.CorrectedDeltaRotation(gyro_bias);
      const Eigen::Quaterniond R_ij(R_visual_imu[k].transpose() * R_visual_imu[k + 1]);
      const Eigen::Vector3d r = core::LogSO3(Eigen::Quaterniond(dR.conjugate() * R_ij));
      H += d.d_rot_d_bg.transpose() * d.d_rot_d_bg;
      g += d.d_rot_d_bg.transpose() * r;
    }
    gyro_bias += H.ldlt().solve(g);
  }
  return gyro_bias;
}

}  // namespace

StaticInitialization InitializeStatic(const std::vector<core::ImuSample>& samples,
                                      const core::ImuCalibration& imu,
                                      const StaticInitConfig& config, double gravity_m_s2) {
  StaticInitialization result;
  if (samples.size() < 2) {
    result.reason = "need 2 IMU samples, have " + std::to_string(samples.size());
    return result;
  }
  const double span_s = core::NsToSeconds(samples.back().t_ns - samples.front().t_ns);
  if (span_s < config.window_s) {
    result.reason =
        "need " + Fixed(config.window_s, 2) + " s of IMU samples, have " + Fixed(span_s, 2) + " s";
    return result;
  }
  const int64_t window_start_ns = samples.back().t_ns - core::SecondsToNs(config.window_s);
  std::vector<Eigen::Vector3d> accel;
  std::vector<Eigen::Vector3d> gyro;
  for (const core::ImuSample& sample : samples) {
    if (sample.t_ns < window_start_ns) continue;
    accel.push_back(sample.accel);
    gyro.push_back(sample.gyro);
  }
  const Eigen::Vector3d accel_mean = Mean(accel);
  const Eigen::Vector3d gyro_mean = Mean(gyro);
  result.accel_std_m_s2 = VectorStd(accel, accel_mean);
  result.gyro_std_rad_s = VectorStd(gyro, gyro_mean);
  if (!accel_mean.allFinite() || !gyro_mean.allFinite()) {
    result.reason = "non-finite IMU samples in the window";
    return result;
  }
  if (result.accel_std_m_s2 > config.max_accel_std_m_s2) {
    result.reason = "not static: accel std " + Fixed(result.accel_std_m_s2, 2) + " m/s^2 > " +
                    Fixed(config.max_accel_std_m_s2, 2);
    return result;
  }
  if (result.gyro_std_rad_s > config.max_gyro_std_rad_s) {
    result.reason = "not static: gyro std " + Fixed(result.gyro_std_rad_s, 3) + " rad/s > " +
                    Fixed(config.max_gyro_std_rad_s, 3);
    return result;
  }
  if (std::abs(accel_mean.norm() - gravity_m_s2) > config.max_gravity_error_m_s2) {
    result.reason = "mean specific force " + Fixed(accel_mean.norm(), 2) +
                    " m/s^2 is not gravity (" + Fixed(gravity_m_s2, 2) + " +- " +
                    Fixed(config.max_gravity_error_m_s2, 2) + ")";
    return result;
  }
  // At rest the accelerometer reads R_world_imu^T * (0, 0, g): "up" in the IMU frame.
  const Eigen::Quaterniond q_world_imu =
      Eigen::Quaterniond::FromTwoVectors(accel_mean, Eigen::Vector3d::UnitZ());
  const Eigen::Quaterniond q_world_body = q_world_imu * imu.T_body_imu.quaternion().conjugate();
  result.state.t_ns = samples.back().t_ns;
  result.state.SetPose(core::SE3d(q_world_body, Eigen::Vector3d::Zero()));
  result.state.SetGyroBias(gyro_mean);
  result.ok = true;
  return result;
}

VisualInertialAlignment AlignVisualInertial(
    const std::vector<AlignmentFrame>& frames, const std::vector<core::ImuSegment>& segments,
    const core::ImuCalibration& imu, const AlignmentConfig& config,
    const factors::ImuPreintegrationConfig& preintegration) {
  VisualInertialAlignment result;
  if (static_cast<int>(frames.size()) < config.min_keyframes) {
    result.reason = "need " + std::to_string(config.min_keyframes) + " keyframes, have " +
                    std::to_string(frames.size());
    return result;
  }
  if (segments.size() + 1 != frames.size()) {
    throw core::DegenerateInputError(
        "alignment needs one IMU segment between consecutive "
        "frames (" +
        std::to_string(frames.size()) + " frames, " + std::to_string(segments.size()) +
        " segments)");
  }
  for (size_t k = 0; k < segments.size(); ++k) {
    if (segments[k].t0_ns != frames[k].t_ns || segments[k].t1_ns != frames[k + 1].t_ns) {
      throw core::DegenerateInputError("IMU segment " + std::to_string(k) +
                                       " does not span its frames");
    }
  }
  const core::SE3d& T_body_imu = imu.T_body_imu;
  const Eigen::Matrix3d R_body_imu = T_body_imu.rotationMatrix();
  const Eigen::Vector3d& p_body_imu = T_body_imu.translation();
  std::vector<Eigen::Matrix3d> R_visual_imu;
  for (const AlignmentFrame& frame : frames) {
    R_visual_imu.push_back(frame.T_visual_body.rotationMatrix() * R_body_imu);
  }
  std::vector<std::unique_ptr<factors::ImuPreintegration>> preintegrations;
  std::vector<AlignmentPair> pairs;
  for (size_t k = 0; k < segments.size(); ++k) {
    preintegrations.push_back(std::make_unique<factors::ImuPreintegration>(
        segments[k], imu, preintegration, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
    AlignmentPair pair;
    pair.imu = preintegrations.back().get();
    pair.R_visual_imu_i = R_visual_imu[k];
    const core::SE3d& T_i = frames[k].T_visual_body;
    const core::SE3d& T_j = frames[k + 1].T_visual_body;
    pair.dp_body = T_j.translation() - T_i.translation();
    pair.lever_arm = (T_j.rotationMatrix() - T_i.rotationMatrix()) * p_body_imu;
    pairs.push_back(pair);
  }

  result.gyro_bias = EstimateGyroBias(pairs, R_visual_imu);
  for (auto& preintegrated : preintegrations) {
    preintegrated->Reintegrate(result.gyro_bias, Eigen::Vector3d::Zero());
  }

  if (config.estimate_scale) {
    std::vector<Eigen::Vector3d> accelerations;
    for (const AlignmentPair& pair : pairs) {
      const factors::PreintegratedImu& d = pair.imu->preintegrated();
      accelerations.push_back(pair.R_visual_imu_i * d.delta_v / d.dt_s);
    }
    const double excitation = VectorStd(accelerations, Mean(accelerations));
    if (excitation < config.min_accel_excitation_m_s2) {
      result.reason = "not enough motion: accel excitation " + Fixed(excitation, 2) + " m/s^2 < " +
                      Fixed(config.min_accel_excitation_m_s2, 2);
      return result;
    }
  }

  const double gravity = preintegration.gravity_m_s2;
  LinearSolution solution =
      SolveVelocitiesAndGravity(pairs, config.estimate_scale, nullptr, nullptr);
  result.gravity_visual = solution.gravity;
  const double magnitude = solution.gravity.norm();
  if (!std::isfinite(magnitude) || std::abs(magnitude - gravity) > config.max_gravity_error_m_s2) {
    result.reason = "gravity magnitude " + Fixed(magnitude, 2) + " m/s^2 differs from " +
                    Fixed(gravity, 2) + " by more than " + Fixed(config.max_gravity_error_m_s2, 2);
    return result;
  }
  if (config.estimate_scale && !(solution.scale > 0.0)) {
    result.reason = "scale estimate " + Fixed(solution.scale, 3) + " is not positive";
    return result;
  }
  Eigen::Vector3d direction = solution.gravity.normalized();
  for (int iteration = 0; iteration < 4; ++iteration) {
    const Eigen::Vector3d g0 = gravity * direction;
    const Eigen::Matrix<double, 3, 2> basis = TangentBasis(direction);
    solution = SolveVelocitiesAndGravity(pairs, config.estimate_scale, &g0, &basis);
    direction = solution.gravity.normalized();
  }
  result.scale = solution.scale;

  // g_visual points along -z_world.
  result.q_world_visual = Eigen::Quaterniond::FromTwoVectors(direction, -Eigen::Vector3d::UnitZ());
  const Eigen::Matrix3d R_world_visual = result.q_world_visual.toRotationMatrix();
  for (size_t k = 0; k < frames.size(); ++k) {
    const core::SE3d& T_visual_body = frames[k].T_visual_body;
    const Eigen::Matrix3d R_world_body = R_world_visual * T_visual_body.rotationMatrix();
    KeyframeState state;
    state.t_ns = frames[k].t_ns;
    state.SetPose(
        core::SE3d(R_world_body, R_world_visual * (result.scale * T_visual_body.translation())));
    // The solved velocities are the IMU's; the body's differs by the lever arm.
    const Eigen::Vector3d gyro = k + 1 < frames.size() ? segments[k].samples.front().gyro
                                                       : segments.back().samples.back().gyro;
    const Eigen::Vector3d omega_body = R_body_imu * (gyro - result.gyro_bias);
    state.SetVelocity(R_world_visual * solution.velocities[k] -
                      R_world_body * omega_body.cross(p_body_imu));
    state.SetGyroBias(result.gyro_bias);
    result.states.push_back(state);
  }
  result.ok = true;
  return result;
}

namespace {

// Largest distance of a frame from the first, the visual motion of a still vehicle being
// the frontend's jitter.
double VisualMotion(const std::vector<AlignmentFrame>& frames) {
  double motion = 0.0;
  for (const AlignmentFrame& frame : frames) {
    motion = std::max(
        motion,
        (frame.T_visual_body.translation() - frames.front().T_visual_body.translation()).norm());
  }
  return motion;
}

// The static start over `frames`, which span at least the window and stand still.
InertialStart StaticStart(const std::vector<AlignmentFrame>& keyframes,
                          const std::vector<AlignmentFrame>& frames,
                          const std::vector<core::ImuSample>& imu,
                          const core::ImuCalibration& calibration, const StaticInitConfig& config,
                          double gravity_m_s2) {
  InertialStart start;
  std::vector<core::ImuSample> samples;
  for (const core::ImuSample& sample : imu) {
    if (sample.t_ns >= frames.front().t_ns && sample.t_ns <= frames.back().t_ns) {
      samples.push_back(sample);
    }
  }
  const StaticInitialization still = InitializeStatic(samples, calibration, config, gravity_m_s2);
  if (!still.ok) {
    start.reason = "frames still but IMU not: " + still.reason;
    return start;
  }
  // "Up" seen by the still IMU, in the visual frame of the last frame.
  const Eigen::Vector3d up_body =
      still.state.T_world_body().quaternion().conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_visual = frames.back().T_visual_body.quaternion() * up_body;
  start.q_world_visual = Eigen::Quaterniond::FromTwoVectors(up_visual, Eigen::Vector3d::UnitZ());
  for (const AlignmentFrame& keyframe : keyframes) {
    KeyframeState state;
    state.t_ns = keyframe.t_ns;
    state.SetPose(core::SE3d(start.q_world_visual, Eigen::Vector3d::Zero()) *
                  keyframe.T_visual_body);
    state.SetGyroBias(still.state.gyro_bias_vector());
    start.states.push_back(state);
  }
  start.mode = "static";
  start.ok = true;
  return start;
}

}  // namespace

InertialStart InitializeInertial(const std::vector<AlignmentFrame>& keyframes,
                                 const std::vector<AlignmentFrame>& frames,
                                 const std::vector<core::ImuSample>& imu,
                                 const core::ImuCalibration& calibration,
                                 const InitializationConfig& config,
                                 const factors::ImuPreintegrationConfig& preintegration) {
  InertialStart start;
  if (keyframes.empty() || frames.empty()) {
    start.reason = "no keyframes yet";
    return start;
  }
  const StaticInitConfig& still = config.static_start;
  const double span_s = core::NsToSeconds(frames.back().t_ns - frames.front().t_ns);
  const double motion_m = VisualMotion(frames);
  if (motion_m <= still.max_visual_motion_m) {
    if (span_s < still.window_s) {
      start.reason = "still for " + Fixed(span_s, 2) + " of static_start.window_s " +
                     Fixed(still.window_s, 2) + " s";
      return start;
    }
    return StaticStart(keyframes, frames, imu, calibration, still, preintegration.gravity_m_s2);
  }
  const int needed = config.moving_start.min_keyframes;
  if (static_cast<int>(keyframes.size()) < needed) {
    start.reason = "moving (" + Fixed(motion_m, 3) + " m): need " + std::to_string(needed) +
                   " keyframes, have " + std::to_string(keyframes.size());
    return start;
  }
  std::vector<core::ImuSegment> segments;
  for (size_t k = 0; k + 1 < keyframes.size(); ++k) {
    segments.push_back(core::CutImuSegment(imu, keyframes[k].t_ns, keyframes[k + 1].t_ns));
  }
  const VisualInertialAlignment aligned =
      AlignVisualInertial(keyframes, segments, calibration, config.moving_start, preintegration);
  if (!aligned.ok) {
    start.reason = aligned.reason;
    return start;
  }
  start.mode = "moving";
  start.q_world_visual = aligned.q_world_visual;
  start.states = aligned.states;
  start.ok = true;
  return start;
}

}  // namespace perch::backend
