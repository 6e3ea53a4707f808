#pragma once
// Uniform quintic B-splines, shared by the flight trajectory (sim/trajectory.h) and the
// ground-truth fit of the IMU residual (sim/imu_residual.h).
//
// Segment j of a spline with knot spacing dt covers local parameter u in [0, 1) and blends
// the six control points c[j-5] .. c[j]; the basis is the matrix form of Qin, "General
// matrix representations for B-splines" (2000).

#include <array>

namespace perch::sim {

constexpr int kQuinticOrder = 6;  // control points per segment

// Weights of the six control points for the `derivative`-th time derivative at u, for knots
// `knot_spacing_s` apart.
std::array<double, kQuinticOrder> QuinticBasisWeights(double u, int derivative,
                                                      double knot_spacing_s);

}  // namespace perch::sim
