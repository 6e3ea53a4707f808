#pragma once
// IRLS weights of the robust losses, for residuals already divided by their scale.

#include <cmath>

#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

// Huber: 1 inside k, k / |r| outside. Tukey: (1 - (r / c)^2)^2 inside c, 0 outside.
inline double RobustWeight(const RobustLossConfig& config, double normalized_residual) {
  const double r = std::abs(normalized_residual);
  const double k = config.threshold_sigmas;
  if (config.loss == RobustLoss::kHuber) return r <= k ? 1.0 : k / r;
  if (r >= k) return 0.0;
  const double u = 1.0 - (r / k) * (r / k);
  return u * u;
}

// The loss rho(r) whose IRLS weight is RobustWeight: Huber r^2 / 2 inside k, k |r| - k^2 / 2
// outside; Tukey c^2 / 6 (1 - (1 - (r / c)^2)^3) inside c, c^2 / 6 outside.
inline double RobustCost(const RobustLossConfig& config, double normalized_residual) {
  const double r = std::abs(normalized_residual);
  const double k = config.threshold_sigmas;
  if (config.loss == RobustLoss::kHuber) return r <= k ? 0.5 * r * r : k * r - 0.5 * k * k;
  if (r >= k) return k * k / 6.0;
  const double u = 1.0 - (r / k) * (r / k);
  return k * k / 6.0 * (1.0 - u * u * u);
}

}  // namespace perch::frontend
