#include "core/lie.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <utility>
#include <vector>

#include "core/error.h"

namespace perch::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d RandomUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

// Rotation vectors with angles spread over [0, max_angle].
std::vector<Eigen::Vector3d> RandomRotationVectors(std::mt19937& rng, int count, double max_angle) {
  std::uniform_real_distribution<double> angle(0.0, max_angle);
  std::vector<Eigen::Vector3d> phis;
  for (int i = 0; i < count; ++i) phis.push_back(angle(rng) * RandomUnitVector(rng));
  return phis;
}

// Random rotation vectors plus small angles on both sides of the series threshold.
std::vector<Eigen::Vector3d> JacobianTestPoints(std::mt19937& rng) {
  std::vector<Eigen::Vector3d> phis = RandomRotationVectors(rng, 10, 3.0);
  for (double angle : {0.0, 1e-9, 1e-5, 5e-3, 2e-2}) phis.push_back(angle * RandomUnitVector(rng));
  return phis;
}

Vector6d RandomTwist(std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Vector6d xi;
  xi << 2.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)),
      RandomRotationVectors(rng, 1, max_angle)[0];
  return xi;
}

Eigen::Quaterniond AxisAngle(double angle, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

// Independent reference for ExpSE3: the power series of the 4x4 twist matrix.
Eigen::Matrix4d MatrixExponential(const Vector6d& xi) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
  X.topLeftCorner<3, 3>() = Hat(xi.tail<3>());
  X.topRightCorner<3, 1>() = xi.head<3>();
  Eigen::Matrix4d term = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d sum = term;
  for (int k = 1; k < 60; ++k) {
    term = term * X / k;
    sum += term;
  }
  return sum;
}

// Central differences of a map from R^n to R^m around zero.
template <int M, int N>
Eigen::Matrix<double, M, N> NumericJacobian(
    const std::function<Eigen::Matrix<double, M, 1>(const Eigen::Matrix<double, N, 1>&)>& f) {
  constexpr double kStep = 1e-6;
  Eigen::Matrix<double, M, N> J;
  for (int i = 0; i < N; ++i) {
    const Eigen::Matrix<double, N, 1> step = kStep * Eigen::Matrix<double, N, 1>::Unit(i);
    J.col(i) = (f(step) - f(-step)) / (2.0 * kStep);
  }
  return J;
}

void ExpectSameRotation(const Eigen::Quaterniond& expected, const Eigen::Quaterniond& actual,
                        double tolerance) {
  EXPECT_LT(AngleBetween(expected, actual), tolerance)
      << "expected " << expected.coeffs().transpose() << ", got " << actual.coeffs().transpose();
}

TEST(LieTest, HatIsCrossProductAndVeeInvertsIt) {
  std::mt19937 rng(1);
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d w = 3.0 * RandomUnitVector(rng);
    const Eigen::Vector3d v = RandomUnitVector(rng);
    const Eigen::Matrix3d W = Hat(w);
    EXPECT_TRUE((W * v).isApprox(w.cross(v), 1e-15));
    EXPECT_TRUE((W + W.transpose()).isZero(0.0));
    EXPECT_EQ(Vee(W), w);
  }
}

TEST(LieTest, ExpSO3MatchesAngleAxis) {
  std::mt19937 rng(2);
  for (const Eigen::Vector3d& phi : RandomRotationVectors(rng, 20, kPi)) {
    const Eigen::AngleAxisd reference(phi.norm(), phi.normalized());
    EXPECT_TRUE(ExpSO3(phi).coeffs().isApprox(Eigen::Quaterniond(reference).coeffs(), 1e-14));
    EXPECT_TRUE(ExpSO3Matrix(phi).isApprox(reference.toRotationMatrix(), 1e-14));
    EXPECT_NEAR(ExpSO3(phi).norm(), 1.0, 1e-15);
  }
}

TEST(LieTest, LogOfExpRoundTripsAtRandomPoints) {
  std::mt19937 rng(3);
  for (const Eigen::Vector3d& phi : RandomRotationVectors(rng, 50, kPi)) {
    EXPECT_LT((LogSO3(ExpSO3(phi)) - phi).norm(), 1e-13) << phi.transpose();
    EXPECT_LT((LogSO3(ExpSO3Matrix(phi)) - phi).norm(), 1e-13) << phi.transpose();
  }
}

TEST(LieTest, ExpOfLogRoundTripsOnBothQuaternionHemispheres) {
  std::mt19937 rng(4);
  std::normal_distribution<double> normal(0.0, 1.0);
  int negative_w = 0;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
    negative_w += q.w() < 0.0 ? 1 : 0;
    const Eigen::Vector3d phi = LogSO3(q);
    EXPECT_LE(phi.norm(), kPi);
    // ExpSO3 returns w >= 0, so it reproduces q or -q (the same rotation).
    const double sign = q.w() < 0.0 ? -1.0 : 1.0;
    EXPECT_TRUE(ExpSO3(phi).coeffs().isApprox(sign * q.coeffs(), 1e-14));
    EXPECT_TRUE(ExpSO3Matrix(LogSO3(q.toRotationMatrix())).isApprox(q.toRotationMatrix(), 1e-14));
  }
  EXPECT_GT(negative_w, 10);  // both hemispheres were exercised
}

TEST(LieTest, RoundTripsKeepRelativePrecisionAtTinyAngles) {
  std::mt19937 rng(5);
  for (double angle : {1e-10, 3e-9, 1e-8, 1e-7, 1e-6}) {
    const Eigen::Vector3d phi = angle * RandomUnitVector(rng);
    const Eigen::Quaterniond q = ExpSO3(phi);
    const Eigen::Quaterniond reference = AxisAngle(angle, phi);
    EXPECT_TRUE(q.vec().isApprox(reference.vec(), 1e-15));
    EXPECT_EQ(q.w(), reference.w());
    EXPECT_LT((LogSO3(q) - phi).norm(), 1e-14 * angle);
    EXPECT_LT((LogSO3(ExpSO3Matrix(phi)) - phi).norm(), 1e-9 * angle);
  }
  EXPECT_EQ(LogSO3(Eigen::Quaterniond::Identity()), Eigen::Vector3d::Zero());
  EXPECT_EQ(LogSO3(Eigen::Matrix3d::Identity()), Eigen::Vector3d::Zero());
  EXPECT_EQ(ExpSO3(Eigen::Vector3d::Zero()).coeffs(), Eigen::Quaterniond::Identity().coeffs());
}

TEST(LieTest, RoundTripsNearPi) {
  std::mt19937 rng(6);
  for (double gap : {1e-6, 1e-8, 1e-10, 1e-12, 0.0}) {
    const Eigen::Vector3d axis = RandomUnitVector(rng);
    const Eigen::Vector3d phi = (kPi - gap) * axis;
    const Eigen::Vector3d from_quaternion = LogSO3(ExpSO3(phi));
    const Eigen::Vector3d from_matrix = LogSO3(ExpSO3Matrix(phi));
    if (gap > 0.0) {
      EXPECT_LT((from_quaternion - phi).norm(), 1e-14) << "gap " << gap;
      EXPECT_LT((from_matrix - phi).norm(), 1e-13) << "gap " << gap;
    } else {
      // At exactly pi, phi and -phi are the same rotation; either answer is right.
      for (const Eigen::Vector3d& log : {from_quaternion, from_matrix}) {
        EXPECT_NEAR(log.norm(), kPi, 1e-13);
        EXPECT_NEAR(std::abs(log.normalized().dot(axis)), 1.0, 1e-13);
      }
    }
  }
}

TEST(LieTest, LogPicksTheShorterArcJustPastPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  const double past = 1e-7;
  const Eigen::Quaterniond q = AxisAngle(kPi + past, axis);
  ASSERT_LT(q.w(), 0.0);
  const Eigen::Vector3d expected = -(kPi - past) * axis;
  EXPECT_LT((LogSO3(q) - expected).norm(), 1e-14);
  EXPECT_LT((LogSO3(q.toRotationMatrix()) - expected).norm(), 1e-13);
}

// Multiples of `axis` whose squared norms are a few ulps on either side of limit_sq.
std::pair<Eigen::Vector3d, Eigen::Vector3d> AroundThreshold(const Eigen::Vector3d& axis,
                                                            double limit_sq) {
  double below = std::sqrt(limit_sq);
  while ((below * axis).squaredNorm() >= limit_sq) {
    below = std::nextafter(below, 0.0);
  }
  double above = below;
  while ((above * axis).squaredNorm() < limit_sq) {
    above = std::nextafter(above, 1.0);
  }
  return {below * axis, above * axis};
}

// The Taylor branch and the closed form must agree where they meet, which catches a wrong
// series coefficient (a theta^4 term off by 1/720 shows up as ~1e-11 here).
TEST(LieTest, SmallAngleSeriesMatchesClosedFormsAtTheThreshold) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.8, 0.5).normalized();
  const auto [below, above] = AroundThreshold(axis, lie_internal::kSmallAngleSq);
  EXPECT_LT((ExpSO3(below).coeffs() - ExpSO3(above).coeffs()).norm(), 1e-15);
  EXPECT_LT((RightJacobianSO3(below) - RightJacobianSO3(above)).norm(), 1e-15);
  EXPECT_LT((RightJacobianInverseSO3(below) - RightJacobianInverseSO3(above)).norm(), 1e-15);
  const auto [se3_below, se3_above] = AroundThreshold(axis, lie_internal::kSe3SmallAngleSq);
  Vector6d xi_below;
  Vector6d xi_above;
  xi_below << 1.0, -2.0, 0.5, se3_below;
  xi_above << 1.0, -2.0, 0.5, se3_above;
  EXPECT_LT((LeftJacobianSE3(xi_below) - LeftJacobianSE3(xi_above)).norm(), 1e-14);
  // LogSO3 switches on |v|^2 < (theta/2)^2 w^2 of the quaternion (w = 1 here) instead.
  const auto [v_below, v_above] = AroundThreshold(axis, 0.25 * lie_internal::kSmallAngleSq);
  const auto log = [](const Eigen::Vector3d& v) {
    return LogSO3(Eigen::Quaterniond(1.0, v.x(), v.y(), v.z()));
  };
  EXPECT_LT((log(v_below) - log(v_above)).norm(), 1e-15);
}

TEST(LieTest, SO3JacobiansMatchNumericDifferences) {
  std::mt19937 rng(7);
  using Vec3 = Eigen::Matrix<double, 3, 1>;
  for (const Eigen::Vector3d& phi : JacobianTestPoints(rng)) {
    const Eigen::Quaterniond q = ExpSO3(phi);
    const Eigen::Quaterniond q_inv = q.conjugate();
    const Eigen::Matrix3d Jr =
        NumericJacobian<3, 3>([&](const Vec3& d) { return LogSO3(q_inv * ExpSO3(Vec3(phi + d))); });
    const Eigen::Matrix3d Jl =
        NumericJacobian<3, 3>([&](const Vec3& d) { return LogSO3(ExpSO3(Vec3(phi + d)) * q_inv); });
    const Eigen::Matrix3d Jr_inv =
        NumericJacobian<3, 3>([&](const Vec3& d) { return LogSO3(q * ExpSO3(d)); });
    const Eigen::Matrix3d Jl_inv =
        NumericJacobian<3, 3>([&](const Vec3& d) { return LogSO3(ExpSO3(d) * q); });
    EXPECT_LT((RightJacobianSO3(phi) - Jr).norm(), 1e-8) << phi.transpose();
    EXPECT_LT((LeftJacobianSO3(phi) - Jl).norm(), 1e-8) << phi.transpose();
    EXPECT_LT((RightJacobianInverseSO3(phi) - Jr_inv).norm(), 1e-8) << phi.transpose();
    EXPECT_LT((LeftJacobianInverseSO3(phi) - Jl_inv).norm(), 1e-8) << phi.transpose();
  }
}

TEST(LieTest, SO3JacobianIdentities) {
  std::mt19937 rng(8);
  for (const Eigen::Vector3d& phi : JacobianTestPoints(rng)) {
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    EXPECT_TRUE((RightJacobianSO3(phi) * RightJacobianInverseSO3(phi)).isApprox(I, 1e-13));
    EXPECT_TRUE((LeftJacobianSO3(phi) * LeftJacobianInverseSO3(phi)).isApprox(I, 1e-13));
    EXPECT_TRUE(RightJacobianSO3(phi).isApprox(LeftJacobianSO3(Eigen::Vector3d(-phi)), 1e-15));
    EXPECT_TRUE(RightJacobianInverseSO3(phi).isApprox(LeftJacobianInverseSO3(Eigen::Vector3d(-phi)),
                                                      1e-15));
    // Jl = R Jr: the left and right perturbations differ by the rotation itself.
    EXPECT_TRUE(LeftJacobianSO3(phi).isApprox(ExpSO3Matrix(phi) * RightJacobianSO3(phi), 1e-13));
  }
  // The inverse stays finite at pi: (1 - (theta/2) cot(theta/2)) / theta^2 -> 1 / pi^2.
  const Eigen::Vector3d phi_pi = kPi * Eigen::Vector3d::UnitZ();
  EXPECT_TRUE((RightJacobianSO3(phi_pi) * RightJacobianInverseSO3(phi_pi))
                  .isApprox(Eigen::Matrix3d::Identity(), 1e-13));
}

TEST(LieTest, ExpSE3MatchesMatrixExponential) {
  std::mt19937 rng(9);
  for (int i = 0; i < 20; ++i) {
    const Vector6d xi = RandomTwist(rng, 3.0);
    EXPECT_TRUE(ExpSE3(xi).matrix().isApprox(MatrixExponential(xi), 1e-12)) << xi.transpose();
  }
  Vector6d tiny;
  tiny << 0.5, -0.2, 0.1, 1e-9, -2e-9, 3e-9;
  EXPECT_TRUE(ExpSE3(tiny).matrix().isApprox(MatrixExponential(tiny), 1e-15));
}

TEST(LieTest, SE3ExpLogRoundTrips) {
  std::mt19937 rng(10);
  std::vector<Vector6d> twists;
  for (int i = 0; i < 30; ++i) twists.push_back(RandomTwist(rng, kPi));
  for (double angle : {0.0, 1e-10, 1e-6, kPi - 1e-6}) {
    Vector6d xi;
    xi << 1.5, -0.5, 2.0, angle * RandomUnitVector(rng);
    twists.push_back(xi);
  }
  for (const Vector6d& xi : twists) {
    EXPECT_LT((LogSE3(ExpSE3(xi)) - xi).norm(), 1e-12) << xi.transpose();
  }
  for (int i = 0; i < 10; ++i) {
    const SE3d T(ExpSO3(RandomRotationVectors(rng, 1, kPi)[0]), 5.0 * RandomUnitVector(rng));
    EXPECT_TRUE(ExpSE3(LogSE3(T)).matrix().isApprox(T.matrix(), 1e-13));
  }
}

TEST(LieTest, AdjointMovesTwistsBetweenFrames) {
  std::mt19937 rng(11);
  for (int i = 0; i < 20; ++i) {
    const SE3d T = ExpSE3(RandomTwist(rng, kPi));
    const Vector6d xi = RandomTwist(rng, 2.0);
    const Eigen::Matrix4d lhs = (T * ExpSE3(xi) * T.inverse()).matrix();
    EXPECT_TRUE(lhs.isApprox(ExpSE3(AdjointSE3(T) * xi).matrix(), 1e-12));
  }
}

TEST(LieTest, SE3JacobiansMatchNumericDifferences) {
  std::mt19937 rng(12);
  std::vector<Vector6d> twists;
  for (int i = 0; i < 10; ++i) twists.push_back(RandomTwist(rng, 3.0));
  for (double angle : {0.0, 1e-9, 1e-5, 5e-3, 2e-2, 0.09, 0.11}) {
    Vector6d xi;
    xi << -1.0, 0.7, 1.3, angle * RandomUnitVector(rng);
    twists.push_back(xi);
  }
  for (const Vector6d& xi : twists) {
    const SE3d T = ExpSE3(xi);
    const SE3d T_inv = T.inverse();
    const Matrix6d Jr = NumericJacobian<6, 6>(
        [&](const Vector6d& d) { return LogSE3(T_inv * ExpSE3(Vector6d(xi + d))); });
    const Matrix6d Jl = NumericJacobian<6, 6>(
        [&](const Vector6d& d) { return LogSE3(ExpSE3(Vector6d(xi + d)) * T_inv); });
    const Matrix6d Jr_inv =
        NumericJacobian<6, 6>([&](const Vector6d& d) { return LogSE3(T * ExpSE3(d)); });
    const Matrix6d Jl_inv =
        NumericJacobian<6, 6>([&](const Vector6d& d) { return LogSE3(ExpSE3(d) * T); });
    EXPECT_LT((RightJacobianSE3(xi) - Jr).norm(), 1e-7) << xi.transpose();
    EXPECT_LT((LeftJacobianSE3(xi) - Jl).norm(), 1e-7) << xi.transpose();
    EXPECT_LT((RightJacobianInverseSE3(xi) - Jr_inv).norm(), 1e-7) << xi.transpose();
    EXPECT_LT((LeftJacobianInverseSE3(xi) - Jl_inv).norm(), 1e-7) << xi.transpose();
    EXPECT_TRUE(
        (RightJacobianSE3(xi) * RightJacobianInverseSE3(xi)).isApprox(Matrix6d::Identity(), 1e-12));
  }
}

TEST(LieTest, SlerpFollowsTheShortestArc) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Quaterniond q0 = AxisAngle(0.2, z);
  const Eigen::Quaterniond q1 = AxisAngle(1.8, z);
  ExpectSameRotation(q0, SlerpSO3(q0, q1, 0.0), 1e-15);
  ExpectSameRotation(q1, SlerpSO3(q0, q1, 1.0), 1e-15);
  ExpectSameRotation(AxisAngle(1.0, z), SlerpSO3(q0, q1, 0.5), 1e-15);
  ExpectSameRotation(AxisAngle(0.6, z), SlerpSO3(q0, q1, 0.25), 1e-15);
  // -q1 is the same rotation and must give the same path.
  const Eigen::Quaterniond minus_q1(-q1.coeffs());
  ExpectSameRotation(AxisAngle(1.0, z), SlerpSO3(q0, minus_q1, 0.5), 1e-15);
  // From +10 deg to 350 deg (-10 deg) the short way passes through 0, not 180 deg.
  const double ten_deg = 10.0 * kPi / 180.0;
  ExpectSameRotation(Eigen::Quaterniond::Identity(),
                     SlerpSO3(AxisAngle(ten_deg, z), AxisAngle(2.0 * kPi - ten_deg, z), 0.5),
                     1e-15);
}

TEST(LieTest, InterpolateSE3SeparatesRotationAndTranslation) {
  const SE3d T0(AxisAngle(0.4, Eigen::Vector3d::UnitX()), Eigen::Vector3d(1.0, 2.0, 3.0));
  const SE3d T1(AxisAngle(1.2, Eigen::Vector3d::UnitX()), Eigen::Vector3d(3.0, -2.0, 5.0));
  EXPECT_TRUE(InterpolateSE3(T0, T1, 0.0).matrix().isApprox(T0.matrix(), 1e-15));
  EXPECT_TRUE(InterpolateSE3(T0, T1, 1.0).matrix().isApprox(T1.matrix(), 1e-15));
  const SE3d mid = InterpolateSE3(T0, T1, 0.5);
  ExpectSameRotation(AxisAngle(0.8, Eigen::Vector3d::UnitX()), mid.quaternion(), 1e-15);
  EXPECT_TRUE(mid.translation().isApprox(Eigen::Vector3d(2.0, 0.0, 4.0), 1e-15));
}

TEST(LieTest, InterpolatePoseUsesTimestampDifferences) {
  // EuRoC-sized timestamps: their absolute values are not representable as doubles.
  const int64_t t0_ns = 1'403'715'273'262'142'976;
  const int64_t t1_ns = t0_ns + 4;
  const SE3d T0(AxisAngle(0.0, Eigen::Vector3d::UnitY()), Eigen::Vector3d::Zero());
  const SE3d T1(AxisAngle(0.8, Eigen::Vector3d::UnitY()), Eigen::Vector3d(4.0, 0.0, 0.0));
  const SE3d T = InterpolatePose(t0_ns, T0, t1_ns, T1, t0_ns + 1);
  ExpectSameRotation(AxisAngle(0.2, Eigen::Vector3d::UnitY()), T.quaternion(), 1e-15);
  EXPECT_TRUE(T.translation().isApprox(Eigen::Vector3d(1.0, 0.0, 0.0), 1e-15));
  EXPECT_TRUE(InterpolatePose(t0_ns, T0, t1_ns, T1, t1_ns).matrix().isApprox(T1.matrix(), 1e-15));
  EXPECT_THROW(InterpolatePose(t0_ns, T0, t0_ns, T1, t0_ns), DegenerateInputError);
}

TEST(LieTest, AngleBetweenIsTheShorterArc) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 1.0, 0.0).normalized();
  const Eigen::Quaterniond q0 = AxisAngle(0.5, axis);
  EXPECT_NEAR(AngleBetween(q0, AxisAngle(2.0, axis)), 1.5, 1e-15);
  EXPECT_NEAR(AngleBetween(AxisAngle(2.0, axis), q0), 1.5, 1e-15);
  EXPECT_NEAR(AngleBetween(q0, Eigen::Quaterniond(-q0.coeffs())), 0.0, 1e-15);
  EXPECT_NEAR(AngleBetween(q0, AxisAngle(0.5 + kPi, axis)), kPi, 1e-15);
  // 0.5 rad to 0.5 + 200 deg is 160 deg the other way.
  EXPECT_NEAR(AngleBetween(q0, AxisAngle(0.5 + 200.0 * kPi / 180.0, axis)), 160.0 * kPi / 180.0,
              1e-14);
}

}  // namespace
}  // namespace perch::core
