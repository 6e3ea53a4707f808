#pragma once
// Robust losses chosen from config. Factors return whitened residuals, so a threshold in
// sigmas is simply the loss scale: with s = |r_whitened|^2 (the squared Mahalanobis norm of
// the whole residual block, e.g. both pixel coordinates together), Huber is quadratic for
// sqrt(s) <= threshold_sigmas and linear beyond, and Cauchy's rho(s) = a^2 log(1 + s / a^2)
// has a = threshold_sigmas.

#include <ceres/loss_function.h>

#include "core/config.h"

namespace perch::factors {

enum class RobustLossType { kNone, kHuber, kCauchy };

struct RobustLossConfig {
  RobustLossType type = RobustLossType::kNone;
  double threshold_sigmas = 2.0;

  template <class V>
  void Visit(V& v) {
    v.Choice("type", type,
             {{"none", RobustLossType::kNone},
              {"huber", RobustLossType::kHuber},
              {"cauchy", RobustLossType::kCauchy}});
    v("threshold_sigmas", threshold_sigmas);
  }
  void Validate() const;
};

// A new loss, or nullptr for kNone (Ceres' plain squared loss). The caller owns it, as
// ceres::Problem::AddResidualBlock does by default.
ceres::LossFunction* MakeLoss(const RobustLossConfig& config);

}  // namespace perch::factors
