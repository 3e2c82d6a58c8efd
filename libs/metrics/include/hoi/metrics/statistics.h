#pragma once
// Statistics for reports (docs/metrics.md §11): seeded percentile-bootstrap confidence
// intervals of the mean and the median, paired comparisons of two methods (wins, losses,
// ties) with the Wilcoxon signed-rank test, and which direction of each metric is better.

#include <cstdint>
#include <string>
#include <vector>

namespace hoi::metrics {

struct Interval {
  double low = 0, high = 0;
};

struct BootstrapResult {
  Interval mean;    // percentile interval of the resampled means
  Interval median;  // of the resampled medians (even count: mean of the two middle values)
};

// Percentile bootstrap: `resamples` samples of size n drawn with replacement (xoshiro256**
// seeded with `seed` through splitmix64); the interval holds the central `level` of the resampled statistics
// (quantiles (1−level)/2 and (1+level)/2, linear interpolation). Same input and seed give the
// same interval. Needs at least one value; non-finite values are the caller's to drop.
BootstrapResult Bootstrap(const std::vector<double>& values, int resamples, std::uint64_t seed, double level = 0.95);

// Seed for one (method, metric) series: FNV-1a of the names mixed with `seed`, so an interval
// does not depend on which other series a run has.
std::uint64_t SeriesSeed(std::uint64_t seed, const std::string& method, const std::string& metric);

// Two-sided p-value of the Wilcoxon signed-rank test of paired differences d (zeros dropped,
// Wilcoxon's convention; tied |d| get average ranks): exact (the null distribution of W+ by
// dynamic programming) for up to 50 non-zero differences without ties, else the normal
// approximation with tie correction and continuity correction 0.5. 1 when every d is 0.
double WilcoxonSignedRankP(const std::vector<double>& differences);

// False for metrics where higher is better (IoUs, contact precision/recall/F1, recalls, AUCs).
bool LowerIsBetter(const std::string& metric);

struct PairedComparison {
  int pairs = 0;                       // samples with a finite value for both methods
  int wins = 0, losses = 0, ties = 0;  // A better / worse / equal (|a − b| <= 1e-12·max(1,|a|,|b|))
  double mean_difference = 0;          // mean of a − b
  double median_difference = 0;        // median of a − b
  double p_value = 1;                  // WilcoxonSignedRankP of a − b
};

// a[i], b[i]: the two methods' values of sample i (same order, same length; NaN where a method
// has no value — the pair is skipped).
PairedComparison ComparePaired(const std::vector<double>& a, const std::vector<double>& b, bool lower_is_better);

}  // namespace hoi::metrics
