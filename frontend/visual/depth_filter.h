#pragma once
// Depth filter of Vogiatzis & Hernandez ("Video-based, real-time multi-view stereo", IVC
// 2011) as SVO uses it (Forster et al., ICRA 2014, sec. V): each measurement x of a point's
// inverse distance rho is an inlier x ~ N(rho, tau^2) with probability pi, or an outlier
// uniform on [0, range]. The posterior over (rho, pi) is approximated by
// N(rho | mu, sigma^2) Beta(pi | a, b), updated by moment matching.
//
// Inverse distance is measured along the unit bearing of the point in its anchor keyframe
// (1 / |p_anchor|), so a seed is the landmark's position p = bearing / mu.

#include <Eigen/Core>

#include "core/se3.h"

namespace perch::frontend {

struct DepthSeed {
  double mu = 0.0;      // mean inverse distance [1/m]
  double sigma2 = 0.0;  // its variance [1/m^2]
  double a = 5.0;       // Beta: inlier evidence
  double b = 5.0;       // Beta: outlier evidence
  double range = 1.0;   // support of the outlier density [1/m]
  int updates = 0;

  double InlierRatio() const { return a / (a + b); }
};

// Fuses x with variance tau2; returns false (seed unchanged) for a non-finite or
// non-positive input or when both hypotheses have vanishing likelihood.
bool UpdateDepthSeed(double x, double tau2, DepthSeed* seed);

// Distance along f_ref (unit bearing in the anchor frame "ref") of the point that f_cur (unit
// bearing in the current frame) also sees, by least squares on
// d_ref f_ref = T_ref_cur * (d_cur f_cur). False for (nearly) parallel rays or a point
// behind either camera.
bool TriangulateDistance(const core::SE3d& T_ref_cur, const Eigen::Vector3d& f_ref,
                         const Eigen::Vector3d& f_cur, double* distance);

// Distance change along f_ref when the ray of the current camera turns by
// pixel_error_angle (Forster et al., ICRA 2014, eq. 16 and its figure), i.e. the 1-sigma
// error of one triangulation; infinite when the geometry gives no depth.
double TriangulationSigma(const core::SE3d& T_ref_cur, const Eigen::Vector3d& f_ref,
                          double distance, double pixel_error_angle);

// The inverse-distance variance of a distance d +- sigma (half the width of [1/(d+s), 1/(d-s)],
// squared); infinite when sigma >= d.
double InverseDistanceVariance(double distance, double sigma);

}  // namespace perch::frontend
