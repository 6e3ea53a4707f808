#include "factors/marginalization.h"

#include <ceres/jet.h>
#include <ceres/manifold.h>
#include <glog/logging.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "factors/pose_manifold.h"

namespace perch::factors {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Minus(x, x0) of one block and, when d_delta_d_x is given, its derivative with respect to
// the ambient x (tangent x ambient).
Eigen::VectorXd BlockMinus(const LinearizationPoint& block, const double* x,
                           Eigen::MatrixXd* d_delta_d_x) {
  const int ambient_size = block.AmbientSize();
  if (block.kind == BlockKind::kEuclidean) {
    if (d_delta_d_x != nullptr)
      *d_delta_d_x = Eigen::MatrixXd::Identity(ambient_size, ambient_size);
    return Eigen::Map<const Eigen::VectorXd>(x, ambient_size) - block.x0;
  }
  using Jet = ceres::Jet<double, kPoseSize>;
  Jet x_jet[kPoseSize];
  Jet x0_jet[kPoseSize];
  for (int i = 0; i < kPoseSize; ++i) {
    x_jet[i] = Jet(x[i], i);
    x0_jet[i] = Jet(block.x0(i));
  }
  const Eigen::Matrix<Jet, kPoseTangentSize, 1> delta = PoseMinus(x_jet, x0_jet);
  Eigen::VectorXd value(kPoseTangentSize);
  if (d_delta_d_x != nullptr) d_delta_d_x->resize(kPoseTangentSize, kPoseSize);
  for (int row = 0; row < kPoseTangentSize; ++row) {
    value(row) = delta(row).a;
    if (d_delta_d_x != nullptr) d_delta_d_x->row(row) = delta(row).v.transpose();
  }
  return value;
}

// The significant eigenpairs of a symmetric positive semidefinite H, found on its
// Jacobi-scaled form Hs = D H D, D = diag(H)^-1/2 (D_ii = 0 where H_ii = 0): H = S^T diag(lambda) S
// with S = V^T D^-1 over the eigenpairs (V, lambda) of Hs above relative_threshold times its
// largest. Scaling first makes "significant" independent of units: a window's IMU bias
// blocks carry information 1e8 or more times a position's when the random walk is small, and
// a threshold relative to the largest eigenvalue of H itself then drops real information
// about positions and velocities (and, in a pseudo-inverse, makes the prior overconfident).
// The null directions of H map to null directions of Hs (H n = 0 <=> Hs D^-1 n = 0).
struct Eigenpairs {
  Eigen::VectorXd values;   // lambda, of the scaled matrix
  Eigen::MatrixXd vectors;  // V, one column per value
  Eigen::VectorXd scale;    // diag(D)

  // S = diag(sqrt(lambda)) V^T D^-1, so that S^T S = H on the significant directions.
  Eigen::MatrixXd SqrtFactor() const {
    Eigen::VectorXd inverse_scale = scale;
    for (Eigen::Index i = 0; i < scale.size(); ++i) {
      inverse_scale(i) = scale(i) > 0.0 ? 1.0 / scale(i) : 0.0;
    }
    return values.cwiseSqrt().asDiagonal() * vectors.transpose() * inverse_scale.asDiagonal();
  }
  // The generalized inverse D V diag(1 / lambda) V^T D, applied as (D V) diag(1 / lambda) (D V)^T.
  Eigen::MatrixXd ScaledVectors() const { return scale.asDiagonal() * vectors; }
};

Eigenpairs SignificantEigenpairs(const Eigen::MatrixXd& matrix, double relative_threshold) {
  const Eigen::Index n = matrix.rows();
  Eigen::VectorXd scale(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double diagonal = matrix(i, i);
    scale(i) = diagonal > 0.0 ? 1.0 / std::sqrt(diagonal) : 0.0;
  }
  const Eigen::MatrixXd scaled = scale.asDiagonal() * matrix * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(0.5 * (scaled + scaled.transpose()));
  const Eigen::VectorXd& values = eigen.eigenvalues();  // ascending
  const double threshold = relative_threshold * values.maxCoeff();
  Eigen::Index count = 0;
  while (count < values.size() && values(values.size() - 1 - count) > threshold &&
         values(values.size() - 1 - count) > 0.0) {
    ++count;
  }
  return {values.tail(count), eigen.eigenvectors().rightCols(count), scale};
}

// Tangent coordinates [offset, offset + size) of a block in H.
struct Span {
  int offset = 0;
  int size = 0;
};

// The coordinates outside `block` that row block `block` of H couples to.
std::vector<Eigen::Index> CoupledCoordinates(const Eigen::MatrixXd& H, Span block) {
  std::vector<Eigen::Index> coupled;
  const auto rows = H.middleRows(block.offset, block.size);
  for (Eigen::Index j = 0; j < H.cols(); ++j) {
    if (j >= block.offset && j < block.offset + block.size) continue;
    if (!rows.col(j).isZero(0.0)) coupled.push_back(j);
  }
  return coupled;
}

// Schur-complements marginalized blocks out of (H, b) in place, one at a time with the
// pseudo-inverse of the block's own diagonal block, fewest couplings first, skipping any
// block coupled to one already eliminated; returns which were eliminated (their rows and
// columns are left stale). In a window this takes the landmarks, which only meet poses.
// The marginal is the same as with all marginalized blocks at once (the quotient property
// of Schur complements; a null direction of a diagonal block of a PSD H has no coupling,
// so the pseudo-inverse loses nothing), at |coupled|^2 per block instead of a dense
// eigen-decomposition of H_mm, which was most of a window's marginalization.
std::vector<bool> EliminateUncoupledBlocks(const std::vector<Span>& blocks,
                                           double relative_eigen_threshold, Eigen::MatrixXd* H,
                                           Eigen::VectorXd* b) {
  std::vector<size_t> order(blocks.size());
  std::vector<size_t> degree(blocks.size());
  for (size_t i = 0; i < blocks.size(); ++i) {
    order[i] = i;
    degree[i] = CoupledCoordinates(*H, blocks[i]).size();
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t c) { return degree[a] < degree[c]; });
  std::vector<bool> eliminated(blocks.size(), false);
  std::vector<bool> is_eliminated_coordinate(static_cast<size_t>(H->rows()), false);
  for (const size_t i : order) {
    const Span block = blocks[i];
    const std::vector<Eigen::Index> coupled = CoupledCoordinates(*H, block);
    const bool touches_eliminated = std::any_of(coupled.begin(), coupled.end(), [&](auto j) {
      return is_eliminated_coordinate[static_cast<size_t>(j)];
    });
    if (touches_eliminated) continue;
    const Eigenpairs own = SignificantEigenpairs(
        H->block(block.offset, block.offset, block.size, block.size), relative_eigen_threshold);
    const Eigen::MatrixXd H_cb_V =
        (*H)(coupled, Eigen::seqN(block.offset, block.size)) * own.ScaledVectors();
    const Eigen::MatrixXd weighted = H_cb_V * own.values.cwiseInverse().asDiagonal();
    (*H)(coupled, coupled) -= weighted * H_cb_V.transpose();
    (*b)(coupled) -=
        weighted * (own.ScaledVectors().transpose() * b->segment(block.offset, block.size));
    eliminated[i] = true;
    for (int k = 0; k < block.size; ++k) {
      is_eliminated_coordinate[static_cast<size_t>(block.offset + k)] = true;
    }
  }
  return eliminated;
}

// A state block of the marginalization problem.
struct Variable {
  double* block = nullptr;
  LinearizationPoint point;
  int tangent_offset = 0;
  // d(solver tangent) / d(pose tangent), empty when both tangents coincide.
  Eigen::MatrixXd solver_from_pose_tangent;
};

Variable MakeVariable(const ceres::Problem& problem, double* block, int tangent_offset) {
  Variable variable;
  variable.block = block;
  variable.tangent_offset = tangent_offset;
  variable.point.x0 = Eigen::Map<const Eigen::VectorXd>(block, problem.ParameterBlockSize(block));
  const ceres::Manifold* manifold = problem.GetManifold(block);
  if (manifold == nullptr || dynamic_cast<const ceres::EuclideanManifold<3>*>(manifold)) {
    variable.point.kind = BlockKind::kEuclidean;
    return variable;
  }
  CHECK(dynamic_cast<const PoseManifold*>(manifold) != nullptr)
      << "Marginalize supports Euclidean and pose blocks only";
  variable.point.kind = BlockKind::kPose;
  RowMajorMatrix plus_jacobian(kPoseSize, kPoseTangentSize);
  CHECK(manifold->PlusJacobian(block, plus_jacobian.data()));
  Eigen::MatrixXd d_minus_d_x;
  BlockMinus(variable.point, block, &d_minus_d_x);
  // d(pose tangent)/d(solver tangent) = dMinus/dx * dPlus/d(solver tangent), at x = x0.
  variable.solver_from_pose_tangent = (d_minus_d_x * plus_jacobian).inverse();
  return variable;
}

}  // namespace

int LinearizationPoint::TangentSize() const {
  return kind == BlockKind::kPose ? kPoseTangentSize : AmbientSize();
}

MarginalizationPrior::MarginalizationPrior(std::vector<LinearizationPoint> kept,
                                           Eigen::MatrixXd jacobian, Eigen::VectorXd residual)
    : kept_(std::move(kept)), jacobian_(std::move(jacobian)), residual_(std::move(residual)) {
  int tangent_size = 0;
  for (const LinearizationPoint& point : kept_) {
    CHECK(point.kind != BlockKind::kPose || point.AmbientSize() == kPoseSize);
    tangent_size += point.TangentSize();
    mutable_parameter_block_sizes()->push_back(point.AmbientSize());
  }
  CHECK_GE(residual_.size(), 1);
  CHECK_EQ(jacobian_.rows(), residual_.size());
  CHECK_EQ(jacobian_.cols(), tangent_size);
  set_num_residuals(static_cast<int>(residual_.size()));
}

bool MarginalizationPrior::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const Eigen::Index rows = residual_.size();
  Eigen::VectorXd delta(jacobian_.cols());
  std::vector<Eigen::MatrixXd> d_delta_d_x(kept_.size());
  int offset = 0;
  for (size_t k = 0; k < kept_.size(); ++k) {
    const bool want_jacobian = jacobians != nullptr && jacobians[k] != nullptr;
    const int size = kept_[k].TangentSize();
    delta.segment(offset, size) =
        BlockMinus(kept_[k], parameters[k], want_jacobian ? &d_delta_d_x[k] : nullptr);
    if (want_jacobian) {
      Eigen::Map<RowMajorMatrix>(jacobians[k], rows, kept_[k].AmbientSize()) =
          jacobian_.middleCols(offset, size) * d_delta_d_x[k];
    }
    offset += size;
  }
  Eigen::Map<Eigen::VectorXd>(residuals, rows) = jacobian_ * delta + residual_;
  return true;
}

std::unique_ptr<MarginalizationPrior> MarginalizeLinearSystem(const Eigen::MatrixXd& H,
                                                              const Eigen::VectorXd& b,
                                                              int marginalized_size,
                                                              std::vector<LinearizationPoint> kept,
                                                              double relative_eigen_threshold) {
  const int n = static_cast<int>(H.rows());
  const int m = marginalized_size;
  const int k = n - m;
  CHECK_EQ(H.cols(), n);
  CHECK_EQ(b.size(), n);
  CHECK(0 <= m && m <= n);
  int kept_size = 0;
  for (const LinearizationPoint& point : kept) kept_size += point.TangentSize();
  CHECK_EQ(kept_size, k) << "kept blocks do not match the kept part of H";
  if (k == 0) return nullptr;

  Eigen::MatrixXd H_star = H.bottomRightCorner(k, k);
  Eigen::VectorXd b_star = b.tail(k);
  if (m > 0) {
    // H_km H_mm^+ = (H_km V) diag(1 / lambda) V^T over the significant eigenpairs of H_mm.
    const Eigenpairs mm = SignificantEigenpairs(H.topLeftCorner(m, m), relative_eigen_threshold);
    const Eigen::MatrixXd DV = mm.ScaledVectors();
    const Eigen::MatrixXd H_km_V = H.bottomLeftCorner(k, m) * DV;
    const Eigen::MatrixXd weighted = H_km_V * mm.values.cwiseInverse().asDiagonal();
    H_star -= weighted * H_km_V.transpose();
    b_star -= weighted * (DV.transpose() * b.head(m));
  }
  const Eigenpairs kk = SignificantEigenpairs(H_star, relative_eigen_threshold);
  if (kk.values.size() == 0) return nullptr;
  // J = diag(sqrt(lambda)) V^T D^-1 and r0 = diag(1 / sqrt(lambda)) V^T D b*, so that
  // J^T J = H* and J^T r0 = b* on the significant directions.
  Eigen::MatrixXd jacobian = kk.SqrtFactor();
  Eigen::VectorXd residual =
      kk.values.cwiseSqrt().cwiseInverse().asDiagonal() * (kk.ScaledVectors().transpose() * b_star);
  return std::make_unique<MarginalizationPrior>(std::move(kept), std::move(jacobian),
                                                std::move(residual));
}

MarginalizationResult Marginalize(const ceres::Problem& problem,
                                  const std::vector<double*>& marginalized_blocks,
                                  double relative_eigen_threshold) {
  std::vector<Variable> variables;
  std::unordered_map<const double*, size_t> variable_index;
  int tangent_size = 0;
  const auto add_variable = [&](double* block) {
    if (problem.IsParameterBlockConstant(block) || variable_index.count(block) > 0) return;
    variable_index[block] = variables.size();
    variables.push_back(MakeVariable(problem, block, tangent_size));
    tangent_size += variables.back().point.TangentSize();
  };

  const std::unordered_set<const double*> marginalized(marginalized_blocks.begin(),
                                                       marginalized_blocks.end());
  for (double* block : marginalized_blocks) {
    CHECK(problem.HasParameterBlock(block)) << "marginalized block is not in the problem";
    add_variable(block);
  }
  const size_t num_marginalized_variables = variables.size();

  MarginalizationResult result;
  std::vector<ceres::ResidualBlockId> all_residuals;
  problem.GetResidualBlocks(&all_residuals);
  std::vector<std::vector<double*>> residual_blocks;
  for (ceres::ResidualBlockId id : all_residuals) {
    std::vector<double*> blocks;
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    bool attached = false;
    for (double* block : blocks) attached = attached || marginalized.count(block) > 0;
    if (!attached) continue;
    for (double* block : blocks) add_variable(block);
    result.marginalized_residuals.push_back(id);
    residual_blocks.push_back(std::move(blocks));
  }

  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(tangent_size, tangent_size);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(tangent_size);
  for (size_t i = 0; i < result.marginalized_residuals.size(); ++i) {
    const ceres::ResidualBlockId id = result.marginalized_residuals[i];
    const std::vector<double*>& blocks = residual_blocks[i];
    const int num_residuals = problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    std::vector<RowMajorMatrix> solver_jacobians(blocks.size());
    std::vector<double*> jacobian_pointers(blocks.size(), nullptr);
    for (size_t j = 0; j < blocks.size(); ++j) {
      if (variable_index.count(blocks[j]) == 0) continue;  // constant block
      solver_jacobians[j].resize(num_residuals, problem.ParameterBlockTangentSize(blocks[j]));
      jacobian_pointers[j] = solver_jacobians[j].data();
    }
    Eigen::VectorXd residual(num_residuals);
    if (!problem.EvaluateResidualBlock(id, /*apply_loss_function=*/true, nullptr, residual.data(),
                                       jacobian_pointers.data())) {
      ++result.num_failed_residuals;
      continue;
    }
    std::vector<std::pair<const Variable*, Eigen::MatrixXd>> terms;
    for (size_t j = 0; j < blocks.size(); ++j) {
      if (jacobian_pointers[j] == nullptr) continue;
      const Variable& variable = variables[variable_index.at(blocks[j])];
      Eigen::MatrixXd jacobian = solver_jacobians[j];
      if (variable.solver_from_pose_tangent.size() > 0) {
        jacobian = jacobian * variable.solver_from_pose_tangent;
      }
      terms.emplace_back(&variable, std::move(jacobian));
    }
    for (const auto& [row_variable, row_jacobian] : terms) {
      const int row = row_variable->tangent_offset;
      b.segment(row, row_jacobian.cols()) += row_jacobian.transpose() * residual;
      for (const auto& [col_variable, col_jacobian] : terms) {
        H.block(row, col_variable->tangent_offset, row_jacobian.cols(), col_jacobian.cols()) +=
            row_jacobian.transpose() * col_jacobian;
      }
    }
  }

  std::vector<LinearizationPoint> kept;
  for (size_t v = num_marginalized_variables; v < variables.size(); ++v) {
    kept.push_back(variables[v].point);
    result.kept_blocks.push_back(variables[v].block);
  }
  std::vector<Span> marginalized_spans;
  for (size_t v = 0; v < num_marginalized_variables; ++v) {
    marginalized_spans.push_back({variables[v].tangent_offset, variables[v].point.TangentSize()});
  }
  const std::vector<bool> eliminated =
      EliminateUncoupledBlocks(marginalized_spans, relative_eigen_threshold, &H, &b);
  // The system without the eliminated blocks' coordinates.
  std::vector<int> remaining;
  int remaining_marginalized = 0;
  for (size_t v = 0; v < variables.size(); ++v) {
    if (v < num_marginalized_variables && eliminated[v]) continue;
    const Variable& variable = variables[v];
    for (int i = 0; i < variable.point.TangentSize(); ++i) {
      remaining.push_back(variable.tangent_offset + i);
    }
    if (v < num_marginalized_variables) remaining_marginalized += variable.point.TangentSize();
  }
  const Eigen::MatrixXd H_remaining = H(remaining, remaining);
  const Eigen::VectorXd b_remaining = b(remaining);
  result.prior = MarginalizeLinearSystem(H_remaining, b_remaining, remaining_marginalized,
                                         std::move(kept), relative_eigen_threshold);
  if (result.prior == nullptr) result.kept_blocks.clear();
  return result;
}

}  // namespace perch::factors
