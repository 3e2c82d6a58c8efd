#include "hoi/synth/random.h"

#include <cmath>

#include "hoi/core/error.h"

namespace hoi::synth {

Rng::Rng(std::uint64_t seed) : g_(Xoshiro256StarStar::FromChainedSplitMix64(seed)) {}

double Rng::Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

int Rng::UniformInt(int n) {
  HOI_CHECK(n > 0, "Rng::UniformInt: n must be positive, got {}", n);
  const std::uint64_t un = static_cast<std::uint64_t>(n);
  const std::uint64_t limit = UINT64_MAX - UINT64_MAX % un;
  std::uint64_t v;
  do {
    v = Next();
  } while (v >= limit);
  return static_cast<int>(v % un);
}

double Rng::Normal() {
  double u1 = Uniform();
  while (u1 <= 1e-300) u1 = Uniform();
  const double u2 = Uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

Eigen::Vector3d Rng::UnitVector() {
  const double z = Uniform(-1.0, 1.0);
  const double phi = Uniform(0.0, 2.0 * M_PI);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

Rng Rng::Fork(std::uint64_t salt) { return Rng(SplitMix64(Next() ^ SplitMix64(salt))); }

}  // namespace hoi::synth
