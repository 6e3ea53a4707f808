#include "mapping/degeneracy.h"

#include <Eigen/Eigenvalues>

#include "core/config.h"

namespace perch::mapping {

void DegeneracyConfig::Validate() const {
  core::RequireConfig(min_eigenvalue_ratio >= 0.0 && min_eigenvalue_ratio < 1.0,
                      "min_eigenvalue_ratio",
                      "must be in [0, 1) (got " + std::to_string(min_eigenvalue_ratio) + ")");
  core::RequireConfig(min_eigenvalue >= 0.0, "min_eigenvalue",
                      "must be non-negative (got " + std::to_string(min_eigenvalue) + ")");
}

std::string DegeneracyAnalysis::ConstrainedAxes() const {
  std::string axes;
  for (int i = 0; i < 6; ++i) {
    if (axis_constraint[i] <= 0.5) continue;
    if (!axes.empty()) axes += " ";
    axes += kTangentAxisNames[i];
  }
  return axes;
}

namespace {

core::Matrix6d ScaleMatrix(double lever_arm_m) {
  core::Vector6d d;
  d << 1.0, 1.0, 1.0, 1.0 / lever_arm_m, 1.0 / lever_arm_m, 1.0 / lever_arm_m;
  return d.asDiagonal();
}

}  // namespace

DegeneracyAnalysis AnalyzeDegeneracy(const core::Matrix6d& information, double lever_arm_m,
                                     double normalizer, const DegeneracyConfig& config) {
  DegeneracyAnalysis analysis;
  analysis.lever_arm_m = lever_arm_m;
  analysis.normalizer = normalizer;
  const core::Matrix6d D = ScaleMatrix(lever_arm_m);
  const core::Matrix6d A = D * information * D / normalizer;
  const Eigen::SelfAdjointEigenSolver<core::Matrix6d> solver(0.5 * (A + A.transpose()));
  analysis.eigenvalues = solver.eigenvalues();
  analysis.eigenvectors = solver.eigenvectors();
  const double largest = analysis.eigenvalues[5];
  core::Matrix6d kept_projector = core::Matrix6d::Zero();
  core::Matrix6d kept_A = core::Matrix6d::Zero();
  for (int k = 0; k < 6; ++k) {
    const double lambda = analysis.eigenvalues[k];
    analysis.kept[k] = lambda > 0.0 && lambda >= config.min_eigenvalue &&
                       lambda >= config.min_eigenvalue_ratio * largest;
    if (!analysis.kept[k]) continue;
    ++analysis.rank;
    const core::Vector6d v = analysis.eigenvectors.col(k);
    kept_projector += v * v.transpose();
    kept_A += lambda * v * v.transpose();
  }
  analysis.axis_constraint = kept_projector.diagonal();
  // Undo the scaling: information = normalizer * D^-1 A D^-1.
  const core::Matrix6d D_inv = D.inverse();
  analysis.projected_information = normalizer * D_inv * kept_A * D_inv;
  return analysis;
}

core::Vector6d WellConstrainedStep(const DegeneracyAnalysis& analysis,
                                   const core::Vector6d& gradient) {
  // information * x = -g is A y = -D g / normalizer in scaled coordinates y = D^-1 x; it is
  // solved there along the kept eigenvectors and mapped back.
  const core::Matrix6d D = ScaleMatrix(analysis.lever_arm_m);
  const core::Vector6d scaled_gradient = D * gradient / analysis.normalizer;
  core::Vector6d y = core::Vector6d::Zero();
  for (int k = 0; k < 6; ++k) {
    if (!analysis.kept[k]) continue;
    const core::Vector6d v = analysis.eigenvectors.col(k);
    y -= v * (v.dot(scaled_gradient) / analysis.eigenvalues[k]);
  }
  return D * y;
}

}  // namespace perch::mapping
