#include "factors/robust_loss.h"

#include <cmath>
#include <sstream>
#include <string>

namespace perch::factors {

void RobustLossConfig::Validate() const {
  std::ostringstream got;
  got << threshold_sigmas;
  core::RequireConfig(std::isfinite(threshold_sigmas) && threshold_sigmas > 0.0, "threshold_sigmas",
                      "must be finite and > 0 (got " + got.str() + ")");
}

ceres::LossFunction* MakeLoss(const RobustLossConfig& config) {
  switch (config.type) {
    case RobustLossType::kNone:
      return nullptr;
    case RobustLossType::kHuber:
      return new ceres::HuberLoss(config.threshold_sigmas);
    case RobustLossType::kCauchy:
      return new ceres::CauchyLoss(config.threshold_sigmas);
  }
  return nullptr;
}

}  // namespace perch::factors
