#include "factors/robust_loss.h"

#include <ceres/problem.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "core/config.h"
#include "core/error.h"
#include "factors/prior_factors.h"

namespace perch::factors {
namespace {

RobustLossConfig Load(const std::string& yaml) {
  RobustLossConfig config;
  core::ApplyConfigYaml(yaml, "loss.yaml", &config);
  return config;
}

std::string LoadError(const std::string& yaml) {
  try {
    Load(yaml);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

// rho(s) of the loss made from `config`.
double Rho(const RobustLossConfig& config, double s) {
  const std::unique_ptr<ceres::LossFunction> loss(MakeLoss(config));
  double rho[3];
  loss->Evaluate(s, rho);
  return rho[0];
}

TEST(RobustLossTest, DefaultIsNoLoss) {
  const RobustLossConfig config = Load("");
  EXPECT_EQ(config.type, RobustLossType::kNone);
  EXPECT_EQ(MakeLoss(config), nullptr);
}

TEST(RobustLossTest, HuberIsQuadraticInsideTheThresholdAndLinearOutside) {
  const RobustLossConfig config = Load("type: huber\nthreshold_sigmas: 2.0\n");
  EXPECT_EQ(config.type, RobustLossType::kHuber);
  EXPECT_DOUBLE_EQ(Rho(config, 1.0), 1.0);                    // |r| = 1 sigma
  EXPECT_DOUBLE_EQ(Rho(config, 9.0), 2.0 * 2.0 * 3.0 - 4.0);  // |r| = 3 sigmas
}

TEST(RobustLossTest, CauchyUsesTheThresholdAsScale) {
  const RobustLossConfig config = Load("type: cauchy\nthreshold_sigmas: 2.0\n");
  EXPECT_EQ(config.type, RobustLossType::kCauchy);
  EXPECT_NEAR(Rho(config, 9.0), 4.0 * std::log(1.0 + 9.0 / 4.0), 1e-12);
}

// The threshold is in sigmas: the same error in sigmas costs the same whatever the sigma.
TEST(RobustLossTest, ThresholdAppliesToTheWhitenedResidual) {
  const RobustLossConfig config = Load("type: huber\nthreshold_sigmas: 2.0\n");
  for (const double sigma : {0.01, 1.0, 30.0}) {
    ceres::Problem problem;
    Eigen::Vector3d x(3.0 * sigma, 0.0, 0.0);  // 3 sigmas from the prior at 0
    const ceres::ResidualBlockId id = problem.AddResidualBlock(
        Vector3PriorFactor::Create(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() / sigma),
        MakeLoss(config), x.data());
    double cost = 0.0;
    ASSERT_TRUE(problem.EvaluateResidualBlock(id, true, &cost, nullptr, nullptr));
    EXPECT_NEAR(cost, 0.5 * (2.0 * 2.0 * 3.0 - 4.0), 1e-12) << "sigma " << sigma;
  }
}

TEST(RobustLossTest, RejectsBadValuesWithKeyAndPosition) {
  EXPECT_EQ(LoadError("type: huber\nthreshold_sigmas: 0\n"),
            "loss.yaml:2:19: threshold_sigmas: must be finite and > 0 (got 0)");
  EXPECT_EQ(LoadError("threshold_sigmas: -1.5\n"),
            "loss.yaml:1:19: threshold_sigmas: must be finite and > 0 (got -1.5)");
  EXPECT_EQ(LoadError("type: tukey\n"),
            "loss.yaml:1:7: type: expected one of none, huber, cauchy, got 'tukey'");
}

TEST(RobustLossTest, WrittenConfigReadsBack) {
  RobustLossConfig config;
  config.type = RobustLossType::kCauchy;
  config.threshold_sigmas = 1.5;
  const RobustLossConfig read = Load(core::ConfigToYaml(config));
  EXPECT_EQ(read.type, RobustLossType::kCauchy);
  EXPECT_EQ(read.threshold_sigmas, 1.5);
}

}  // namespace
}  // namespace perch::factors
