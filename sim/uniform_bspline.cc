#include "sim/uniform_bspline.h"

#include <cmath>

namespace perch::sim {
namespace {

// Row k holds the coefficients of u^k for the six control points, times 120.
constexpr double kBasis[kQuinticOrder][kQuinticOrder] = {{1, 26, 66, 26, 1, 0},     //
                                                         {-5, -50, 0, 50, 5, 0},    //
                                                         {10, 20, -60, 20, 10, 0},  //
                                                         {-10, 20, 0, -20, 10, 0},  //
                                                         {5, -20, 30, -20, 5, 0},   //
                                                         {-1, 5, -10, 10, -5, 1}};

}  // namespace

std::array<double, kQuinticOrder> QuinticBasisWeights(double u, int derivative,
                                                      double knot_spacing_s) {
  std::array<double, kQuinticOrder> weights{};
  for (int k = derivative; k < kQuinticOrder; ++k) {
    double factor = 1.0;  // d^n/du^n u^k = k! / (k - n)! u^(k - n)
    for (int m = 0; m < derivative; ++m) factor *= k - m;
    const double term = factor * std::pow(u, k - derivative);
    for (int i = 0; i < kQuinticOrder; ++i) weights[i] += kBasis[k][i] * term;
  }
  const double scale = 1.0 / (120.0 * std::pow(knot_spacing_s, derivative));
  for (double& w : weights) w *= scale;
  return weights;
}

}  // namespace perch::sim
