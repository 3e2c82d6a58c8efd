#pragma once
// A seeded, platform-independent random number generator (hoi/core/random.h's xoshiro256**,
// seeded by chained SplitMix64). Doubles are made from the top 53 bits; no std::*_distribution is used, so the
// same seed gives the same numbers with every standard library.

#include <Eigen/Core>
#include <cstdint>

#include "hoi/core/random.h"

namespace hoi::synth {

class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  // Next raw 64-bit value.
  std::uint64_t Next() { return g_.Next(); }
  // Uniform double in [0, 1).
  double Uniform();
  // Uniform double in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n) (n > 0), without modulo bias.
  int UniformInt(int n);
  // Standard normal (Box–Muller, one value per call).
  double Normal();
  // Uniformly distributed unit vector in 3-D.
  Eigen::Vector3d UnitVector();
  // A child generator with an independent stream (for per-sample seeds).
  Rng Fork(std::uint64_t salt);

 private:
  Xoshiro256StarStar g_;
};

using ::hoi::SplitMix64;

}  // namespace hoi::synth
