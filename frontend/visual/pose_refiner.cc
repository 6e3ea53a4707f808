#include "frontend/visual/pose_refiner.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "core/camera_model.h"
#include "core/lie.h"
#include "frontend/visual/robust_weight.h"

namespace perch::frontend {
namespace {

// 1.4826 x median |e| estimates the standard deviation of Gaussian residuals.
constexpr double kMadToSigma = 1.4826;

}  // namespace

PoseRefiner::PoseRefiner(const PoseRefinementConfig& config, const StereoCamera& camera)
    : config_(config), camera_(camera) {}

bool PoseRefiner::Residual(const PoseObservation& observation, const core::SE3d& T_cam_world,
                           Eigen::Vector2d* e, Eigen::Matrix<double, 2, 6>* J) const {
  const Eigen::Vector3d p_cam = T_cam_world * observation.p_world;
  if (p_cam.z() <= core::kMinProjectionDepthM) return false;
  const Eigen::Vector2d error = camera_.Project(p_cam) - observation.uv_px;
  Eigen::Matrix<double, 2, 6> d_uv_d_xi;
  d_uv_d_xi.leftCols<3>() = camera_.ProjectJacobian(p_cam);
  d_uv_d_xi.rightCols<3>() = -d_uv_d_xi.leftCols<3>() * core::Hat(p_cam);
  const double inv_sigma = 1.0 / observation.sigma_px;
  if (observation.is_edgelet) {
    *e = Eigen::Vector2d(inv_sigma * observation.grad_dir.dot(error), 0.0);
    if (J != nullptr) {
      J->row(0) = inv_sigma * observation.grad_dir.transpose() * d_uv_d_xi;
      J->row(1).setZero();
    }
  } else {
    *e = inv_sigma * error;
    if (J != nullptr) *J = inv_sigma * d_uv_d_xi;
  }
  return true;
}

double PoseRefiner::Cost(const std::vector<PoseObservation>& observations,
                         const core::SE3d& T_cam_world, double scale) const {
  double cost = 0.0;
  for (const PoseObservation& observation : observations) {
    Eigen::Vector2d e;
    // Points behind the camera cost as much as the worst outlier of a Tukey loss.
    cost += Residual(observation, T_cam_world, &e, nullptr)
                ? RobustCost(config_.robust, e.norm() / scale)
                : RobustCost(config_.robust, 1e3);
  }
  return cost;
}

double PoseRefiner::Scale(const std::vector<PoseObservation>& observations,
                          const core::SE3d& T_cam_world) const {
  std::vector<double> norms;
  norms.reserve(observations.size());
  for (const PoseObservation& observation : observations) {
    Eigen::Vector2d e;
    if (Residual(observation, T_cam_world, &e, nullptr)) norms.push_back(e.norm());
  }
  if (norms.empty()) return 1.0;
  auto middle = norms.begin() + static_cast<std::ptrdiff_t>(norms.size() / 2);
  std::nth_element(norms.begin(), middle, norms.end());
  return std::max(1.0, kMadToSigma * *middle);
}

PoseRefinementResult PoseRefiner::Refine(const std::vector<PoseObservation>& observations,
                                         core::SE3d* T_cam_world) const {
  PoseRefinementResult result;
  result.inliers.assign(observations.size(), false);
  if (observations.size() < 3) return result;
  core::SE3d T = *T_cam_world;
  for (int iteration = 0; iteration < config_.max_iterations; ++iteration) {
    const double scale = Scale(observations, T);
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    core::Vector6d g = core::Vector6d::Zero();
    for (const PoseObservation& observation : observations) {
      Eigen::Vector2d e;
      Eigen::Matrix<double, 2, 6> J;
      if (!Residual(observation, T, &e, &J)) continue;
      const double w = RobustWeight(config_.robust, e.norm() / scale);
      H.noalias() += w * J.transpose() * J;
      g.noalias() += w * J.transpose() * e;
    }
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12)) return result;
    const core::Vector6d dxi = -ldlt.solve(g);
    const core::SE3d T_new = core::ExpSE3(dxi) * T;
    result.iterations = iteration + 1;
    if (Cost(observations, T_new, scale) > Cost(observations, T, scale)) break;
    T = T_new;
    if (dxi.norm() < config_.min_update_norm) break;
  }
  result.converged = true;
  double sum_sq = 0.0;
  for (size_t i = 0; i < observations.size(); ++i) {
    Eigen::Vector2d e;
    if (!Residual(observations[i], T, &e, nullptr)) continue;
    if (e.norm() >= config_.inlier_threshold_sigmas) continue;
    result.inliers[i] = true;
    ++result.num_inliers;
    sum_sq += e.squaredNorm();
  }
  if (result.num_inliers > 0) result.rms_inlier_sigmas = std::sqrt(sum_sq / result.num_inliers);
  *T_cam_world = T;
  return result;
}

}  // namespace perch::frontend
