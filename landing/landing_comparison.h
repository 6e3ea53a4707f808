#pragma once
// Comparison of an estimated landing map with a ground-truth safety mask, e.g. the
// simulator's sim::LandingTruth (copy its grid and `safe` into a SafetyMask in tools/,
// since landing/ does not depend on sim/).
//
// Every truth cell (of SafetyMask::compared, if given) whose centre lies inside the
// estimated grid is compared with the
// estimate cell containing that centre; "safe" is the positive class and an estimated
// unknown cell counts as "not safe":
//   precision = true_safe / (true_safe + false_safe)      (how trustworthy "safe" is)
//   recall    = true_safe / (truth-safe cells compared)   (how much safe ground is found)
// recall_observed leaves out estimated-unknown cells, coverage is the fraction of compared
// cells the estimate observed. A ratio without any cells to count is NaN. Truth-safe cells
// the estimate missed are also counted by the reason bits of their estimated class (a cell
// may have several), which says whether recall is lost to map noise (step, roughness,
// slope) or to coverage (no data, low coverage, rejected stereo).

#include <cstdint>
#include <vector>

#include "landing/landing_map.h"

namespace perch::landing {

struct SafetyMask {
  int num_x = 0;
  int num_y = 0;
  double cell_size_m = 0.0;
  double origin_x_m = 0.0;  // centre of cell (0, 0)
  double origin_y_m = 0.0;
  std::vector<uint8_t> safe;  // row-major, iy * num_x + ix; non-zero = safe
  // Cells to compare, same layout (non-zero = compare), e.g. the ground a flight
  // surveyed; empty compares every cell.
  std::vector<uint8_t> compared;
};

struct LandingComparison {
  int64_t true_safe = 0;    // estimate safe, truth safe
  int64_t false_safe = 0;   // estimate safe, truth unsafe: the dangerous error
  int64_t missed_safe = 0;  // estimate unsafe, truth safe
  int64_t true_unsafe = 0;  // estimate unsafe, truth unsafe
  int64_t unknown_truth_safe = 0;
  int64_t unknown_truth_unsafe = 0;
  int64_t outside = 0;       // truth cells outside the estimated grid (not compared)
  int64_t not_selected = 0;  // truth cells left out by SafetyMask::compared
  // Truth-safe cells not called safe, per reason bit (CellReason) of the estimate.
  int64_t missed_no_data = 0;
  int64_t missed_low_coverage = 0;
  int64_t missed_slope = 0;
  int64_t missed_roughness = 0;
  int64_t missed_step = 0;
  int64_t missed_rejected = 0;
  double precision = 0.0;
  double recall = 0.0;
  double recall_observed = 0.0;
  double coverage = 0.0;

  int64_t compared() const {
    return true_safe + false_safe + missed_safe + true_unsafe + unknown_truth_safe +
           unknown_truth_unsafe;
  }
};

// Throws core::InputError when truth.safe (or a non-empty truth.compared) does not hold
// num_x * num_y cells.
LandingComparison CompareWithTruth(const LandingMap& estimate, const SafetyMask& truth);

}  // namespace perch::landing
