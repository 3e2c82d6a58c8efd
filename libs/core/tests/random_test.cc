// hoi/core/random.h: the streams of both seedings are pinned (the values the metrics' bootstrap
// and synth::Rng drew before they shared this generator), so a change to the generator or a
// seeding shows here, not as shifted bootstrap intervals or a different synthetic dataset.
#include "hoi/core/random.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace hoi {
namespace {

std::vector<std::uint64_t> FirstThree(Xoshiro256StarStar g) { return {g.Next(), g.Next(), g.Next()}; }

TEST(RandomTest, SplitMix64SequenceSeedingGivesThePinnedStream) {
  EXPECT_EQ(FirstThree(Xoshiro256StarStar::FromSplitMix64Sequence(1)),
            (std::vector<std::uint64_t>{0xb3f2af6d0fc710c5ULL, 0x853b559647364ceaULL, 0x92f89756082a4514ULL}));
  EXPECT_EQ(FirstThree(Xoshiro256StarStar::FromSplitMix64Sequence(12345)),
            (std::vector<std::uint64_t>{0xbe6a36374160d49bULL, 0x214aaa0637a688c6ULL, 0xf69d16de9954d388ULL}));
}

TEST(RandomTest, ChainedSplitMix64SeedingGivesThePinnedStream) {
  EXPECT_EQ(FirstThree(Xoshiro256StarStar::FromChainedSplitMix64(1)),
            (std::vector<std::uint64_t>{0xc5883e370b0926c3ULL, 0x021b74b80f71f81cULL, 0x268df06749e5c8ceULL}));
  EXPECT_EQ(FirstThree(Xoshiro256StarStar::FromChainedSplitMix64(12345)),
            (std::vector<std::uint64_t>{0x2cf2db729a2209daULL, 0xd65cf80b902ac89fULL, 0x8aec86410d6d1626ULL}));
}

TEST(RandomTest, SplitMix64OfZeroIsTheReferenceValue) {
  // SplitMix64's first output from state 0 (Vigna's reference implementation).
  EXPECT_EQ(SplitMix64(0), 0xe220a8397b1dcdafULL);
}

}  // namespace
}  // namespace hoi
