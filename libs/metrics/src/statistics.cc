#include "hoi/metrics/statistics.h"

#include <algorithm>
#include <cmath>

#include "hoi/core/error.h"
#include "hoi/core/random.h"

namespace hoi::metrics {

namespace {

// The q-quantile with linear interpolation between order statistics (as of a sorted copy),
// by two selections instead of a sort; reorders `v`.
double Quantile(std::vector<double>& v, double q) {
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  std::nth_element(v.begin(), v.begin() + lo, v.end());
  const double a = v[lo];
  if (lo + 1 >= v.size()) return a;
  const double b = *std::min_element(v.begin() + lo + 1, v.end());
  return a + (pos - static_cast<double>(lo)) * (b - a);
}

// The bootstrap's draws: xoshiro256** seeded by the SplitMix64 sequence (hoi/core/random.h), the
// same numbers on every standard library.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : g_(Xoshiro256StarStar::FromSplitMix64Sequence(seed)) {}
  // Uniform in [0, n) by multiply-shift (bias below n / 2^64).
  std::size_t Below(std::size_t n) {
    return static_cast<std::size_t>((static_cast<unsigned __int128>(g_.Next()) * n) >> 64);
  }

 private:
  Xoshiro256StarStar g_;
};

double MedianOf(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

BootstrapResult Bootstrap(const std::vector<double>& values, int resamples, std::uint64_t seed, double level) {
  HOI_CHECK(!values.empty(), "bootstrap: no values");
  HOI_CHECK(resamples >= 1, "bootstrap: resamples must be >= 1, got {}", resamples);
  HOI_CHECK(level > 0 && level < 1, "bootstrap: level must lie in (0, 1), got {}", level);
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t n = sorted.size();
  // A resample is a count per index of the sorted values (and per block of kBlock indices): its
  // mean is summed as it is drawn, and the value at a rank is found by walking the block counts
  // and then one block's counts — O(n) per resample for the draws, O(n / kBlock + kBlock) for
  // each rank, no sort.
  constexpr std::size_t kBlock = 64;
  std::vector<std::uint32_t> counts(n), blocks((n + kBlock - 1) / kBlock);
  std::vector<double> means(resamples), medians(resamples);
  Rng rng(seed);
  const auto value_at_rank = [&](std::size_t rank) {  // 0-based rank in the resample
    std::size_t seen = 0, k = 0;
    while (seen + blocks[k] <= rank) seen += blocks[k++];
    std::size_t i = k * kBlock;
    while (seen + counts[i] <= rank) seen += counts[i++];
    return sorted[i];
  };
  const std::size_t lo_rank = (n - 1) / 2, hi_rank = n / 2;  // 0-based ranks of the middle value(s)
  for (int b = 0; b < resamples; ++b) {
    std::fill(counts.begin(), counts.end(), 0u);
    std::fill(blocks.begin(), blocks.end(), 0u);
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = rng.Below(n);
      ++counts[j];
      ++blocks[j / kBlock];
      sum += sorted[j];
    }
    means[b] = sum / static_cast<double>(n);
    medians[b] = 0.5 * (value_at_rank(lo_rank) + value_at_rank(hi_rank));
  }
  const double a = (1 - level) / 2, c = (1 + level) / 2;
  return {{Quantile(means, a), Quantile(means, c)}, {Quantile(medians, a), Quantile(medians, c)}};
}

std::uint64_t SeriesSeed(std::uint64_t seed, const std::string& method, const std::string& metric) {
  std::uint64_t h = 1469598103934665603ull ^ seed;
  auto mix = [&](const std::string& s) {
    for (unsigned char c : s) {
      h ^= c;
      h *= 1099511628211ull;
    }
    h ^= 0xff;
    h *= 1099511628211ull;
  };
  mix(method);
  mix(metric);
  return h;
}

double WilcoxonSignedRankP(const std::vector<double>& differences) {
  std::vector<double> d;
  for (double x : differences) {
    if (std::isfinite(x) && x != 0) d.push_back(x);
  }
  const std::size_t n = d.size();
  if (n == 0) return 1;
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return std::abs(d[a]) < std::abs(d[b]); });
  std::vector<double> rank(n);
  bool ties = false;
  double tie_term = 0;  // Σ (t³ − t) over tie groups
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && std::abs(d[order[j + 1]]) == std::abs(d[order[i]])) ++j;
    const double avg = 0.5 * static_cast<double>(i + j) + 1;
    for (std::size_t k = i; k <= j; ++k) rank[order[k]] = avg;
    const double t = static_cast<double>(j - i + 1);
    if (j > i) ties = true;
    tie_term += t * t * t - t;
    i = j + 1;
  }
  double w_plus = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (d[i] > 0) w_plus += rank[i];
  }
  const double total = static_cast<double>(n) * static_cast<double>(n + 1) / 2;
  if (!ties && n <= 50) {
    // Number of subsets of {1..n} with each rank sum: P(W+ = w) = count[w] / 2^n.
    const int max_sum = static_cast<int>(total);
    std::vector<double> count(max_sum + 1, 0.0);
    count[0] = 1;
    for (int r = 1; r <= static_cast<int>(n); ++r) {
      for (int w = max_sum; w >= r; --w) count[w] += count[w - r];
    }
    const int w = static_cast<int>(std::lround(w_plus));
    const int w_small = std::min(w, max_sum - w);  // symmetric distribution
    double tail = 0;
    for (int k = 0; k <= w_small; ++k) tail += count[k];
    const double p = 2 * tail / std::ldexp(1.0, static_cast<int>(n));
    return std::min(1.0, p);
  }
  const double mean = total / 2;
  const double var = static_cast<double>(n) * (n + 1) * (2 * n + 1) / 24.0 - tie_term / 48.0;
  if (!(var > 0)) return 1;
  const double z = std::max(0.0, std::abs(w_plus - mean) - 0.5) / std::sqrt(var);
  return std::min(1.0, std::erfc(z / std::sqrt(2.0)));
}

bool LowerIsBetter(const std::string& metric) {
  auto starts = [&](const char* p) { return metric.rfind(p, 0) == 0; };
  auto ends = [&](const char* s) {
    const std::size_t n = std::char_traits<char>::length(s);
    return metric.size() >= n && metric.compare(metric.size() - n, n, s) == 0;
  };
  return !(starts("iou") || starts("contact_precision") || starts("contact_recall") || starts("contact_f1") ||
           starts("contact_vertex_precision") || starts("contact_vertex_f1") || starts("recall") || ends("_auc") ||
           ends("_recall"));
}

PairedComparison ComparePaired(const std::vector<double>& a, const std::vector<double>& b, bool lower_is_better) {
  HOI_CHECK(a.size() == b.size(), "paired comparison: {} values against {}", a.size(), b.size());
  PairedComparison out;
  std::vector<double> diff;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
    const double d = a[i] - b[i];
    const double tol = 1e-12 * std::max({1.0, std::abs(a[i]), std::abs(b[i])});
    if (std::abs(d) <= tol) {
      ++out.ties;
      diff.push_back(0);
    } else {
      ((d < 0) == lower_is_better ? out.wins : out.losses)++;
      diff.push_back(d);
    }
  }
  out.pairs = static_cast<int>(diff.size());
  if (diff.empty()) return out;
  double sum = 0;
  for (double x : diff) sum += x;
  out.mean_difference = sum / static_cast<double>(diff.size());
  out.median_difference = MedianOf(diff);
  out.p_value = WilcoxonSignedRankP(diff);
  return out;
}

}  // namespace hoi::metrics
