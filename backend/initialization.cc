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
#include "factors/noise_model.h"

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
  factors::ImuPreintegration* imu = nullptr;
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

// The unknowns of the inertial-only MAP refinement (step 4 of the header), visual frame,
// and the posterior uncertainty of the two the motion may leave poorly observed.
struct InertialEstimate {
  Eigen::Vector3d gravity_direction;        // unit, along g
  std::vector<Eigen::Vector3d> velocities;  // of the IMU, one per frame
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  double scale = 1.0;
  double gravity_sigma_rad = 0.0;
  double accel_bias_sigma_m_s2 = 0.0;

  bool AllFinite() const {
    bool finite = gravity_direction.allFinite() && gyro_bias.allFinite() &&
                  accel_bias.allFinite() && std::isfinite(scale) &&
                  std::isfinite(gravity_sigma_rad) && std::isfinite(accel_bias_sigma_m_s2);
    for (const Eigen::Vector3d& v : velocities) finite = finite && v.allFinite();
    return finite;
  }
};

// Columns of the refinement's Jacobian: [v_0 .. v_n-1, gravity tangent (2), b_g, b_a, s?].
struct RefinementColumns {
  int gravity = 0;
  int gyro_bias = 0;
  int accel_bias = 0;
  int scale = 0;
  int size = 0;

  RefinementColumns(int num_frames, bool estimate_scale)
      : gravity(3 * num_frames),
        gyro_bias(gravity + 2),
        accel_bias(gyro_bias + 3),
        scale(accel_bias + 3),
        size(scale + (estimate_scale ? 1 : 0)) {}
  int velocity(int k) const { return 3 * k; }
};

// The whitened residual r and its Jacobian J along the refinement's update (RefineInertial).
struct WhitenedSystem {
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
};

// The whitened [r_rot, r_v, r_p] of pair k (the IMU factor's residual with the poses held
// at the visual ones, IMU states in the visual frame, g = gravity n) into rows `row`:
//   r_rot = Log(dR(b_g)^T R_i^T R_j),
//   r_v = R_i^T (v_j - v_i - g dt) - dv(b_g, b_a),
//   r_p = R_i^T (s dp_body + lever - v_i dt - g dt^2 / 2) - dp(b_g, b_a).
void AddPairResidual(const AlignmentPair& pair, const Eigen::Matrix3d& R_visual_imu_j, int k,
                     double gravity, const Eigen::Matrix<double, 3, 2>& basis,
                     const InertialEstimate& x, const RefinementColumns& columns,
                     double sigma_scale, int row, WhitenedSystem* system) {
  const factors::PreintegratedImu& d = pair.imu->preintegrated();
  const double dt = d.dt_s;
  const Eigen::Matrix3d R_i_T = pair.R_visual_imu_i.transpose();
  const Eigen::Vector3d g = gravity * x.gravity_direction;
  const Eigen::Matrix<double, 3, 2> d_g = gravity * basis;
  const Eigen::Vector3d& v_i = x.velocities[k];
  const Eigen::Vector3d& v_j = x.velocities[k + 1];

  Eigen::Matrix<double, 9, 1> raw;
  Eigen::MatrixXd d_raw = Eigen::MatrixXd::Zero(9, columns.size);
  const Eigen::Quaterniond R_ij(R_i_T * R_visual_imu_j);
  const Eigen::Vector3d r_rot =
      core::LogSO3(Eigen::Quaterniond(d.CorrectedDeltaRotation(x.gyro_bias).conjugate() * R_ij));
  raw.segment<3>(0) = r_rot;
  // dR(b_g + e) = dR(b_g) Exp(Jr(phi) d_rot_d_bg e), phi = d_rot_d_bg (b_g - b_g_lin).
  const Eigen::Vector3d phi = d.d_rot_d_bg * (x.gyro_bias - d.gyro_bias);
  d_raw.block<3, 3>(0, columns.gyro_bias) =
      -core::LeftJacobianInverseSO3(r_rot) * core::RightJacobianSO3(phi) * d.d_rot_d_bg;

  raw.segment<3>(3) =
      R_i_T * (v_j - v_i - g * dt) - d.CorrectedDeltaVelocity(x.gyro_bias, x.accel_bias);
  d_raw.block<3, 3>(3, columns.velocity(k)) = -R_i_T;
  d_raw.block<3, 3>(3, columns.velocity(k + 1)) = R_i_T;
  d_raw.block<3, 2>(3, columns.gravity) = -dt * R_i_T * d_g;
  d_raw.block<3, 3>(3, columns.gyro_bias) = -d.d_vel_d_bg;
  d_raw.block<3, 3>(3, columns.accel_bias) = -d.d_vel_d_ba;

  raw.segment<3>(6) =
      R_i_T * (x.scale * pair.dp_body + pair.lever_arm - v_i * dt - 0.5 * dt * dt * g) -
      d.CorrectedDeltaPosition(x.gyro_bias, x.accel_bias);
  d_raw.block<3, 3>(6, columns.velocity(k)) = -dt * R_i_T;
  d_raw.block<3, 2>(6, columns.gravity) = -0.5 * dt * dt * R_i_T * d_g;
  d_raw.block<3, 3>(6, columns.gyro_bias) = -d.d_pos_d_bg;
  d_raw.block<3, 3>(6, columns.accel_bias) = -d.d_pos_d_ba;
  if (columns.size > columns.scale) d_raw.block<3, 1>(6, columns.scale) = R_i_T * pair.dp_body;

  // The deltas' own 9x9 covariance [dtheta, dv, dp] weighs them, as in the IMU factor, with
  // the sigmas scaled by imu_sigma_scale.
  const Eigen::MatrixXd sqrt_information =
      factors::SqrtInformationFromCovariance(pair.imu->FactorCovariance().topLeftCorner<9, 9>()) /
      sigma_scale;
  system->r.segment<9>(row) = sqrt_information * raw;
  system->J.middleRows<9>(row) = sqrt_information * d_raw;
}

// All pairs' residuals and the zero-mean bias priors at the estimate x.
WhitenedSystem BuildRefinementSystem(const std::vector<AlignmentPair>& pairs,
                                     const std::vector<Eigen::Matrix3d>& R_visual_imu,
                                     double gravity, const AlignmentConfig& config,
                                     const RefinementColumns& columns, const InertialEstimate& x) {
  const int prior_row = 9 * static_cast<int>(pairs.size());
  WhitenedSystem system{Eigen::VectorXd::Zero(prior_row + 6),
                        Eigen::MatrixXd::Zero(prior_row + 6, columns.size)};
  const Eigen::Matrix<double, 3, 2> basis = TangentBasis(x.gravity_direction);
  for (size_t k = 0; k < pairs.size(); ++k) {
    AddPairResidual(pairs[k], R_visual_imu[k + 1], static_cast<int>(k), gravity, basis, x, columns,
                    config.imu_sigma_scale, 9 * static_cast<int>(k), &system);
  }
  const double gyro_sigma = config.gyro_bias_prior_sigma_rad_s;
  const double accel_sigma = config.accel_bias_prior_sigma_m_s2;
  system.r.segment<3>(prior_row) = x.gyro_bias / gyro_sigma;
  system.J.block<3, 3>(prior_row, columns.gyro_bias).diagonal().setConstant(1.0 / gyro_sigma);
  system.r.segment<3>(prior_row + 3) = x.accel_bias / accel_sigma;
  system.J.block<3, 3>(prior_row + 3, columns.accel_bias).diagonal().setConstant(1.0 / accel_sigma);
  return system;
}

// Square root of the largest eigenvalue of a covariance block: the worst direction's sigma.
double WorstSigma(const Eigen::MatrixXd& covariance) {
  return std::sqrt(std::max(
      0.0, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(covariance).eigenvalues().maxCoeff()));
}

// Step 4 of the header: Gauss-Newton on the IMU residuals of all pairs and zero-mean priors
// on both biases, the poses held at the visual ones. Updates: v += e_v, b += e_b, s += e_s,
// n <- normalize(n + basis e_g) on the 2-sphere. A segment is re-integrated when the biases
// move past the preintegration's thresholds, so the first-order correction stays accurate.
// The posterior covariance (J^T J)^-1 at the result gives the sigmas.
void RefineInertial(const std::vector<AlignmentPair>& pairs,
                    const std::vector<Eigen::Matrix3d>& R_visual_imu, double gravity,
                    const AlignmentConfig& config, InertialEstimate* x) {
  const int num_frames = static_cast<int>(x->velocities.size());
  const RefinementColumns columns(num_frames, config.estimate_scale);
  for (int iteration = 0; iteration < config.refinement_iterations; ++iteration) {
    const Eigen::Matrix<double, 3, 2> basis = TangentBasis(x->gravity_direction);
    const WhitenedSystem system =
        BuildRefinementSystem(pairs, R_visual_imu, gravity, config, columns, *x);
    const Eigen::VectorXd step = system.J.colPivHouseholderQr().solve(-system.r);
    for (int k = 0; k < num_frames; ++k) x->velocities[k] += step.segment<3>(columns.velocity(k));
    x->gravity_direction =
        (x->gravity_direction + basis * step.segment<2>(columns.gravity)).normalized();
    x->gyro_bias += step.segment<3>(columns.gyro_bias);
    x->accel_bias += step.segment<3>(columns.accel_bias);
    if (config.estimate_scale) x->scale += step(columns.scale);
    for (const AlignmentPair& pair : pairs) {
      if (pair.imu->NeedsReintegration(x->gyro_bias, x->accel_bias)) {
        pair.imu->Reintegrate(x->gyro_bias, x->accel_bias);
      }
    }
  }
  // J = Q R, so (J^T J)^-1 = R^-1 R^-T without squaring J's condition number.
  const Eigen::MatrixXd J =
      BuildRefinementSystem(pairs, R_visual_imu, gravity, config, columns, *x).J;
  const Eigen::MatrixXd R =
      J.householderQr().matrixQR().topRows(columns.size).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd R_inverse =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(columns.size, columns.size));
  const Eigen::MatrixXd covariance = R_inverse * R_inverse.transpose();
  x->gravity_sigma_rad = WorstSigma(covariance.block(columns.gravity, columns.gravity, 2, 2));
  x->accel_bias_sigma_m_s2 =
      WorstSigma(covariance.block(columns.accel_bias, columns.accel_bias, 3, 3));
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

  InertialEstimate estimate;
  estimate.gravity_direction = direction;
  estimate.velocities = solution.velocities;
  estimate.gyro_bias = result.gyro_bias;
  estimate.scale = solution.scale;
  RefineInertial(pairs, R_visual_imu, gravity, config, &estimate);
  if (!estimate.AllFinite() || (config.estimate_scale && !(estimate.scale > 0.0))) {
    result.reason = "inertial refinement diverged (scale " + Fixed(estimate.scale, 3) + ")";
    return result;
  }
  result.scale = estimate.scale;
  result.gyro_bias = estimate.gyro_bias;
  result.accel_bias = estimate.accel_bias;
  result.gravity_sigma_rad = estimate.gravity_sigma_rad;
  result.accel_bias_sigma_m_s2 = estimate.accel_bias_sigma_m_s2;

  // g_visual points along -z_world.
  result.q_world_visual =
      Eigen::Quaterniond::FromTwoVectors(estimate.gravity_direction, -Eigen::Vector3d::UnitZ());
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
    state.SetVelocity(R_world_visual * estimate.velocities[k] -
                      R_world_body * omega_body.cross(p_body_imu));
    state.SetGyroBias(result.gyro_bias);
    state.SetAccelBias(result.accel_bias);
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
  const auto before = [](const core::ImuSample& sample, int64_t t_ns) {
    return sample.t_ns < t_ns;
  };
  const auto first = std::lower_bound(imu.begin(), imu.end(), frames.front().t_ns, before);
  const auto last = std::lower_bound(first, imu.end(), frames.back().t_ns + 1, before);
  const std::vector<core::ImuSample> samples(first, last);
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
