#include "backend/window_solver.h"

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "core/stopwatch.h"
#include "factors/pose_manifold.h"

namespace perch::backend {
namespace {

using core::SecondsSince;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The largest tangent of a block coupled to an eliminated landmark (a pose).
constexpr int kMaxCoupledTangent = 6;
using Coupling = Eigen::Matrix<double, kMaxCoupledTangent, 3>;

constexpr int kMaxLazyProductColumns = 12;

// Ceres' defaults (Solver::Options) for the trust region and the stopping rules.
constexpr double kMinRadius = 1e-32;
constexpr double kMaxRadius = 1e16;
constexpr double kMinDiagonal = 1e-6;
constexpr double kMaxDiagonal = 1e32;
constexpr double kMinRelativeDecrease = 1e-3;
constexpr double kParameterTolerance = 1e-8;
constexpr double kGradientTolerance = 1e-10;

// A non-constant parameter block.
struct Block {
  double* x = nullptr;
  int ambient = 0;
  int tangent = 0;
  int offset = 0;  // in the step: dense variables first, then 3 per landmark
  const ceres::Manifold* manifold = nullptr;
  RowMajorMatrix plus_jacobian;  // ambient x tangent at x (with a manifold)
};

// The normal equations' share of one eliminated landmark.
struct LandmarkSystem {
  Eigen::Matrix3d V;                                // J_l^T J_l
  Eigen::Vector3d g;                                // J_l^T r
  std::vector<std::pair<int, Coupling>> couplings;  // (variable, J_c^T J_l), top rows used
  Eigen::Vector3d damping;                          // D_l / radius of the last step
  Eigen::Matrix3d damped_inverse;                   // (V + D_l / radius)^-1 of the last step
};

struct Residual {
  const ceres::CostFunction* cost = nullptr;
  const ceres::LossFunction* loss = nullptr;
  std::vector<double*> parameters;
  // Per parameter block: its Block (nullptr when constant), its first column in the
  // residual's tangent Jacobian, and its variable index (-1 for constants and landmarks).
  std::vector<Block*> blocks;
  std::vector<int> column;
  std::vector<int> variable;
  int landmark = -1;  // index of its eliminated landmark
  int landmark_column = 0;
  int columns = 0;  // tangent columns of its Jacobian
  // [pose variable, eliminated landmark] with 2 or 4 rows: the reprojection factors, most
  // of a window's blocks, linearized with fixed sizes.
  bool pose_landmark = false;
};

// Ceres' Corrector: rescales the residual and Jacobian of a robustified block so that the
// Gauss-Newton model matches the loss to second order.
template <class Residuals, class Jacobian>
void ApplyLoss(const ceres::LossFunction& loss, Residuals& r, Jacobian& J, bool with_jacobian,
               double* cost) {
  const double squared_norm = r.squaredNorm();
  double rho[3];
  loss.Evaluate(squared_norm, rho);
  *cost += 0.5 * rho[0];
  if (!with_jacobian) return;
  const double sqrt_rho1 = std::sqrt(rho[1]);
  double residual_scaling = sqrt_rho1;
  double alpha_sq_norm = 0.0;
  if (squared_norm > 0.0 && rho[2] > 0.0) {
    const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * squared_norm * rho[2] / rho[1]);
    residual_scaling = sqrt_rho1 / (1.0 - alpha);
    alpha_sq_norm = alpha / squared_norm;
  }
  if (alpha_sq_norm == 0.0) {
    J *= sqrt_rho1;
  } else {
    const Eigen::Matrix<double, 1, Jacobian::ColsAtCompileTime> rT_J = r.transpose() * J;
    J = sqrt_rho1 * (J - alpha_sq_norm * r * rT_J);
  }
  r *= residual_scaling;
}

class WindowSystem {
 public:
  WindowSystem(ceres::Problem* problem, const std::vector<double*>& landmark_blocks);

  // Residuals, Jacobians and the normal equations at the current states; false when a
  // residual block fails or is not finite.
  bool Linearize(double* cost);
  // The cost at the current states; false as above.
  bool Cost(double* cost);
  // The Levenberg-Marquardt step for the regularizer diag(J^T J) / radius, and the decrease
  // of the linear model; false when the reduced system is not positive definite.
  bool SolveStep(double radius, Eigen::VectorXd* step, double* model_decrease);

  void ApplyStep(const Eigen::VectorXd& step);
  void SaveStates();
  void RestoreStates();
  double MaxAbsGradient() const;
  double StateNorm() const;

 private:
  // Evaluates into r_ and (with_jacobian) J_, robustified, and adds to the cost.
  bool Evaluate(const Residual& residual, bool with_jacobian, double* cost);
  void Accumulate(const Residual& residual);
  template <int kRows>
  bool LinearizePoseLandmark(const Residual& residual, double* cost);
  // Adds J_c^T J_l to the landmark's coupling with the variable.
  template <class Matrix>
  static void AddCoupling(int variable, const Matrix& JctJl, LandmarkSystem* landmark);

  std::vector<Block> variables_;
  std::vector<Block> landmarks_;
  std::vector<Residual> residuals_;
  int dense_size_ = 0;

  Eigen::MatrixXd H_;  // lower triangle of the variables' J^T J
  Eigen::VectorXd g_;  // variables' J^T r
  std::vector<LandmarkSystem> landmark_systems_;
  std::vector<double> saved_states_;

  // One residual block's evaluation, in buffers sized for the largest block.
  std::vector<double> r_buffer_, J_buffer_, JtJ_buffer_, ambient_buffer_;
  Eigen::Map<Eigen::VectorXd> r_{nullptr, 0};
  Eigen::Map<RowMajorMatrix> J_{nullptr, 0, 0};
  std::vector<double*> jacobian_pointers_;
  std::vector<Coupling> weighted_couplings_;
};

Block MakeBlock(ceres::Problem* problem, double* x) {
  Block block;
  block.x = x;
  block.ambient = problem->ParameterBlockSize(x);
  block.tangent = problem->ParameterBlockTangentSize(x);
  block.manifold = problem->GetManifold(x);
  if (block.manifold != nullptr) block.plus_jacobian.resize(block.ambient, block.tangent);
  return block;
}

// The landmark blocks that can be eliminated (see the header).
std::unordered_set<const double*> EliminatedBlocks(
    const ceres::Problem& problem, const std::vector<double*>& landmark_blocks,
    const std::vector<std::vector<double*>>& residual_parameters) {
  std::unordered_set<const double*> eliminated;
  for (double* x : landmark_blocks) {
    if (!problem.IsParameterBlockConstant(x) && problem.ParameterBlockTangentSize(x) == 3) {
      eliminated.insert(x);
    }
  }
  for (const std::vector<double*>& blocks : residual_parameters) {
    std::vector<double*> touched;
    bool wide_neighbour = false;
    for (double* x : blocks) {
      if (eliminated.count(x) > 0) {
        touched.push_back(x);
      } else if (!problem.IsParameterBlockConstant(x) &&
                 problem.ParameterBlockTangentSize(x) > kMaxCoupledTangent) {
        wide_neighbour = true;
      }
    }
    if (touched.size() > 1 || (!touched.empty() && wide_neighbour)) {
      for (double* x : touched) eliminated.erase(x);
    }
  }
  return eliminated;
}

WindowSystem::WindowSystem(ceres::Problem* problem, const std::vector<double*>& landmark_blocks) {
  std::vector<ceres::ResidualBlockId> ids;
  problem->GetResidualBlocks(&ids);
  std::vector<std::vector<double*>> parameters(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    problem->GetParameterBlocksForResidualBlock(ids[i], &parameters[i]);
  }
  const std::unordered_set<const double*> eliminated =
      EliminatedBlocks(*problem, landmark_blocks, parameters);

  // Blocks are indexed before any pointer to them is taken.
  std::unordered_map<const double*, int> variable_index;
  std::unordered_map<const double*, int> landmark_index;
  for (double* x : landmark_blocks) {
    if (eliminated.count(x) == 0 || landmark_index.count(x) > 0) continue;
    landmark_index[x] = static_cast<int>(landmarks_.size());
    landmarks_.push_back(MakeBlock(problem, x));
  }
  // In order of first use by the residual blocks (the problem's insertion order), since
  // Problem::GetParameterBlocks orders by address and equal runs must round equally. A
  // block without residual blocks has nothing to change.
  for (const std::vector<double*>& blocks : parameters) {
    for (double* x : blocks) {
      if (problem->IsParameterBlockConstant(x) || eliminated.count(x) > 0 ||
          variable_index.count(x) > 0) {
        continue;
      }
      variable_index[x] = static_cast<int>(variables_.size());
      variables_.push_back(MakeBlock(problem, x));
      variables_.back().offset = dense_size_;
      dense_size_ += variables_.back().tangent;
    }
  }
  for (size_t l = 0; l < landmarks_.size(); ++l) {
    landmarks_[l].offset = dense_size_ + 3 * static_cast<int>(l);
  }

  size_t max_rows = 0, max_columns = 0, max_ambient = 0;
  residuals_.resize(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    Residual& residual = residuals_[i];
    residual.cost = problem->GetCostFunctionForResidualBlock(ids[i]);
    residual.loss = problem->GetLossFunctionForResidualBlock(ids[i]);
    residual.parameters = std::move(parameters[i]);
    size_t ambient = 0;
    for (double* x : residual.parameters) {
      Block* block = nullptr;
      int variable = -1;
      if (auto it = variable_index.find(x); it != variable_index.end()) {
        variable = it->second;
        block = &variables_[static_cast<size_t>(variable)];
      } else if (auto it = landmark_index.find(x); it != landmark_index.end()) {
        residual.landmark = it->second;
        residual.landmark_column = residual.columns;
        block = &landmarks_[static_cast<size_t>(it->second)];
      }
      residual.blocks.push_back(block);
      residual.column.push_back(residual.columns);
      residual.variable.push_back(variable);
      if (block == nullptr) continue;
      residual.columns += block->tangent;
      ambient += static_cast<size_t>(block->ambient);
    }
    const auto rows = static_cast<size_t>(residual.cost->num_residuals());
    const Block* first = residual.blocks.front();
    residual.pose_landmark = residual.blocks.size() == 2 && residual.variable[0] >= 0 &&
                             residual.landmark >= 0 && residual.landmark_column == 6 &&
                             first->manifold != nullptr && first->ambient == factors::kPoseSize &&
                             first->tangent == factors::kPoseTangentSize &&
                             (rows == 2 || rows == 4);
    max_rows = std::max(max_rows, rows);
    max_columns = std::max(max_columns, static_cast<size_t>(residual.columns));
    max_ambient = std::max(max_ambient, rows * ambient);
  }
  r_buffer_.resize(max_rows);
  J_buffer_.resize(max_rows * max_columns);
  JtJ_buffer_.resize(max_columns * (max_columns + 1));
  ambient_buffer_.resize(max_ambient);
  landmark_systems_.resize(landmarks_.size());
}

bool WindowSystem::Evaluate(const Residual& residual, bool with_jacobian, double* cost) {
  const int rows = residual.cost->num_residuals();
  // Re-seating a Map is placement new (Eigen's documented way).
  new (&r_) Eigen::Map<Eigen::VectorXd>(r_buffer_.data(), rows);
  const size_t num_blocks = residual.parameters.size();
  jacobian_pointers_.assign(num_blocks, nullptr);
  if (with_jacobian) {
    double* next = ambient_buffer_.data();
    for (size_t j = 0; j < num_blocks; ++j) {
      if (residual.blocks[j] == nullptr) continue;
      jacobian_pointers_[j] = next;
      next += rows * residual.blocks[j]->ambient;
    }
  }
  if (!residual.cost->Evaluate(residual.parameters.data(), r_.data(),
                               with_jacobian ? jacobian_pointers_.data() : nullptr) ||
      !r_.allFinite()) {
    return false;
  }
  if (with_jacobian) {
    new (&J_) Eigen::Map<RowMajorMatrix>(J_buffer_.data(), rows, residual.columns);
    for (size_t j = 0; j < num_blocks; ++j) {
      const Block* block = residual.blocks[j];
      if (block == nullptr) continue;
      const Eigen::Map<const RowMajorMatrix> ambient(jacobian_pointers_[j], rows, block->ambient);
      auto tangent = J_.middleCols(residual.column[j], block->tangent);
      if (block->manifold != nullptr) {
        tangent.noalias() = ambient.lazyProduct(block->plus_jacobian);
      } else {
        tangent = ambient;
      }
    }
    if (!J_.allFinite()) return false;
  }
  if (residual.loss != nullptr) {
    ApplyLoss(*residual.loss, r_, J_, with_jacobian, cost);
  } else {
    *cost += 0.5 * r_.squaredNorm();
  }
  return true;
}

// Adds the evaluated block's J^T J and J^T r: variable pairs to the lower triangle of H,
// the landmark's own block and its couplings to its LandmarkSystem.
void WindowSystem::Accumulate(const Residual& residual) {
  const int n = residual.columns;
  Eigen::Map<Eigen::MatrixXd> JtJ(JtJ_buffer_.data(), n, n);
  Eigen::Map<Eigen::VectorXd> Jtr(JtJ_buffer_.data() + n * n, n);
  // Eigen's blocked product only pays off beyond the reprojection blocks' size.
  if (n <= kMaxLazyProductColumns) {
    JtJ.noalias() = J_.transpose().lazyProduct(J_);
  } else {
    JtJ.noalias() = J_.transpose() * J_;
  }
  Jtr.noalias() = J_.transpose() * r_;
  LandmarkSystem* landmark =
      residual.landmark >= 0 ? &landmark_systems_[static_cast<size_t>(residual.landmark)] : nullptr;
  const int l = residual.landmark_column;
  if (landmark != nullptr) {
    landmark->V += JtJ.block<3, 3>(l, l);
    landmark->g += Jtr.segment<3>(l);
  }
  for (size_t j = 0; j < residual.blocks.size(); ++j) {
    const int variable = residual.variable[j];
    if (variable < 0) continue;
    const Block& a = *residual.blocks[j];
    const int column_a = residual.column[j];
    g_.segment(a.offset, a.tangent) += Jtr.segment(column_a, a.tangent);
    for (size_t k = 0; k < residual.blocks.size(); ++k) {
      if (residual.variable[k] < 0 || residual.blocks[k]->offset > a.offset) continue;
      const Block& b = *residual.blocks[k];
      H_.block(a.offset, b.offset, a.tangent, b.tangent) +=
          JtJ.block(column_a, residual.column[k], a.tangent, b.tangent);
    }
    if (landmark != nullptr) AddCoupling(variable, JtJ.block(column_a, l, a.tangent, 3), landmark);
  }
}

template <class Matrix>
void WindowSystem::AddCoupling(int variable, const Matrix& JctJl, LandmarkSystem* landmark) {
  auto found = std::find_if(landmark->couplings.begin(), landmark->couplings.end(),
                            [&](const auto& coupling) { return coupling.first == variable; });
  if (found == landmark->couplings.end()) {
    landmark->couplings.emplace_back(variable, Coupling::Zero());
    found = std::prev(landmark->couplings.end());
  }
  found->second.topRows(JctJl.rows()) += JctJl;
}

template <int kRows>
bool WindowSystem::LinearizePoseLandmark(const Residual& residual, double* cost) {
  constexpr int kPose = factors::kPoseSize;
  constexpr int kTangent = factors::kPoseTangentSize;
  Eigen::Matrix<double, kRows, 1> r;
  Eigen::Matrix<double, kRows, kPose, Eigen::RowMajor> J_pose_ambient;
  Eigen::Matrix<double, kRows, kTangent + 3, Eigen::RowMajor> J;
  Eigen::Matrix<double, kRows, 3, Eigen::RowMajor> J_landmark;
  double* jacobians[2] = {J_pose_ambient.data(), J_landmark.data()};
  if (!residual.cost->Evaluate(residual.parameters.data(), r.data(), jacobians) || !r.allFinite()) {
    return false;
  }
  const Block& pose = *residual.blocks[0];
  J.template leftCols<kTangent>().noalias() =
      J_pose_ambient * Eigen::Map<const Eigen::Matrix<double, kPose, kTangent, Eigen::RowMajor>>(
                           pose.plus_jacobian.data());
  J.template rightCols<3>() = J_landmark;
  if (!J.allFinite()) return false;
  if (residual.loss != nullptr) {
    ApplyLoss(*residual.loss, r, J, true, cost);
  } else {
    *cost += 0.5 * r.squaredNorm();
  }
  // lazyProduct: for 9x4 times 4x9 Eigen would otherwise pick its blocked GEMM, which
  // was a fifth of a window update.
  const Eigen::Matrix<double, kTangent + 3, kTangent + 3> JtJ = J.transpose().lazyProduct(J);
  const Eigen::Matrix<double, kTangent + 3, 1> Jtr = J.transpose() * r;
  H_.block<kTangent, kTangent>(pose.offset, pose.offset) +=
      JtJ.template topLeftCorner<kTangent, kTangent>();
  g_.segment<kTangent>(pose.offset) += Jtr.template head<kTangent>();
  LandmarkSystem& landmark = landmark_systems_[static_cast<size_t>(residual.landmark)];
  landmark.V += JtJ.template bottomRightCorner<3, 3>();
  landmark.g += Jtr.template tail<3>();
  AddCoupling(residual.variable[0], JtJ.template topRightCorner<kTangent, 3>(), &landmark);
  return true;
}

bool WindowSystem::Linearize(double* cost) {
  for (std::vector<Block>* blocks : {&variables_, &landmarks_}) {
    for (Block& block : *blocks) {
      if (block.manifold != nullptr &&
          !block.manifold->PlusJacobian(block.x, block.plus_jacobian.data())) {
        return false;
      }
    }
  }
  H_.setZero(dense_size_, dense_size_);
  g_.setZero(dense_size_);
  for (LandmarkSystem& landmark : landmark_systems_) {
    landmark.V.setZero();
    landmark.g.setZero();
    landmark.couplings.clear();
  }
  *cost = 0.0;
  for (const Residual& residual : residuals_) {
    bool ok = false;
    if (residual.pose_landmark && residual.cost->num_residuals() == 4) {
      ok = LinearizePoseLandmark<4>(residual, cost);
    } else if (residual.pose_landmark) {
      ok = LinearizePoseLandmark<2>(residual, cost);
    } else {
      ok = Evaluate(residual, true, cost);
      if (ok) Accumulate(residual);
    }
    if (!ok) return false;
  }
  return std::isfinite(*cost);
}

bool WindowSystem::Cost(double* cost) {
  *cost = 0.0;
  for (const Residual& residual : residuals_) {
    if (!Evaluate(residual, false, cost)) return false;
  }
  return std::isfinite(*cost);
}

// Levenberg-Marquardt's regularizer D / radius: D the diagonal of J^T J, clamped as Ceres does.
template <class Diagonal>
Eigen::Matrix<double, Diagonal::RowsAtCompileTime, 1> Damping(const Diagonal& diagonal,
                                                              double radius) {
  return diagonal.cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal) / radius;
}

bool WindowSystem::SolveStep(double radius, Eigen::VectorXd* step, double* model_decrease) {
  const Eigen::VectorXd dense_diagonal = Damping(H_.diagonal(), radius);
  Eigen::MatrixXd S = H_;
  S.diagonal() += dense_diagonal;
  Eigen::VectorXd rhs = -g_;
  for (LandmarkSystem& landmark : landmark_systems_) {
    landmark.damping = Damping(landmark.V.diagonal(), radius);
    Eigen::Matrix3d damped = landmark.V;
    damped.diagonal() += landmark.damping;
    landmark.damped_inverse = damped.inverse();
    weighted_couplings_.resize(landmark.couplings.size());
    for (size_t i = 0; i < landmark.couplings.size(); ++i) {
      const auto& [variable, W] = landmark.couplings[i];
      const Block& a = variables_[static_cast<size_t>(variable)];
      weighted_couplings_[i].noalias() = W * landmark.damped_inverse;
      rhs.segment(a.offset, a.tangent) += weighted_couplings_[i].topRows(a.tangent) * landmark.g;
      for (size_t k = 0; k < landmark.couplings.size(); ++k) {
        const Block& b = variables_[static_cast<size_t>(landmark.couplings[k].first)];
        if (b.offset > a.offset) continue;
        const Eigen::Matrix<double, kMaxCoupledTangent, kMaxCoupledTangent> block =
            weighted_couplings_[i] * landmark.couplings[k].second.transpose();
        if (a.tangent == kMaxCoupledTangent && b.tangent == kMaxCoupledTangent) {
          S.block<kMaxCoupledTangent, kMaxCoupledTangent>(a.offset, b.offset) -= block;
        } else {
          S.block(a.offset, b.offset, a.tangent, b.tangent) -=
              block.topLeftCorner(a.tangent, b.tangent);
        }
      }
    }
  }
  const Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> cholesky(S);
  if (cholesky.info() != Eigen::Success) return false;
  step->resize(dense_size_ + 3 * static_cast<Eigen::Index>(landmarks_.size()));
  step->head(dense_size_) = cholesky.solve(rhs);
  if (!step->head(dense_size_).allFinite()) return false;

  // Model decrease -(g^T d + d^T J^T J d / 2) = -(g^T d - lambda d^T D d) / 2, using
  // (J^T J + lambda D) d = -g.
  double g_step = g_.dot(step->head(dense_size_));
  double damping =
      step->head(dense_size_).dot(dense_diagonal.cwiseProduct(step->head(dense_size_)));
  for (size_t l = 0; l < landmarks_.size(); ++l) {
    const LandmarkSystem& landmark = landmark_systems_[l];
    Eigen::Vector3d b = landmark.g;
    for (const auto& [variable, W] : landmark.couplings) {
      const Block& a = variables_[static_cast<size_t>(variable)];
      b += W.topRows(a.tangent).transpose() * step->segment(a.offset, a.tangent);
    }
    const Eigen::Vector3d d = -landmark.damped_inverse * b;
    step->segment<3>(landmarks_[l].offset) = d;
    g_step += landmark.g.dot(d);
    damping += d.dot(landmark.damping.cwiseProduct(d));
  }
  *model_decrease = -0.5 * (g_step - damping);
  return std::isfinite(*model_decrease);
}

void WindowSystem::ApplyStep(const Eigen::VectorXd& step) {
  std::vector<double> moved;
  for (std::vector<Block>* blocks : {&variables_, &landmarks_}) {
    for (Block& block : *blocks) {
      const double* delta = step.data() + block.offset;
      if (block.manifold == nullptr) {
        for (int i = 0; i < block.ambient; ++i) block.x[i] += delta[i];
        continue;
      }
      moved.resize(static_cast<size_t>(block.ambient));
      block.manifold->Plus(block.x, delta, moved.data());
      std::copy(moved.begin(), moved.end(), block.x);
    }
  }
}

void WindowSystem::SaveStates() {
  saved_states_.clear();
  for (const std::vector<Block>* blocks : {&variables_, &landmarks_}) {
    for (const Block& block : *blocks) {
      saved_states_.insert(saved_states_.end(), block.x, block.x + block.ambient);
    }
  }
}

void WindowSystem::RestoreStates() {
  const double* saved = saved_states_.data();
  for (std::vector<Block>* blocks : {&variables_, &landmarks_}) {
    for (Block& block : *blocks) {
      std::copy(saved, saved + block.ambient, block.x);
      saved += block.ambient;
    }
  }
}

double WindowSystem::MaxAbsGradient() const {
  double max = g_.size() > 0 ? g_.cwiseAbs().maxCoeff() : 0.0;
  for (const LandmarkSystem& landmark : landmark_systems_) {
    max = std::max(max, landmark.g.cwiseAbs().maxCoeff());
  }
  return max;
}

double WindowSystem::StateNorm() const {
  double squared = 0.0;
  for (const std::vector<Block>* blocks : {&variables_, &landmarks_}) {
    for (const Block& block : *blocks) {
      for (int i = 0; i < block.ambient; ++i) squared += block.x[i] * block.x[i];
    }
  }
  return std::sqrt(squared);
}

std::string OneLineReport(const SolveSummary& summary, int steps_taken) {
  std::ostringstream out;
  out << "window solver: " << summary.iterations << " iterations (" << steps_taken
      << " steps taken), cost " << summary.initial_cost << " -> " << summary.final_cost << ": "
      << summary.message;
  return out.str();
}

}  // namespace

SolveSummary SolveWindow(ceres::Problem* problem, const std::vector<double*>& landmark_blocks,
                         const WindowSolverOptions& options) {
  SolveSummary summary;
  WindowSystem system(problem, landmark_blocks);
  auto start = std::chrono::steady_clock::now();
  double cost = 0.0;
  const bool linearized = system.Linearize(&cost);
  summary.jacobian_s += SecondsSince(start);
  summary.initial_cost = summary.final_cost = cost;
  if (!linearized) {
    summary.message = "residual or Jacobian evaluation failed at the initial states";
    summary.report = OneLineReport(summary, 0);
    return summary;
  }
  summary.usable = true;
  double radius = options.initial_radius;
  double decrease_factor = 2.0;
  int steps_taken = 0;
  Eigen::VectorXd step;
  summary.message = "maximum number of iterations reached";
  while (summary.iterations < options.max_iterations) {
    if (system.MaxAbsGradient() <= kGradientTolerance) {
      summary.message = "gradient tolerance reached";
      break;
    }
    if (radius < kMinRadius) {
      summary.message = "minimum trust region radius reached";
      break;
    }
    ++summary.iterations;
    start = std::chrono::steady_clock::now();
    double model_decrease = 0.0;
    const bool solved = system.SolveStep(radius, &step, &model_decrease);
    summary.linear_solver_s += SecondsSince(start);
    bool taken = false;
    if (solved && model_decrease > 0.0) {
      if (step.norm() <= kParameterTolerance * (system.StateNorm() + kParameterTolerance)) {
        summary.message = "parameter tolerance reached";
        break;
      }
      system.SaveStates();
      system.ApplyStep(step);
      start = std::chrono::steady_clock::now();
      double candidate_cost = 0.0;
      const bool evaluated = system.Cost(&candidate_cost);
      summary.residual_s += SecondsSince(start);
      if (evaluated && std::abs(cost - candidate_cost) <= options.function_tolerance * cost) {
        system.RestoreStates();
        summary.message = "function tolerance reached";
        break;
      }
      const double relative_decrease = (cost - candidate_cost) / model_decrease;
      taken = evaluated && relative_decrease > kMinRelativeDecrease;
      if (taken) {
        cost = candidate_cost;
        radius = std::min(
            kMaxRadius,
            radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * relative_decrease - 1.0, 3)));
        decrease_factor = 2.0;
        ++steps_taken;
        start = std::chrono::steady_clock::now();
        double relinearized_cost = 0.0;
        const bool relinearized = system.Linearize(&relinearized_cost);
        summary.jacobian_s += SecondsSince(start);
        if (!relinearized) {
          summary.usable = false;
          summary.message = "Jacobian evaluation failed after a step";
          break;
        }
      } else {
        system.RestoreStates();
      }
    }
    if (!taken) {
      radius /= decrease_factor;
      decrease_factor *= 2.0;
    }
  }
  summary.final_cost = cost;
  summary.report = OneLineReport(summary, steps_taken);
  return summary;
}

}  // namespace perch::backend
