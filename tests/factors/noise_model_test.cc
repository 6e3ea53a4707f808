#include "factors/noise_model.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <string>

#include "core/error.h"

namespace perch::factors {
namespace {

Eigen::MatrixXd RandomCovariance(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return unit(rng); });
  return A * A.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
}

template <class Function>
std::string ErrorOf(Function function) {
  try {
    function();
  } catch (const core::DegenerateInputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(NoiseModelTest, SqrtInformationFromSigmas) {
  const Eigen::MatrixXd S = SqrtInformationFromSigmas(Eigen::Vector3d(0.5, 2.0, 4.0));
  EXPECT_EQ(S, Eigen::Vector3d(2.0, 0.5, 0.25).asDiagonal().toDenseMatrix());
  EXPECT_EQ(ErrorOf([] { SqrtInformationFromSigmas(Eigen::Vector2d(1.0, 0.0)); }),
            "sigma 1 must be finite and > 0 (got 0)");
  EXPECT_NE(
      ErrorOf([] {
        SqrtInformationFromSigmas(Eigen::Vector2d(std::numeric_limits<double>::quiet_NaN(), 1.0));
      }),
      "no error");
}

TEST(NoiseModelTest, SqrtInformationFromCovarianceInvertsIt) {
  std::mt19937 rng(5);
  const Eigen::MatrixXd covariance = RandomCovariance(9, rng);
  const Eigen::MatrixXd S = SqrtInformationFromCovariance(covariance);
  EXPECT_TRUE((S.transpose() * S * covariance).isApprox(Eigen::MatrixXd::Identity(9, 9), 1e-10));
  // Whitened errors drawn with this covariance have unit covariance: S cov S^T = I.
  EXPECT_TRUE((S * covariance * S.transpose()).isApprox(Eigen::MatrixXd::Identity(9, 9), 1e-10));

  // Tiny but well-conditioned covariances (IMU segments of a few ms) are fine.
  const Eigen::MatrixXd tiny = 1e-20 * covariance;
  EXPECT_TRUE(
      (SqrtInformationFromCovariance(tiny).transpose() * SqrtInformationFromCovariance(tiny) * tiny)
          .isApprox(Eigen::MatrixXd::Identity(9, 9), 1e-10));
}

TEST(NoiseModelTest, SqrtInformationFromCovarianceRejectsSemidefinite) {
  const Eigen::Matrix3d singular = Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal();
  EXPECT_EQ(ErrorOf([&] {
              SqrtInformationFromCovariance(singular);
            }).rfind("3x3 covariance is not positive definite", 0),
            0u);
  const Eigen::Matrix2d near_singular = Eigen::Vector2d(1.0, 1e-16).asDiagonal();
  EXPECT_NE(ErrorOf([&] { SqrtInformationFromCovariance(near_singular); }), "no error");
  Eigen::Matrix2d asymmetric = Eigen::Matrix2d::Identity();
  asymmetric(0, 1) = 0.5;
  EXPECT_EQ(ErrorOf([&] { SqrtInformationFromCovariance(asymmetric); }),
            "covariance is not symmetric");
  Eigen::Matrix2d nan = Eigen::Matrix2d::Identity();
  nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ErrorOf([&] { SqrtInformationFromCovariance(nan); }),
            "covariance has non-finite entries");
  EXPECT_EQ(ErrorOf([] { SqrtInformationFromCovariance(Eigen::MatrixXd(2, 3)); }),
            "covariance must be square and non-empty (got 2x3)");
}

TEST(NoiseModelTest, SqrtInformationFromSemidefiniteInformation) {
  std::mt19937 rng(9);
  const Eigen::MatrixXd definite = RandomCovariance(6, rng);
  const Eigen::MatrixXd S = SqrtInformationFromInformation(definite);
  EXPECT_TRUE((S.transpose() * S).isApprox(definite, 1e-12));
  EXPECT_TRUE(S.isUpperTriangular(0.0));

  // Rank 4 of 6: the two null directions get zero weight, the rest is reproduced.
  const Eigen::MatrixXd B = Eigen::MatrixXd::NullaryExpr(
      6, 4, [&] { return std::uniform_real_distribution<double>(-1.0, 1.0)(rng); });
  const Eigen::MatrixXd semidefinite = B * B.transpose();
  const Eigen::MatrixXd S_semi = SqrtInformationFromInformation(semidefinite);
  EXPECT_TRUE(S_semi.allFinite());
  EXPECT_LT((S_semi.transpose() * S_semi - semidefinite).cwiseAbs().maxCoeff(), 1e-12);

  const Eigen::Matrix2d negative = Eigen::Vector2d(1.0, -0.1).asDiagonal();
  EXPECT_EQ(ErrorOf([&] {
              SqrtInformationFromInformation(negative);
            }).rfind("2x2 information has a negative eigenvalue", 0),
            0u);
  EXPECT_TRUE(SqrtInformationFromInformation(Eigen::Matrix2d::Zero()).isZero(0.0));
}

TEST(NoiseModelTest, MahalanobisAndWhiten) {
  const Eigen::Matrix2d covariance = Eigen::Vector2d(4.0, 0.25).asDiagonal();
  EXPECT_DOUBLE_EQ(MahalanobisSquared(covariance, Eigen::Vector2d(2.0, 1.0)), 1.0 + 4.0);

  const Eigen::Matrix2d S = (Eigen::Matrix2d() << 2.0, 1.0, 0.0, 3.0).finished();
  const Eigen::Vector2d whitened = Whiten(S, Eigen::Vector2d(1.0, -1.0));
  EXPECT_EQ(whitened, Eigen::Vector2d(1.0, -3.0));
}

}  // namespace
}  // namespace perch::factors
