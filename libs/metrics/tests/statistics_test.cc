// Statistics of reports (docs/metrics.md §11): bootstrap intervals at their nominal rate on
// a constructed population, determinism of the seed, the Wilcoxon signed-rank p-value against
// values computed by hand, paired wins/losses/ties and the metric directions.
#include "hoi/metrics/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace hoi::metrics {
namespace {

TEST(Bootstrap, NinetyFivePercentIntervalsContainTheTrueMeanAtAboutTheNominalRate) {
  // 400 samples of n = 60 from an exponential population (skewed; true mean 2, true median
  // 2·ln 2): the percentile intervals should contain the truth about 95 % of the time (the
  // percentile bootstrap runs a little low on skewed data at this n).
  std::mt19937_64 rng(12345);
  std::exponential_distribution<double> population(0.5);
  const int trials = 400;
  int mean_hits = 0, median_hits = 0;
  for (int t = 0; t < trials; ++t) {
    std::vector<double> v(60);
    for (double& x : v) x = population(rng);
    const BootstrapResult b = Bootstrap(v, 1000, SeriesSeed(7, "trial", std::to_string(t)));
    EXPECT_LE(b.mean.low, b.mean.high);
    mean_hits += b.mean.low <= 2.0 && 2.0 <= b.mean.high;
    median_hits += b.median.low <= 2 * std::log(2.0) && 2 * std::log(2.0) <= b.median.high;
  }
  const double mean_rate = static_cast<double>(mean_hits) / trials;
  const double median_rate = static_cast<double>(median_hits) / trials;
  EXPECT_GT(mean_rate, 0.90) << mean_rate;
  EXPECT_LT(mean_rate, 0.985) << mean_rate;
  EXPECT_GT(median_rate, 0.88) << median_rate;
  EXPECT_LT(median_rate, 0.995) << median_rate;
  // A narrower level covers less often: the rate responds to the level.
  int hits80 = 0;
  std::mt19937_64 rng2(12345);
  for (int t = 0; t < trials; ++t) {
    std::vector<double> v(60);
    for (double& x : v) x = population(rng2);
    const BootstrapResult b = Bootstrap(v, 1000, SeriesSeed(7, "trial", std::to_string(t)), 0.8);
    hits80 += b.mean.low <= 2.0 && 2.0 <= b.mean.high;
  }
  EXPECT_LT(hits80, mean_hits);
  EXPECT_GT(static_cast<double>(hits80) / trials, 0.70);
  EXPECT_LT(static_cast<double>(hits80) / trials, 0.88);
}

TEST(Bootstrap, SeededAndExactOnDegenerateInput) {
  const std::vector<double> v = {1, 4, 2, 8, 5, 7};
  const BootstrapResult a = Bootstrap(v, 500, 99), b = Bootstrap(v, 500, 99), c = Bootstrap(v, 500, 100);
  EXPECT_EQ(a.mean.low, b.mean.low);
  EXPECT_EQ(a.median.high, b.median.high);
  EXPECT_NE(a.mean.low, c.mean.low);
  const BootstrapResult one = Bootstrap({3.5}, 100, 1);
  EXPECT_EQ(one.mean.low, 3.5);
  EXPECT_EQ(one.median.high, 3.5);
  EXPECT_THROW(Bootstrap({}, 100, 1), std::exception);
  EXPECT_NE(SeriesSeed(1, "a", "bc"), SeriesSeed(1, "ab", "c"));
}

TEST(Wilcoxon, ExactAndNormalApproximationAgainstHandValues) {
  // All ten differences positive: W+ = 55, exact two-sided p = 2 / 2^10.
  std::vector<double> d;
  for (int i = 1; i <= 10; ++i) d.push_back(0.1 * i);
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP(d), 2.0 / 1024);
  // n = 5, ranks 1..5, negatives at ranks 1 and 3 → W+ = 11, min(11, 15 − 11) = 4:
  // #subsets of {1..5} with sum <= 4 = {∅, 1, 2, 3, 4, 1+2, 1+3} = 7 → p = 2·7/32.
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP({-0.1, 0.2, -0.3, 0.4, 0.5}), 14.0 / 32);
  // Zeros are dropped (Wilcoxon's convention).
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP({0, 0, 0.1, 0.2, 0.3}), 2.0 / 8);
  EXPECT_EQ(WilcoxonSignedRankP({0, 0}), 1.0);
  // Ties → normal approximation: d = {1, 1, −1, 2, 2, 2}: |d| ranks 2, 2, 2, 5, 5, 5; W+ = 19,
  // mean 10.5, var = 6·7·13/24 − (24 + 24)/48 = 21.75; z = (8.5 − 0.5)/√21.75.
  const double z = 8.0 / std::sqrt(21.75);
  EXPECT_NEAR(WilcoxonSignedRankP({1, 1, -1, 2, 2, 2}), std::erfc(z / std::sqrt(2.0)), 1e-12);
}

TEST(PairedComparison, WinsLossesTiesFollowTheMetricDirection) {
  const std::vector<double> a = {1, 2, 3, 4, NAN}, b = {2, 2, 1, 5, 1};
  const PairedComparison lower = ComparePaired(a, b, true);
  EXPECT_EQ(lower.pairs, 4);
  EXPECT_EQ(lower.wins, 2);    // 1 < 2, 4 < 5
  EXPECT_EQ(lower.losses, 1);  // 3 > 1
  EXPECT_EQ(lower.ties, 1);
  EXPECT_DOUBLE_EQ(lower.mean_difference, (-1 + 0 + 2 - 1) / 4.0);
  EXPECT_DOUBLE_EQ(lower.median_difference, -0.5);
  const PairedComparison higher = ComparePaired(a, b, false);
  EXPECT_EQ(higher.wins, 1);
  EXPECT_EQ(higher.losses, 2);
  EXPECT_TRUE(LowerIsBetter("translation_cm"));
  EXPECT_TRUE(LowerIsBetter("co2"));
  EXPECT_FALSE(LowerIsBetter("iou_object"));
  EXPECT_FALSE(LowerIsBetter("contact_f1"));
}

}  // namespace
}  // namespace hoi::metrics
