#include "landing/landing_comparison.h"

#include <limits>
#include <string>

#include "core/error.h"

namespace perch::landing {
namespace {

double Ratio(int64_t numerator, int64_t denominator) {
  return denominator > 0 ? static_cast<double>(numerator) / denominator
                         : std::numeric_limits<double>::quiet_NaN();
}

void CountMissedReasons(uint8_t reasons, LandingComparison* c) {
  c->missed_no_data += (reasons & kNoData) != 0;
  c->missed_low_coverage += (reasons & kLowCoverage) != 0;
  c->missed_slope += (reasons & kSlope) != 0;
  c->missed_roughness += (reasons & kRoughness) != 0;
  c->missed_step += (reasons & kStep) != 0;
  c->missed_rejected += (reasons & kRejected) != 0;
}

}  // namespace

LandingComparison CompareWithTruth(const LandingMap& estimate, const SafetyMask& truth) {
  const size_t num_cells = static_cast<size_t>(truth.num_x) * truth.num_y;
  if (truth.safe.size() != num_cells ||
      (!truth.compared.empty() && truth.compared.size() != num_cells)) {
    throw core::InputError("landing truth: " + std::to_string(truth.safe.size()) + " cells (" +
                           std::to_string(truth.compared.size()) + " to compare) for a " +
                           std::to_string(truth.num_x) + "x" + std::to_string(truth.num_y) +
                           " grid");
  }
  LandingComparison c;
  for (int iy = 0; iy < truth.num_y; ++iy) {
    for (int ix = 0; ix < truth.num_x; ++ix) {
      const size_t k = static_cast<size_t>(iy) * truth.num_x + ix;
      if (!truth.compared.empty() && truth.compared[k] == 0) {
        ++c.not_selected;
        continue;
      }
      int ex, ey;
      if (!estimate.CellOf(truth.origin_x_m + ix * truth.cell_size_m,
                           truth.origin_y_m + iy * truth.cell_size_m, &ex, &ey)) {
        ++c.outside;
        continue;
      }
      const bool truth_safe = truth.safe[k] != 0;
      const LandingCell& cell = estimate.cells[estimate.Index(ex, ey)];
      if (truth_safe) CountMissedReasons(cell.reasons, &c);
      switch (cell.cls) {
        case CellClass::kSafe:
          ++(truth_safe ? c.true_safe : c.false_safe);
          break;
        case CellClass::kUnsafe:
          ++(truth_safe ? c.missed_safe : c.true_unsafe);
          break;
        case CellClass::kUnknown:
          ++(truth_safe ? c.unknown_truth_safe : c.unknown_truth_unsafe);
          break;
      }
    }
  }
  c.precision = Ratio(c.true_safe, c.true_safe + c.false_safe);
  c.recall = Ratio(c.true_safe, c.true_safe + c.missed_safe + c.unknown_truth_safe);
  c.recall_observed = Ratio(c.true_safe, c.true_safe + c.missed_safe);
  c.coverage = Ratio(c.compared() - c.unknown_truth_safe - c.unknown_truth_unsafe, c.compared());
  return c;
}

}  // namespace perch::landing
