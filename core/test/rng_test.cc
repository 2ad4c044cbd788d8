#include "core/rng.h"

#include <gtest/gtest.h>

namespace horti {
namespace {

TEST(RngTest, SameSeedSameSequence) {
  Rng a(42), b(42);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.NextU64(), b.NextU64());
}

TEST(RngTest, KnownFirstValueIsStableAcrossPlatforms) {
  // SplitMix64 reference value for seed 0: any change here changes every generated scene.
  Rng rng(0);
  EXPECT_EQ(rng.NextU64(), 0xE220A8397B1DCDAFULL);
}

TEST(RngTest, DerivedStreamsDiffer) {
  Rng a = Rng::Derive(7, "plant/1");
  Rng b = Rng::Derive(7, "plant/2");
  EXPECT_NE(a.NextU64(), b.NextU64());
}

TEST(RngTest, RangesAreRespected) {
  Rng rng(3);
  for (int i = 0; i < 1000; ++i) {
    const double u = rng.Uniform(-2.0, 3.0);
    EXPECT_GE(u, -2.0);
    EXPECT_LT(u, 3.0);
    const int k = rng.UniformInt(1, 3);
    EXPECT_GE(k, 1);
    EXPECT_LE(k, 3);
  }
}

}  // namespace
}  // namespace horti
