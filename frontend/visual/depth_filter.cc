#include "frontend/visual/depth_filter.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace perch::frontend {
namespace {

double NormalPdf(double x, double mean, double sigma) {
  const double z = (x - mean) / sigma;
  return std::exp(-0.5 * z * z) / (sigma * std::sqrt(2.0 * M_PI));
}

}  // namespace

bool UpdateDepthSeed(double x, double tau2, DepthSeed* seed) {
  if (!std::isfinite(x) || !(x > 0.0) || !std::isfinite(tau2) || !(tau2 > 0.0)) return false;
  DepthSeed& s = *seed;
  // Inlier branch: the Gaussian product; outlier branch: the prior Gaussian unchanged.
  const double s2 = 1.0 / (1.0 / s.sigma2 + 1.0 / tau2);
  const double m = s2 * (s.mu / s.sigma2 + x / tau2);
  double c1 = s.a / (s.a + s.b) * NormalPdf(x, s.mu, std::sqrt(s.sigma2 + tau2));
  double c2 = s.b / (s.a + s.b) / s.range;
  const double normalization = c1 + c2;
  if (!(normalization > 0.0)) return false;
  c1 /= normalization;
  c2 /= normalization;
  // First and second moments of pi under the mixture, matched by the new Beta.
  const double ab = s.a + s.b;
  const double f = c1 * (s.a + 1.0) / (ab + 1.0) + c2 * s.a / (ab + 1.0);
  const double e = c1 * (s.a + 1.0) * (s.a + 2.0) / ((ab + 1.0) * (ab + 2.0)) +
                   c2 * s.a * (s.a + 1.0) / ((ab + 1.0) * (ab + 2.0));
  const double mu_new = c1 * m + c2 * s.mu;
  s.sigma2 = c1 * (s2 + m * m) + c2 * (s.sigma2 + s.mu * s.mu) - mu_new * mu_new;
  s.mu = mu_new;
  s.a = (e - f) / (f - e / f);
  s.b = s.a * (1.0 - f) / f;
  ++s.updates;
  return true;
}

bool TriangulateDistance(const core::SE3d& T_ref_cur, const Eigen::Vector3d& f_ref,
                         const Eigen::Vector3d& f_cur, double* distance) {
  // d_ref f_ref - d_cur R f_cur = t.
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = f_ref;
  A.col(1) = -(T_ref_cur.rotationMatrix() * f_cur);
  const Eigen::Matrix2d AtA = A.transpose() * A;
  if (!(AtA.determinant() > 1e-10)) return false;
  const Eigen::Vector2d d = AtA.inverse() * A.transpose() * T_ref_cur.translation();
  if (!(d(0) > 0.0) || !(d(1) > 0.0)) return false;
  *distance = d(0);
  return true;
}

double TriangulationSigma(const core::SE3d& T_ref_cur, const Eigen::Vector3d& f_ref,
                          double distance, double pixel_error_angle) {
  const Eigen::Vector3d& t = T_ref_cur.translation();
  const double t_norm = t.norm();
  const Eigen::Vector3d a = f_ref * distance - t;  // current camera to the point
  const double a_norm = a.norm();
  if (!(t_norm > 0.0) || !(a_norm > 0.0)) return std::numeric_limits<double>::infinity();
  // Angles of the triangle (ref camera, current camera, point) at the ref camera and at the
  // current camera; turning the current ray by the error angle moves the point to z_plus.
  const double alpha = std::acos(std::clamp(f_ref.dot(t) / t_norm, -1.0, 1.0));
  const double beta = std::acos(std::clamp(-a.dot(t) / (t_norm * a_norm), -1.0, 1.0));
  const double beta_plus = beta + pixel_error_angle;
  const double gamma_plus = M_PI - alpha - beta_plus;
  if (!(gamma_plus > 0.0)) return std::numeric_limits<double>::infinity();
  const double z_plus = t_norm * std::sin(beta_plus) / std::sin(gamma_plus);
  return std::abs(z_plus - distance);
}

double InverseDistanceVariance(double distance, double sigma) {
  if (!(sigma < distance)) return std::numeric_limits<double>::infinity();
  const double half_width = 0.5 * (1.0 / (distance - sigma) - 1.0 / (distance + sigma));
  return half_width * half_width;
}

}  // namespace perch::frontend
