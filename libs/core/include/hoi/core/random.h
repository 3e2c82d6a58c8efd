#pragma once
// xoshiro256** (Blackman & Vigna, 2018) and SplitMix64, the mixer that seeds it: fast 64-bit
// generation whose numbers are the same on every platform and standard library (the
// std::*_distribution classes are not specified bit for bit). The one implementation of both;
// each caller seeds it its own documented way, so its streams stay what they were:
// synth::Rng chains SplitMix64 (FromChainedSplitMix64), the metrics' bootstrap uses the
// SplitMix64 sequence the generator's authors recommend (FromSplitMix64Sequence).

#include <array>
#include <cstdint>

namespace hoi {

// One SplitMix64 step: `x` plus the golden-ratio increment, mixed.
constexpr std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

class Xoshiro256StarStar {
 public:
  explicit constexpr Xoshiro256StarStar(const std::array<std::uint64_t, 4>& state) : s_(state) {}
  // State word i = SplitMix64(seed + i · increment): the SplitMix64 generator's first four outputs.
  static constexpr Xoshiro256StarStar FromSplitMix64Sequence(std::uint64_t seed) {
    std::array<std::uint64_t, 4> s{};
    for (auto& x : s) {
      x = SplitMix64(seed);
      seed += 0x9E3779B97F4A7C15ULL;
    }
    return Xoshiro256StarStar(s);
  }
  // State word 0 = SplitMix64(seed), word i + 1 = SplitMix64(word i).
  static constexpr Xoshiro256StarStar FromChainedSplitMix64(std::uint64_t seed) {
    std::array<std::uint64_t, 4> s{};
    for (auto& x : s) x = seed = SplitMix64(seed);
    return Xoshiro256StarStar(s);
  }

  // The next raw 64-bit value.
  constexpr std::uint64_t Next() {
    const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

 private:
  static constexpr std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_;
};

}  // namespace hoi
