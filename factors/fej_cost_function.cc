#include "factors/fej_cost_function.h"

#include <glog/logging.h>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <utility>

#include "factors/pose_manifold.h"

namespace perch::factors {
namespace {

// Manifolds up to the pose block's size are handled without heap allocations (Evaluate
// runs for every factor on a frozen state in every solver iteration).
constexpr int kMaxAmbient = 7;
constexpr int kMaxTangent = 6;
using PlusJacobianMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor,
                                         kMaxAmbient, kMaxTangent>;
using AmbientMap = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor,
                                 kMaxAmbient, kMaxAmbient>;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

PlusJacobianMatrix PlusJacobian(const ceres::Manifold& manifold, const double* x) {
  PlusJacobianMatrix P(manifold.AmbientSize(), manifold.TangentSize());
  CHECK(manifold.PlusJacobian(x, P.data()));
  return P;
}

// Per-thread buffers: Ceres may evaluate residual blocks from several threads.
struct Scratch {
  std::vector<const double*> point;
  std::vector<double*> inner_jacobians;
  std::vector<double> residuals;
  std::vector<double> ambient;
};

}  // namespace

FejCostFunction::FejCostFunction(const ceres::CostFunction* inner,
                                 std::vector<const double*> frozen_values,
                                 std::vector<const ceres::Manifold*> manifolds)
    : inner_(inner), frozen_values_(std::move(frozen_values)), manifolds_(std::move(manifolds)) {
  CHECK(inner_ != nullptr);
  CHECK_EQ(frozen_values_.size(), inner_->parameter_block_sizes().size());
  CHECK_EQ(manifolds_.size(), frozen_values_.size());
  for (const ceres::Manifold* manifold : manifolds_) {
    CHECK(manifold == nullptr ||
          (manifold->AmbientSize() <= kMaxAmbient && manifold->TangentSize() <= kMaxTangent));
    is_pose_.push_back(dynamic_cast<const PoseManifold*>(manifold) != nullptr);
  }
  // The frozen values never change: their PlusJacobians are computed once.
  frozen_plus_jacobians_.resize(frozen_values_.size());
  for (size_t k = 0; k < frozen_values_.size(); ++k) {
    if (is_pose_[k] && frozen_values_[k] != nullptr) {
      CHECK(manifolds_[k]->PlusJacobian(frozen_values_[k], frozen_plus_jacobians_[k].data()));
    }
  }
  *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
  set_num_residuals(inner_->num_residuals());
}

bool FejCostFunction::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  if (!inner_->Evaluate(parameters, residuals, nullptr)) return false;
  if (jacobians == nullptr) return true;

  thread_local Scratch scratch;
  const std::vector<int32_t>& sizes = parameter_block_sizes();
  const size_t num_blocks = sizes.size();
  const int rows = num_residuals();
  const auto reprojected = [&](size_t k) {
    return jacobians[k] != nullptr && frozen_values_[k] != nullptr && manifolds_[k] != nullptr;
  };
  size_t ambient_size = 0;
  for (size_t k = 0; k < num_blocks; ++k) {
    if (reprojected(k)) ambient_size += static_cast<size_t>(rows) * sizes[k];
  }
  scratch.point.assign(parameters, parameters + num_blocks);
  scratch.inner_jacobians.assign(jacobians, jacobians + num_blocks);
  scratch.residuals.resize(rows);
  scratch.ambient.resize(ambient_size);
  size_t offset = 0;
  for (size_t k = 0; k < num_blocks; ++k) {
    if (frozen_values_[k] != nullptr) scratch.point[k] = frozen_values_[k];
    if (!reprojected(k)) continue;  // Euclidean: the inner Jacobian is written in place
    scratch.inner_jacobians[k] = scratch.ambient.data() + offset;
    offset += static_cast<size_t>(rows) * sizes[k];
  }
  if (!inner_->Evaluate(scratch.point.data(), scratch.residuals.data(),
                        scratch.inner_jacobians.data())) {
    return false;
  }
  for (size_t k = 0; k < num_blocks; ++k) {
    if (!reprojected(k)) continue;
    Eigen::Map<RowMajorMatrix> out(jacobians[k], rows, sizes[k]);
    const Eigen::Map<const RowMajorMatrix> ambient(scratch.inner_jacobians[k], rows, sizes[k]);
    const ceres::Manifold& manifold = *manifolds_[k];
    if (is_pose_[k]) {
      // Orthonormal columns (unit quaternion): P^+ = P^T, all sizes fixed.
      Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
      manifold.PlusJacobian(parameters[k], P.data());
      const Eigen::Matrix<double, 7, 7> M = frozen_plus_jacobians_[k] * P.transpose();
      out.noalias() = ambient * M;
      continue;
    }
    const PlusJacobianMatrix P0 = PlusJacobian(manifold, frozen_values_[k]);
    const PlusJacobianMatrix P = PlusJacobian(manifold, parameters[k]);
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxTangent, kMaxTangent> PtP =
        P.transpose() * P;
    const AmbientMap M = P0 * PtP.ldlt().solve(P.transpose());  // P0 P^+
    out.noalias() = ambient * M;
  }
  return true;
}

}  // namespace perch::factors
