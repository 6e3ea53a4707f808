#include "tools/study_stats.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace perch::tools {
namespace {

constexpr int kMaxExactWilcoxon = 50;

// Sums the deviations from the first value, so that a constant vector has exactly its
// value as mean (a plain sum of 0.1 ten times is not 1) and large offsets lose no digits.
double Mean(const std::vector<double>& values) {
  const double shift = values.front();
  double sum = 0.0;
  for (const double v : values) sum += v - shift;
  return shift + sum / static_cast<double>(values.size());
}

void CheckFinite(const std::vector<double>& values, const std::string& what) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw std::invalid_argument(what + "[" + std::to_string(i) + "] is not finite");
    }
  }
}

struct Wilcoxon {
  double statistic = 0.0;
  double p = std::numeric_limits<double>::quiet_NaN();
  bool exact = false;
};

// P(W+ <= w) under the null for n distinct ranks 1..n, each sign equally likely: the
// number of subsets of {1..n} with sum <= w over 2^n. The counts stay below 2^50, so the
// sums and the division by a power of two are exact in double.
double ExactSignedRankCdf(int n, int w) {
  const int max_sum = n * (n + 1) / 2;
  std::vector<uint64_t> count(max_sum + 1, 0);
  count[0] = 1;
  for (int rank = 1; rank <= n; ++rank) {
    for (int s = rank * (rank + 1) / 2; s >= rank; --s) count[s] += count[s - rank];
  }
  uint64_t below = 0;
  for (int s = 0; s <= std::min(w, max_sum); ++s) below += count[s];
  return static_cast<double>(below) / std::ldexp(1.0, n);
}

Wilcoxon SignedRankTest(const std::vector<double>& d) {
  std::vector<double> nonzero;
  for (const double v : d) {
    if (v != 0.0) nonzero.push_back(v);
  }
  Wilcoxon result;
  const int n = static_cast<int>(nonzero.size());
  if (n == 0) return result;
  std::sort(nonzero.begin(), nonzero.end(),
            [](double x, double y) { return std::abs(x) < std::abs(y); });
  double w_plus = 0.0, w_minus = 0.0, tie_term = 0.0;
  for (int i = 0; i < n;) {
    int j = i + 1;
    while (j < n && std::abs(nonzero[j]) == std::abs(nonzero[i])) ++j;
    const double rank = 0.5 * (i + 1 + j);  // average of the ranks i + 1 .. j
    for (int k = i; k < j; ++k) (nonzero[k] > 0.0 ? w_plus : w_minus) += rank;
    const double t = j - i;
    tie_term += t * t * t - t;
    i = j;
  }
  result.statistic = std::min(w_plus, w_minus);
  if (n <= kMaxExactWilcoxon && tie_term == 0.0) {
    // Without ties the ranks are integers, and so is the statistic.
    const int w = static_cast<int>(std::lround(result.statistic));
    result.p = std::min(1.0, 2.0 * ExactSignedRankCdf(n, w));
    result.exact = true;
    return result;
  }
  const double mean = n * (n + 1) / 4.0;
  const double variance = n * (n + 1) * (2.0 * n + 1) / 24.0 - tie_term / 48.0;
  const double z = (result.statistic - mean) / std::sqrt(variance);
  result.p = std::erfc(std::abs(z) / std::sqrt(2.0));
  return result;
}

}  // namespace

double Quantile(const std::vector<double>& sorted_values, double p) {
  const double h = (sorted_values.size() - 1) * p;
  const size_t lo = static_cast<size_t>(std::floor(h));
  if (lo + 1 >= sorted_values.size()) return sorted_values.back();
  return sorted_values[lo] + (h - lo) * (sorted_values[lo + 1] - sorted_values[lo]);
}

Summary Summarize(std::vector<double> values) {
  CheckFinite(values, "Summarize: value");
  Summary summary;
  summary.n = static_cast<int>(values.size());
  if (values.empty()) return summary;
  summary.mean = Mean(values);
  double squares = 0.0;
  for (const double v : values) squares += (v - summary.mean) * (v - summary.mean);
  summary.std = values.size() < 2 ? 0.0 : std::sqrt(squares / (values.size() - 1));
  std::sort(values.begin(), values.end());
  summary.median = Quantile(values, 0.5);
  summary.min = values.front();
  summary.max = values.back();
  return summary;
}

TukeyBox ComputeTukeyBox(std::vector<double> values) {
  CheckFinite(values, "ComputeTukeyBox: value");
  if (values.empty()) throw std::invalid_argument("ComputeTukeyBox: no values");
  std::sort(values.begin(), values.end());
  TukeyBox box;
  box.q1 = Quantile(values, 0.25);
  box.median = Quantile(values, 0.5);
  box.q3 = Quantile(values, 0.75);
  const double reach = 1.5 * (box.q3 - box.q1);
  box.whisker_low = box.q1;
  box.whisker_high = box.q3;
  for (const double v : values) {
    if (v < box.q1 - reach || v > box.q3 + reach) {
      box.outliers.push_back(v);
    } else {
      box.whisker_low = std::min(box.whisker_low, v);
      box.whisker_high = std::max(box.whisker_high, v);
    }
  }
  return box;
}

PairedComparison ComparePaired(const std::vector<double>& a, const std::vector<double>& b,
                               int bootstrap_resamples, uint64_t seed) {
  if (a.size() != b.size()) {
    throw std::invalid_argument("ComparePaired: a has " + std::to_string(a.size()) +
                                " values, b has " + std::to_string(b.size()));
  }
  if (bootstrap_resamples < 1) {
    throw std::invalid_argument("ComparePaired: bootstrap_resamples must be at least 1, not " +
                                std::to_string(bootstrap_resamples));
  }
  CheckFinite(a, "ComparePaired: a");
  CheckFinite(b, "ComparePaired: b");

  PairedComparison result;
  result.n = static_cast<int>(a.size());
  std::vector<double> d(a.size());
  for (size_t i = 0; i < a.size(); ++i) d[i] = b[i] - a[i];
  result.wins = static_cast<int>(std::count_if(d.begin(), d.end(), [](double v) { return v < 0; }));
  const Wilcoxon wilcoxon = SignedRankTest(d);
  result.wilcoxon_statistic = wilcoxon.statistic;
  result.wilcoxon_p = wilcoxon.p;
  result.exact = wilcoxon.exact;
  if (d.empty()) return result;

  const Summary summary = Summarize(d);
  result.mean_difference = summary.mean;
  result.median_difference = summary.median;

  // Resampled means shifted by d[0] as in Mean(), so that a constant d gives exactly it.
  const double shift = d.front();
  std::vector<double> deviation(d.size());
  for (size_t i = 0; i < d.size(); ++i) deviation[i] = d[i] - shift;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, d.size() - 1);
  std::vector<double> means(bootstrap_resamples);
  for (double& mean : means) {
    double sum = 0.0;
    for (size_t k = 0; k < d.size(); ++k) sum += deviation[pick(rng)];
    mean = shift + sum / static_cast<double>(d.size());
  }
  std::sort(means.begin(), means.end());
  // Percentiles of the resampled means interpolated as Quantile() (numpy.percentile's
  // default), e.g. h = 9999 * 0.025 = 249.975 for 10000 resamples.
  result.ci_low = Quantile(means, 0.025);
  result.ci_high = Quantile(means, 0.975);
  return result;
}

}  // namespace perch::tools
