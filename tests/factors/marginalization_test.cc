#include "factors/marginalization.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/gradient_checker.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "core/lie.h"
#include "factors/pose_manifold.h"
#include "factors/relative_pose_factor.h"
#include "tests/support/factor_checks.h"

namespace perch::factors {
namespace {

using test::CheckerOptions;
using test::RandomPose;
using test::RandomVector;

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

Eigen::MatrixXd RandomMatrix(int rows, int cols, std::mt19937* rng) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::MatrixXd matrix(rows, cols);
  for (Eigen::Index i = 0; i < matrix.size(); ++i) matrix(i) = uniform(*rng);
  return matrix;
}

// (p0 + dp, Exp(dtheta) q0): the pose tangent step from x0.
std::array<double, kPoseSize> PosePlus(const std::array<double, kPoseSize>& x0,
                                       const core::Vector6d& delta) {
  const core::SE3d T0 = PoseFromArray(x0.data());
  return PoseToArray(core::SE3d(core::ExpSO3(core::Vector6d(delta).tail<3>()) * T0.quaternion(),
                                T0.translation() + delta.head<3>()));
}

// r = sum_i A_i x_i - c over Euclidean blocks.
class LinearCost final : public ceres::CostFunction {
 public:
  LinearCost(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd c) : A_(std::move(A)), c_(c) {
    set_num_residuals(static_cast<int>(c_.size()));
    for (const Eigen::MatrixXd& A_i : A_) {
      mutable_parameter_block_sizes()->push_back(static_cast<int>(A_i.cols()));
    }
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, c_.size());
    r = -c_;
    for (size_t i = 0; i < A_.size(); ++i) {
      r += A_[i] * Eigen::Map<const Eigen::VectorXd>(parameters[i], A_[i].cols());
      if (jacobians != nullptr && jacobians[i] != nullptr) {
        Eigen::Map<RowMajorMatrix>(jacobians[i], A_[i].rows(), A_[i].cols()) = A_[i];
      }
    }
    return true;
  }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd c_;
};

// A small linear least-squares problem over Euclidean blocks, kept as dense matrices too.
struct LinearProblem {
  struct Residual {
    std::vector<int> blocks;
    std::vector<Eigen::MatrixXd> A;
    Eigen::VectorXd c;
  };
  std::vector<Eigen::VectorXd> values;
  std::vector<int> offsets;
  int size = 0;
  std::vector<Residual> residuals;

  LinearProblem(const std::vector<int>& block_sizes, std::mt19937* rng) {
    for (const int block_size : block_sizes) {
      values.push_back(RandomMatrix(block_size, 1, rng));
      offsets.push_back(size);
      size += block_size;
    }
  }
  void AddResidual(const std::vector<int>& blocks, int rows, std::mt19937* rng) {
    Residual residual{blocks, {}, RandomMatrix(rows, 1, rng)};
    for (const int block : blocks) {
      residual.A.push_back(RandomMatrix(rows, static_cast<int>(values[block].size()), rng));
    }
    residuals.push_back(residual);
  }
  void AddTo(const Residual& residual, ceres::Problem* problem) {
    std::vector<double*> blocks;
    for (const int block : residual.blocks) blocks.push_back(values[block].data());
    problem->AddResidualBlock(new LinearCost(residual.A, residual.c), nullptr, blocks);
  }
  // H and b (gradient) of 0.5 sum |r|^2 over the residuals accepted by `use`, at `values`.
  template <class Use>
  void Linearize(Use use, Eigen::MatrixXd* H, Eigen::VectorXd* b) const {
    *H = Eigen::MatrixXd::Zero(size, size);
    *b = Eigen::VectorXd::Zero(size);
    for (const Residual& residual : residuals) {
      if (!use(residual)) continue;
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(residual.c.size(), size);
      Eigen::VectorXd r = -residual.c;
      for (size_t i = 0; i < residual.blocks.size(); ++i) {
        const int block = residual.blocks[i];
        A.middleCols(offsets[block], values[block].size()) = residual.A[i];
        r += residual.A[i] * values[block];
      }
      *H += A.transpose() * A;
      *b += A.transpose() * r;
    }
  }
};

// The prior matches an independent dense Schur complement of the residuals `attached`
// selects, with the first m coordinates marginalized and the kept blocks contiguous after.
template <class Attached>
void ExpectExactMarginal(const LinearProblem& linear, Attached attached, int m,
                         const MarginalizationPrior& prior) {
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  linear.Linearize(attached, &H, &b);
  const int k = linear.size - m;
  const Eigen::LDLT<Eigen::MatrixXd> H_mm(H.topLeftCorner(m, m));
  const Eigen::MatrixXd H_star =
      H.bottomRightCorner(k, k) - H.bottomLeftCorner(k, m) * H_mm.solve(H.topRightCorner(m, k));
  const Eigen::VectorXd b_star = b.tail(k) - H.bottomLeftCorner(k, m) * H_mm.solve(b.head(m));
  EXPECT_EQ(prior.num_residuals(), k);
  EXPECT_TRUE(prior.Information().isApprox(H_star, 1e-10));
  EXPECT_TRUE(prior.Gradient().isApprox(b_star, 1e-10));
}

// Blocks 0 and 1 are marginalized, 2-4 kept.
TEST(MarginalizationTest, LinearGaussianPriorIsTheExactMarginal) {
  std::mt19937 rng(1);
  LinearProblem linear({2, 3, 3, 2, 1}, &rng);
  linear.AddResidual({0}, 2, &rng);
  linear.AddResidual({0, 2}, 3, &rng);
  linear.AddResidual({0, 1}, 4, &rng);
  linear.AddResidual({1, 3}, 3, &rng);
  linear.AddResidual({1, 4}, 2, &rng);
  linear.AddResidual({2, 3, 4}, 4, &rng);
  linear.AddResidual({4}, 1, &rng);
  linear.AddResidual({2}, 3, &rng);
  const auto attached = [](const LinearProblem::Residual& residual) {
    for (const int block : residual.blocks) {
      if (block <= 1) return true;
    }
    return false;
  };

  ceres::Problem problem;
  for (const LinearProblem::Residual& residual : linear.residuals) linear.AddTo(residual, &problem);
  MarginalizationResult result =
      Marginalize(problem, {linear.values[0].data(), linear.values[1].data()});
  ASSERT_NE(result.prior, nullptr);
  EXPECT_EQ(result.marginalized_residuals.size(), 5u);
  EXPECT_EQ(result.num_failed_residuals, 0);
  ASSERT_EQ(result.kept_blocks,
            (std::vector<double*>{linear.values[2].data(), linear.values[3].data(),
                                  linear.values[4].data()}));

  const int m = 5;
  const int k = linear.size - m;
  ExpectExactMarginal(linear, attached, m, *result.prior);

  // The kept part of the full solution solves the reduced problem: prior + other residuals.
  Eigen::MatrixXd H_full;
  Eigen::VectorXd b_full;
  linear.Linearize([](const LinearProblem::Residual&) { return true; }, &H_full, &b_full);
  Eigen::VectorXd x(linear.size);
  for (size_t i = 0; i < linear.values.size(); ++i) {
    x.segment(linear.offsets[i], linear.values[i].size()) = linear.values[i];
  }
  const Eigen::VectorXd x_full = x - H_full.ldlt().solve(b_full);

  ceres::Problem reduced;
  reduced.AddResidualBlock(result.prior.release(), nullptr, result.kept_blocks);
  for (const LinearProblem::Residual& residual : linear.residuals) {
    if (!attached(residual)) linear.AddTo(residual, &reduced);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &reduced, &summary);
  Eigen::VectorXd x_reduced(k);
  x_reduced << linear.values[2], linear.values[3], linear.values[4];
  EXPECT_TRUE(x_reduced.isApprox(x_full.tail(k), 1e-9)) << x_reduced.transpose() << "\n"
                                                        << x_full.tail(k).transpose();
}

// A window's shape: a marginalized pose (block 0) with three landmarks (1-3) that meet
// only poses, kept poses 4 and 5. The landmarks are eliminated one by one and the pose
// after them; the prior must equal the joint marginal.
TEST(MarginalizationTest, LandmarksEliminatedFirstGiveTheExactMarginal) {
  std::mt19937 rng(7);
  LinearProblem linear({6, 3, 3, 3, 6, 6}, &rng);
  for (const int landmark : {1, 2, 3}) {
    linear.AddResidual({0, landmark}, 4, &rng);
    linear.AddResidual({landmark, landmark == 2 ? 5 : 4}, 4, &rng);
  }
  linear.AddResidual({3, 5}, 2, &rng);
  linear.AddResidual({0, 4}, 6, &rng);
  linear.AddResidual({4, 5}, 6, &rng);
  const auto attached = [](const LinearProblem::Residual& residual) {
    return std::any_of(residual.blocks.begin(), residual.blocks.end(),
                       [](int block) { return block <= 3; });
  };
  ceres::Problem problem;
  for (const LinearProblem::Residual& residual : linear.residuals) linear.AddTo(residual, &problem);
  const MarginalizationResult result =
      Marginalize(problem, {linear.values[0].data(), linear.values[1].data(),
                            linear.values[2].data(), linear.values[3].data()});
  ASSERT_NE(result.prior, nullptr);
  EXPECT_EQ(result.marginalized_residuals.size(), 8u);
  ExpectExactMarginal(linear, attached, 15, *result.prior);
}

// r_a = m (plain), r_b = k - m - 10 under Huber(1): far in the linear part, where Ceres'
// corrector scales the residual and Jacobian by sqrt(rho') (rho'' < 0 gets no correction).
TEST(MarginalizationTest, AppliesTheLossFunctionOfEachResidual) {
  double m = 0.3;
  double k = 0.5;
  ceres::Problem problem;
  problem.AddResidualBlock(new LinearCost({Eigen::MatrixXd::Ones(1, 1)}, Eigen::VectorXd::Zero(1)),
                           nullptr, &m);
  problem.AddResidualBlock(
      new LinearCost({-Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1)},
                     Eigen::VectorXd::Constant(1, 10.0)),
      new ceres::HuberLoss(1.0), &m, &k);
  const MarginalizationResult result = Marginalize(problem, {&m});
  ASSERT_NE(result.prior, nullptr);

  const double r_b = k - m - 10.0;
  const double w = 1.0 / std::abs(r_b);  // rho'(s) = 1 / sqrt(s) for Huber(1), s > 1
  const double H_star = w - w * w / (1.0 + w);
  const double b_star = w * r_b + w * (m - w * r_b) / (1.0 + w);
  EXPECT_NEAR(result.prior->Information()(0, 0), H_star, 1e-12);
  EXPECT_NEAR(result.prior->Gradient()(0), b_star, 1e-12);
}

// r = [S * PoseMinus(pose, pose_ref); m - m_ref]: at pose = pose_ref its Jacobian in the pose
// tangent is [S 0; 0 I], so the prior after marginalizing m must be S^T S in metres and
// radians (a solver half-angle tangent would scale the rotation block by 4).
struct PoseAndPointCost {
  template <typename T>
  bool operator()(const T* pose, const T* m, T* residual) const {
    T reference[kPoseSize];
    for (int i = 0; i < kPoseSize; ++i) reference[i] = T(pose_reference[i]);
    const Eigen::Matrix<T, 6, 1> delta = PoseMinus(pose, reference);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> pose_residual(residual);
    pose_residual = S.cast<T>() * delta;
    for (int i = 0; i < 3; ++i) residual[6 + i] = m[i] - T(m_reference(i));
    return true;
  }
  std::array<double, kPoseSize> pose_reference;
  Eigen::Vector3d m_reference;
  core::Matrix6d S;
};

TEST(MarginalizationTest, PoseBlocksUseThePoseTangent) {
  std::mt19937 rng(3);
  std::array<double, kPoseSize> pose = PoseToArray(RandomPose(&rng));
  Eigen::Vector3d m = RandomVector(1.0, &rng);
  const core::Matrix6d S = RandomMatrix(6, 6, &rng) + 3.0 * core::Matrix6d::Identity();

  ceres::Problem problem;
  problem.AddParameterBlock(pose.data(), kPoseSize, MakePoseManifold().release());
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PoseAndPointCost, 9, kPoseSize, 3>(
                               new PoseAndPointCost{pose, m + Eigen::Vector3d(0.1, 0.2, 0.3), S}),
                           nullptr, pose.data(), m.data());
  const MarginalizationResult result = Marginalize(problem, {m.data()});
  ASSERT_NE(result.prior, nullptr);
  ASSERT_EQ(result.kept_blocks, std::vector<double*>{pose.data()});
  ASSERT_EQ(result.prior->kept().size(), 1u);
  EXPECT_EQ(result.prior->kept()[0].kind, BlockKind::kPose);
  EXPECT_EQ(result.prior->kept()[0].x0, Eigen::Map<const Eigen::VectorXd>(pose.data(), kPoseSize));
  EXPECT_TRUE(result.prior->Information().isApprox(S.transpose() * S, 1e-10))
      << result.prior->Information() << "\n\n"
      << S.transpose() * S;
  EXPECT_LT(result.prior->Gradient().norm(), 1e-12);
}

// The prior is linear in the pose tangent around its fixed x0, however far x moves.
TEST(MarginalizationTest, PriorIsLinearInTheTangentAndItsJacobiansMatchNumeric) {
  std::mt19937 rng(4);
  const PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, nullptr};
  for (int trial = 0; trial < 12; ++trial) {
    const std::array<double, kPoseSize> pose0 = PoseToArray(RandomPose(&rng));
    const Eigen::Vector3d y0 = RandomVector(2.0, &rng);
    std::vector<LinearizationPoint> kept(2);
    kept[0].kind = BlockKind::kPose;
    kept[0].x0 = Eigen::Map<const Eigen::VectorXd>(pose0.data(), kPoseSize);
    kept[1].x0 = y0;
    const Eigen::MatrixXd J = RandomMatrix(7, 9, &rng);
    const Eigen::VectorXd r0 = RandomMatrix(7, 1, &rng);
    const MarginalizationPrior prior(kept, J, r0);

    Eigen::VectorXd delta = RandomMatrix(9, 1, &rng);
    delta.segment<3>(3) *= 0.8;  // up to ~80 degrees
    const std::array<double, kPoseSize> pose = PosePlus(pose0, delta.head<6>());
    const Eigen::Vector3d y = y0 + delta.tail<3>();
    const double* parameters[] = {pose.data(), y.data()};
    Eigen::VectorXd residual(7);
    ASSERT_TRUE(prior.Evaluate(parameters, residual.data(), nullptr));
    EXPECT_TRUE(residual.isApprox(J * delta + r0, 1e-12));

    const ceres::GradientChecker checker(&prior, &manifolds, CheckerOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(parameters, 1e-7, &results)) << results.error_log;
  }
}

// Relative-pose factors do not observe the global frame: the full problem has a 6-dim null
// space (global translation and rotation), and marginalizing a pose must not make any of it
// observable.
TEST(MarginalizationTest, PoseGraphPriorKeepsTheGaugeDirectionsUnobserved) {
  std::mt19937 rng(5);
  constexpr int kNumPoses = 4;
  std::vector<core::SE3d> truth;
  std::vector<std::array<double, kPoseSize>> poses;
  ceres::Problem problem;
  for (int i = 0; i < kNumPoses; ++i) {
    truth.push_back(RandomPose(&rng));
    poses.push_back(PoseToArray(truth.back()));
  }
  for (auto& pose : poses) {
    problem.AddParameterBlock(pose.data(), kPoseSize, MakePoseManifold().release());
  }
  const std::vector<std::pair<int, int>> edges = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 2}};
  for (const auto& [i, j] : edges) {
    core::Vector6d noise;
    noise << RandomVector(0.05, &rng), RandomVector(0.02, &rng);
    const core::SE3d T_i_j =
        truth[i].inverse() * truth[j] *
        core::SE3d(core::ExpSO3(core::Vector6d(noise).tail<3>()), noise.head<3>());
    const Eigen::MatrixXd A = RandomMatrix(6, 6, &rng);
    const core::Matrix6d information = 50.0 * (A.transpose() * A + core::Matrix6d::Identity());
    problem.AddResidualBlock(RelativePoseFactor::Create(T_i_j, information), nullptr,
                             poses[i].data(), poses[j].data());
  }

  // Null space of the full Gauss-Newton Hessian in the solver tangent, at the current values.
  constexpr int n = kNumPoses * kPoseTangentSize;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  for (size_t e = 0; e < ids.size(); ++e) {
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> J_i;
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> J_j;
    double* jacobians[] = {J_i.data(), J_j.data()};
    core::Vector6d residual;
    ASSERT_TRUE(problem.EvaluateResidualBlock(ids[e], false, nullptr, residual.data(), jacobians));
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, n);
    J.middleCols<6>(6 * edges[e].first) = J_i;
    J.middleCols<6>(6 * edges[e].second) = J_j;
    H += J.transpose() * J;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(H);
  const Eigen::VectorXd& values = eigen.eigenvalues();
  ASSERT_LT(values(5), 1e-10 * values(n - 1));
  ASSERT_GT(values(6), 1e-4 * values(n - 1));
  const Eigen::MatrixXd null_space = eigen.eigenvectors().leftCols(6);

  MarginalizationResult result = Marginalize(problem, {poses[0].data()});
  ASSERT_NE(result.prior, nullptr);
  ASSERT_EQ(result.kept_blocks.size(), 3u);
  // 3 factors x 6 rows on 4 poses, minus the pose marginalized, minus the 6 gauge directions.
  EXPECT_EQ(result.prior->num_residuals(), 12);

  // The prior's solver-tangent Jacobian at the linearization point, through Ceres.
  std::vector<double*> kept = result.kept_blocks;
  const ceres::ResidualBlockId prior_id =
      problem.AddResidualBlock(result.prior.release(), nullptr, kept);
  std::vector<Eigen::Matrix<double, 12, 6, Eigen::RowMajor>> J_kept(kept.size());
  std::vector<double*> jacobians;
  for (auto& J : J_kept) jacobians.push_back(J.data());
  Eigen::VectorXd residual(12);
  ASSERT_TRUE(
      problem.EvaluateResidualBlock(prior_id, false, nullptr, residual.data(), jacobians.data()));
  Eigen::MatrixXd J_prior(12, 6 * kept.size());
  Eigen::MatrixXd null_kept(6 * kept.size(), 6);
  for (size_t k = 0; k < kept.size(); ++k) {
    int pose_index = 0;
    while (poses[pose_index].data() != kept[k]) ++pose_index;
    J_prior.middleCols<6>(6 * k) = J_kept[k];
    null_kept.middleRows<6>(6 * k) = null_space.middleRows<6>(6 * pose_index);
  }
  EXPECT_LT((J_prior * null_kept).norm(), 1e-8 * J_prior.norm());
  // ... while it does constrain the other 12 directions.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> prior_eigen(J_prior * J_prior.transpose());
  EXPECT_GT(prior_eigen.eigenvalues()(0), 1e-4 * prior_eigen.eigenvalues()(11));
}

TEST(MarginalizationTest, NothingLeftGivesNoPrior) {
  double m = 1.0;
  ceres::Problem problem;
  problem.AddResidualBlock(new LinearCost({Eigen::MatrixXd::Ones(1, 1)}, Eigen::VectorXd::Zero(1)),
                           nullptr, &m);
  const MarginalizationResult result = Marginalize(problem, {&m});
  EXPECT_EQ(result.prior, nullptr);
  EXPECT_TRUE(result.kept_blocks.empty());
  EXPECT_EQ(result.marginalized_residuals.size(), 1u);
}

}  // namespace
}  // namespace perch::factors
