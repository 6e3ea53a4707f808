#pragma once
// Degeneracy analysis of a registration's 6x6 information (tangent [dp, dtheta], see
// registration.h): which directions the alignment constrains, and the information
// restricted to them.
//
// Translations (m) and rotations (rad) are made comparable by a lever arm L (the RMS
// distance of the aligned points from the source origin): the analysis decomposes
//   A = D * information * D / normalizer,   D = diag(1, 1, 1, 1/L, 1/L, 1/L),
// where `normalizer` is the information one residual would contribute along its own
// direction summed over all residuals (sum of weights / sigma^2). An eigenvalue of A is
// then the fraction of the residuals that constrain its direction: about 1 for the
// height above flat ground, about the squared normal noise (1e-3) for sliding along it.
// An eigen-direction is kept if its eigenvalue is at least min_eigenvalue and at least
// min_eigenvalue_ratio times the largest; the projected information keeps the information
// along the kept directions and drops the rest (rank = number kept).

#include <array>
#include <string>

#include "core/lie.h"

namespace perch::mapping {

struct DegeneracyConfig {
  double min_eigenvalue_ratio = 0.02;
  double min_eigenvalue = 1e-3;

  template <class V>
  void Visit(V& v) {
    v("min_eigenvalue_ratio", min_eigenvalue_ratio);
    v("min_eigenvalue", min_eigenvalue);
  }
  void Validate() const;
};

// Tangent axes in order: translation x y z, rotation about the source frame's x y z.
inline constexpr std::array<const char*, 6> kTangentAxisNames = {"x",    "y",     "z",
                                                                 "roll", "pitch", "yaw"};

struct DegeneracyAnalysis {
  double lever_arm_m = 1.0;
  double normalizer = 1.0;
  core::Vector6d eigenvalues = core::Vector6d::Zero();   // of A, ascending
  core::Matrix6d eigenvectors = core::Matrix6d::Zero();  // columns, in [dp; L dtheta]
  std::array<bool, 6> kept = {false, false, false, false, false, false};  // per eigenvalue
  int rank = 0;
  // Per tangent axis: squared length of the unit axis (in [dp; L dtheta]) projected onto
  // the kept subspace; 1 = fully constrained, 0 = not at all.
  core::Vector6d axis_constraint = core::Vector6d::Zero();
  core::Matrix6d projected_information = core::Matrix6d::Zero();

  // Axes with axis_constraint > 0.5, e.g. "z roll pitch" on flat ground, "" if none.
  std::string ConstrainedAxes() const;
};

// `information` symmetric positive semidefinite; lever_arm_m and normalizer > 0.
DegeneracyAnalysis AnalyzeDegeneracy(const core::Matrix6d& information, double lever_arm_m,
                                     double normalizer, const DegeneracyConfig& config);

// Gauss-Newton step -information^-1 * gradient restricted to the kept directions (zero
// along the others, so an unconstrained direction keeps its initial guess).
core::Vector6d WellConstrainedStep(const DegeneracyAnalysis& analysis,
                                   const core::Vector6d& gradient);

}  // namespace perch::mapping
