#include "tools/study_stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace perch::tools {
namespace {

// Expects `call` to throw std::invalid_argument with exactly `message`.
template <typename Call>
void ExpectInvalid(Call call, const std::string& message) {
  try {
    call();
    ADD_FAILURE() << "no exception, expected: " << message;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(e.what(), message);
  }
}

// A fixed, irregular sample around 1 (no generator whose output depends on the library).
std::vector<double> FixedSample(int n) {
  std::vector<double> values;
  for (int i = 0; i < n; ++i) values.push_back(1.0 + std::sin(12.9898 * (i + 1)));
  return values;
}

TEST(QuantileTest, InterpolatesLinearlyBetweenClosestRanks) {
  const std::vector<double> sorted = {1, 2, 3, 4};
  EXPECT_DOUBLE_EQ(Quantile(sorted, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Quantile(sorted, 0.25), 1.75);  // h = 0.75, as numpy.quantile
  EXPECT_DOUBLE_EQ(Quantile(sorted, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile(sorted, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(Quantile({7.0}, 0.3), 7.0);
}

TEST(SummarizeTest, OddCount) {
  // Deviations from the mean 4: 0, -3, -1, -2, 6; squares sum to 50, over n - 1 = 4.
  const Summary s = Summarize({4, 1, 3, 2, 10});
  EXPECT_EQ(s.n, 5);
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(s.median, 3.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 10.0);
}

TEST(SummarizeTest, EvenCountAveragesTheMiddleValues) {
  // Deviations from 2.5: 1.5, -1.5, 0.5, -0.5; squares sum to 5, over 3.
  const Summary s = Summarize({4, 1, 3, 2});
  EXPECT_EQ(s.n, 4);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(5.0 / 3.0));
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
}

TEST(SummarizeTest, OneValueHasZeroStd) {
  const Summary s = Summarize({3.5});
  EXPECT_EQ(s.n, 1);
  EXPECT_EQ(s.mean, 3.5);
  EXPECT_EQ(s.std, 0.0);
  EXPECT_EQ(s.median, 3.5);
}

TEST(SummarizeTest, ConstantValuesHaveExactlyTheirMean) {
  // A plain sum of ten 0.1 is 0.9999999999999999.
  const Summary s = Summarize(std::vector<double>(10, 0.1));
  EXPECT_EQ(s.mean, 0.1);
  EXPECT_EQ(s.std, 0.0);
}

TEST(SummarizeTest, EmptyGivesNaN) {
  const Summary s = Summarize({});
  EXPECT_EQ(s.n, 0);
  EXPECT_TRUE(std::isnan(s.mean));
  EXPECT_TRUE(std::isnan(s.std));
  EXPECT_TRUE(std::isnan(s.median));
  EXPECT_TRUE(std::isnan(s.min));
  EXPECT_TRUE(std::isnan(s.max));
}

TEST(SummarizeTest, RefusesNonFiniteValues) {
  ExpectInvalid([] { Summarize({1.0, NAN}); }, "Summarize: value[1] is not finite");
}

TEST(TukeyBoxTest, QuartilesWhiskersAndOutliers) {
  // Q1: h = 2.25 -> 3.25; Q3: h = 6.75 -> 7.75; 1.5 IQR = 6.75, fences -3.5 and 14.5.
  const TukeyBox box = ComputeTukeyBox({100, 9, 8, 7, 6, 5, 4, 3, 2, 1});
  EXPECT_DOUBLE_EQ(box.q1, 3.25);
  EXPECT_DOUBLE_EQ(box.median, 5.5);
  EXPECT_DOUBLE_EQ(box.q3, 7.75);
  EXPECT_DOUBLE_EQ(box.whisker_low, 1.0);
  EXPECT_DOUBLE_EQ(box.whisker_high, 9.0);
  EXPECT_EQ(box.outliers, std::vector<double>({100.0}));
}

TEST(TukeyBoxTest, WhiskerNeverEndsInsideTheBox) {
  // Q1 = 7.5, Q3 = 10, lower fence 3.75: 0 is an outlier and the lowest value within the
  // fences (10) lies above Q1, so the whisker stops at Q1 as matplotlib's does.
  const TukeyBox box = ComputeTukeyBox({0, 10, 10, 10});
  EXPECT_DOUBLE_EQ(box.q1, 7.5);
  EXPECT_DOUBLE_EQ(box.whisker_low, 7.5);
  EXPECT_DOUBLE_EQ(box.whisker_high, 10.0);
  EXPECT_EQ(box.outliers, std::vector<double>({0.0}));
}

TEST(ComparePairedTest, WilcoxonExactOnDarwinsData) {
  // scipy.stats.wilcoxon(d) in the scipy documentation: statistic 24, p 0.041259765625.
  const std::vector<double> d = {6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75};
  const PairedComparison c = ComparePaired(std::vector<double>(d.size(), 0.0), d);
  EXPECT_EQ(c.n, 15);
  EXPECT_EQ(c.wilcoxon_statistic, 24.0);  // W- = ranks of -48 and -67 = 10 + 14
  EXPECT_NEAR(c.wilcoxon_p, 0.041259765625, 1e-12);
  EXPECT_TRUE(c.exact);
  EXPECT_EQ(c.wins, 2);
}

TEST(ComparePairedTest, WilcoxonExactSmallCases) {
  // d = 1, 2, 3: W = 0; only the empty subset of {1, 2, 3} sums to 0: p = 2 / 8.
  const PairedComparison all_worse = ComparePaired({0, 0, 0}, {1, 2, 3});
  EXPECT_EQ(all_worse.wilcoxon_statistic, 0.0);
  EXPECT_DOUBLE_EQ(all_worse.wilcoxon_p, 0.25);
  EXPECT_EQ(all_worse.wins, 0);
  // d = 1, -2, 3, -4: W = min(4, 6) = 4; 7 of the 16 subsets of {1..4} sum to <= 4.
  const PairedComparison mixed = ComparePaired({0, 0, 0, 0}, {1, -2, 3, -4});
  EXPECT_EQ(mixed.wilcoxon_statistic, 4.0);
  EXPECT_DOUBLE_EQ(mixed.wilcoxon_p, 0.875);
  // d = 1, -2: W = 1, P(W <= 1) = 2 / 4; twice that is capped at 1.
  EXPECT_EQ(ComparePaired({0, 0}, {1, -2}).wilcoxon_p, 1.0);
}

TEST(ComparePairedTest, WilcoxonNormalApproximationWithTies) {
  // d = 1, -2, 2, 3, 3, 3, -4, 5; |d| ranks: 1 -> 1, 2 2 -> 2.5, 3 3 3 -> 5, 4 -> 7, 5 -> 8.
  // W- = 2.5 + 7 = 9.5, W+ = 1 + 2.5 + 3 * 5 + 8 = 26.5 (sum 36 = 8 * 9 / 2), W = 9.5.
  // mean = 8 * 9 / 4 = 18; variance = 8 * 9 * 17 / 24 - ((2^3 - 2) + (3^3 - 3)) / 48
  //      = 51 - 30 / 48 = 50.375; z = (9.5 - 18) / sqrt(50.375) = -1.1975989212497897;
  // p = erfc(|z| / sqrt 2) = 0.23107319627794864.
  const std::vector<double> d = {1, -2, 2, 3, 3, 3, -4, 5};
  const PairedComparison c = ComparePaired(std::vector<double>(d.size(), 0.0), d);
  EXPECT_FALSE(c.exact);
  EXPECT_EQ(c.wilcoxon_statistic, 9.5);
  EXPECT_NEAR(c.wilcoxon_p, 0.23107319627794864, 1e-12);
  EXPECT_NEAR(c.wilcoxon_p, std::erfc(8.5 / std::sqrt(50.375) / std::sqrt(2.0)), 1e-15);
}

TEST(ComparePairedTest, WilcoxonExactUpToFiftyNonzeroDifferences) {
  std::vector<double> a, b;
  for (int i = 1; i <= 51; ++i) {
    a.push_back(0.0);
    b.push_back(i % 3 == 0 ? -i : i);
  }
  EXPECT_FALSE(ComparePaired(a, b).exact);
  a.pop_back();
  b.pop_back();
  EXPECT_TRUE(ComparePaired(a, b).exact);
  a.push_back(5.0);  // a zero difference: still 50 nonzero ones
  b.push_back(5.0);
  EXPECT_TRUE(ComparePaired(a, b).exact);
}

TEST(ComparePairedTest, ZeroDifferencesAreDropped) {
  // The tied case above with two zero differences added: same statistic and p-value.
  const std::vector<double> d = {0, 1, -2, 2, 3, 0, 3, 3, -4, 5};
  const PairedComparison c = ComparePaired(std::vector<double>(d.size(), 0.0), d);
  EXPECT_EQ(c.n, 10);
  EXPECT_EQ(c.wilcoxon_statistic, 9.5);
  EXPECT_NEAR(c.wilcoxon_p, 0.23107319627794864, 1e-12);
  // Darwin's data with zeros: exact on the 15 nonzero differences.
  const PairedComparison darwin =
      ComparePaired(std::vector<double>(17, 1.0),
                    {7, 9, 15, 1, 17, 24, 25, 29, 30, 42, -47, 50, 57, 61, -66, 1, 76});
  EXPECT_TRUE(darwin.exact);
  EXPECT_EQ(darwin.wilcoxon_statistic, 24.0);
  EXPECT_NEAR(darwin.wilcoxon_p, 0.041259765625, 1e-12);
}

TEST(ComparePairedTest, AllZeroDifferencesHaveNoPValue) {
  const PairedComparison c = ComparePaired({1, 2, 3}, {1, 2, 3});
  EXPECT_EQ(c.n, 3);
  EXPECT_EQ(c.wilcoxon_statistic, 0.0);
  EXPECT_TRUE(std::isnan(c.wilcoxon_p));
  EXPECT_FALSE(c.exact);
  EXPECT_EQ(c.wins, 0);
  EXPECT_EQ(c.mean_difference, 0.0);
  EXPECT_EQ(c.ci_low, 0.0);
  EXPECT_EQ(c.ci_high, 0.0);
}

TEST(ComparePairedTest, MeanMedianAndWins) {
  const PairedComparison c = ComparePaired({1, 2, 3, 4}, {0.5, 2.5, 1, 4});
  // d = -0.5, 0.5, -2, 0
  EXPECT_DOUBLE_EQ(c.mean_difference, -0.5);
  EXPECT_DOUBLE_EQ(c.median_difference, -0.25);
  EXPECT_EQ(c.wins, 2);
}

TEST(ComparePairedTest, BootstrapIsDeterministicPerSeed) {
  const std::vector<double> a(30, 0.0);
  const std::vector<double> b = FixedSample(30);
  const PairedComparison first = ComparePaired(a, b, 2000, 42);
  const PairedComparison again = ComparePaired(a, b, 2000, 42);
  EXPECT_EQ(first.ci_low, again.ci_low);
  EXPECT_EQ(first.ci_high, again.ci_high);
  const PairedComparison other = ComparePaired(a, b, 2000, 43);
  EXPECT_NE(first.ci_low, other.ci_low);
}

TEST(ComparePairedTest, BootstrapIntervalContainsTheMean) {
  const PairedComparison c = ComparePaired(std::vector<double>(30, 0.0), FixedSample(30));
  EXPECT_LT(c.ci_low, c.mean_difference);
  EXPECT_GT(c.ci_high, c.mean_difference);
}

TEST(ComparePairedTest, ConstantDifferenceGivesThatConstant) {
  const PairedComparison c = ComparePaired(std::vector<double>(10, 0.0), std::vector(10, 0.1));
  EXPECT_EQ(c.mean_difference, 0.1);
  EXPECT_EQ(c.ci_low, 0.1);
  EXPECT_EQ(c.ci_high, 0.1);
  const PairedComparison single = ComparePaired({2.0}, {1.25});
  EXPECT_EQ(single.ci_low, -0.75);
  EXPECT_EQ(single.ci_high, -0.75);
}

TEST(ComparePairedTest, BootstrapIntervalNarrowsWithMoreFlights) {
  const auto width = [](int n) {
    const PairedComparison c = ComparePaired(std::vector<double>(n, 0.0), FixedSample(n));
    return c.ci_high - c.ci_low;
  };
  const double width_10 = width(10);
  const double width_200 = width(200);
  EXPECT_LT(width_200, 0.5 * width_10);  // about sqrt(20) = 4.5 times narrower
  // The resampled mean is about normal with the population std over sqrt(n).
  const Summary s = Summarize(FixedSample(200));
  const double expected = 2.0 * 1.959964 * s.std * std::sqrt(199.0 / 200.0) / std::sqrt(200.0);
  EXPECT_NEAR(width_200, expected, 0.1 * expected);
}

TEST(ComparePairedTest, RefusesBadInput) {
  ExpectInvalid([] { ComparePaired({1, 2}, {1}); }, "ComparePaired: a has 2 values, b has 1");
  ExpectInvalid([] { ComparePaired({1, 2}, {1, INFINITY}); }, "ComparePaired: b[1] is not finite");
  ExpectInvalid([] { ComparePaired({NAN}, {1}); }, "ComparePaired: a[0] is not finite");
  ExpectInvalid([] { ComparePaired({1}, {1}, 0); },
                "ComparePaired: bootstrap_resamples must be at least 1, not 0");
}

}  // namespace
}  // namespace perch::tools
