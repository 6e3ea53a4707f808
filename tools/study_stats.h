#pragma once
// Statistics of a Monte Carlo study: the summary of one metric over seeds, and the paired
// comparison of two pipelines flown on the same seeds (bootstrap confidence interval of
// the mean difference, Wilcoxon signed-rank test). The numbers are meant to agree with
// numpy and scipy.stats so that a study can be checked in Python.

#include <cstdint>
#include <limits>
#include <vector>

namespace perch::tools {

// The p-quantile (0 <= p <= 1) of sorted, non-empty values by linear interpolation between
// the closest ranks, numpy's default: h = (n - 1) p, x[floor h] + (h - floor h) (x[floor h
// + 1] - x[floor h]). The median and the box plot's quartiles both use it.
double Quantile(const std::vector<double>& sorted_values, double p);

struct Summary {
  int n = 0;
  double mean = std::numeric_limits<double>::quiet_NaN();
  double std = std::numeric_limits<double>::quiet_NaN();  // sample (n - 1); 0 when n < 2
  double median = std::numeric_limits<double>::quiet_NaN();
  double min = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
};

// All fields but n are NaN when `values` is empty. Throws std::invalid_argument when a
// value is not finite (a failed run has no metric: leave it out before summarizing).
Summary Summarize(std::vector<double> values);

// Tukey's box of finite, non-empty values: quartiles by Quantile(), whiskers at the most
// extreme values within 1.5 IQR of the box (never inside the box, as in matplotlib), and
// the values beyond them in ascending order.
struct TukeyBox {
  double q1 = 0.0;
  double median = 0.0;
  double q3 = 0.0;
  double whisker_low = 0.0;
  double whisker_high = 0.0;
  std::vector<double> outliers;
};
TukeyBox ComputeTukeyBox(std::vector<double> values);

// Paired comparison of metric values b against a on the same flights (same index = same
// flight): d_i = b_i - a_i. For errors, lower is better, so a negative d favours b.
struct PairedComparison {
  int n = 0;                                                          // pairs
  double mean_difference = std::numeric_limits<double>::quiet_NaN();  // mean of d
  double median_difference = std::numeric_limits<double>::quiet_NaN();
  // Bootstrap percentile 95 % interval of the mean of d; [d, d] with one pair.
  double ci_low = std::numeric_limits<double>::quiet_NaN();
  double ci_high = std::numeric_limits<double>::quiet_NaN();
  int wins = 0;  // pairs with b < a
  // Wilcoxon signed-rank test as scipy.stats.wilcoxon with zero_method='wilcox': zero
  // differences are dropped, tied |d| get their average rank. W = min(W+, W-), 0 when no
  // difference is nonzero.
  double wilcoxon_statistic = std::numeric_limits<double>::quiet_NaN();
  double wilcoxon_p = std::numeric_limits<double>::quiet_NaN();  // two-sided; NaN: all d = 0
  bool exact = false;  // exact null distribution (<= 50 nonzero d, no ties); else normal
};

// Bootstrap: `bootstrap_resamples` means of n indices drawn uniformly with replacement by
// std::mt19937_64(seed), so the same input and seed give the same interval. The p-value
// is exact, 2 P(W <= w) capped at 1, with at most 50 nonzero differences and no tied |d|;
// otherwise it is the normal approximation with the tie-corrected variance and no
// continuity correction. Throws std::invalid_argument when the sizes differ, a value is
// not finite or bootstrap_resamples < 1.
PairedComparison ComparePaired(const std::vector<double>& a, const std::vector<double>& b,
                               int bootstrap_resamples = 10000, uint64_t seed = 1);

}  // namespace perch::tools
