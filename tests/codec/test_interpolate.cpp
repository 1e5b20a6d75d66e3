// Default rules for untransmitted FAPs (spec §7.1).
#include <gtest/gtest.h>

#include "m4face/codec/interpolate.h"

namespace m4face::codec {
namespace {

FapFrame all(FapMask m) {
  FapFrame f;
  f.mask.fill(m);
  return f;
}

TEST(Interpolate, LeftRightCopyBothWaysForEveryPair) {
  int pairs = 0;
  for (int a = 3; a <= 68; ++a) {
    const int b = fapu::lr_counterpart(a);
    if (b == 0) continue;
    ++pairs;
    FapFrame f = all(FapMask::kAbsent);
    f.set(a, 100 + a);
    f.mask[static_cast<size_t>(b - 1)] = FapMask::kInterpolate;
    EXPECT_EQ(interpolate_faps(f, {false, true, false}), 1) << a;
    EXPECT_TRUE(f.has(b)) << b;
    EXPECT_EQ(f.get(b), 100 + a) << b;
  }
  EXPECT_EQ(pairs, 46);
}

TEST(Interpolate, AbsentFapsOnlyWithTheOption) {
  FapFrame f = all(FapMask::kAbsent);
  f.set(6, 40);
  FapFrame g = f;
  EXPECT_EQ(interpolate_faps(f), 0);
  EXPECT_EQ(f, g);
  // 6 -> 7 (L/R), 6 -> 53 (lips), then 7 -> 54 (lips, from the copied value).
  EXPECT_EQ(interpolate_faps(f, {true, true, true}), 3);
  for (int x : {6, 7, 53, 54}) {
    EXPECT_TRUE(f.has(x)) << x;
    EXPECT_EQ(f.get(x), 40) << x;
  }
  for (int x = 1; x <= 68; ++x)
    if (x != 6 && x != 7 && x != 53 && x != 54) {
      EXPECT_FALSE(f.has(x)) << x;
    }
}

// Every inner/outer pair fills both ways (the standard's recommendation; Xface leaves out
// 59 -> 12 and 60 -> 13).
TEST(Interpolate, LipRulesFillBothWays) {
  const int both[][2] = {{4, 51},  {5, 52}, {8, 55}, {9, 56},  {10, 57},
                         {11, 58}, {6, 53}, {7, 54}, {12, 59}, {13, 60}};
  for (auto [inner, outer] : both) {
    for (int dir = 0; dir < 2; ++dir) {
      const int from = dir ? outer : inner, to = dir ? inner : outer;
      FapFrame f = all(FapMask::kAbsent);
      f.set(from, -7);
      f.mask[static_cast<size_t>(to - 1)] = FapMask::kInterpolate;
      EXPECT_EQ(interpolate_faps(f, {false, false, true}), 1) << from << "->" << to;
      EXPECT_EQ(f.get(to), -7);
    }
  }
}

TEST(Interpolate, LeftRightBeforeLips) {
  FapFrame f = all(FapMask::kAbsent);
  f.set(6, 10);   // L/R source for 7
  f.set(54, 20);  // lip source for 7
  f.mask[6] = FapMask::kInterpolate;
  EXPECT_EQ(interpolate_faps(f), 1);
  EXPECT_EQ(f.get(7), 10);
}

TEST(Interpolate, NeverOverwritesOrInvents) {
  FapFrame f = all(FapMask::kInterpolate);
  EXPECT_EQ(interpolate_faps(f, {true, true, true}), 0);  // nothing present: nothing to copy
  FapFrame g = all(FapMask::kAbsent);
  g.set(6, 1);
  g.set(7, 2);
  g.set(3, 5);
  g.mask[0] = FapMask::kInterpolate;
  FapFrame before = g;
  EXPECT_EQ(interpolate_faps(g, {true, true, false}), 0);
  EXPECT_EQ(g, before);
}

TEST(Interpolate, RulesCanBeTurnedOff) {
  FapFrame f = all(FapMask::kInterpolate);
  f.set(19, 5);
  f.set(4, 8);
  EXPECT_EQ(interpolate_faps(f, {false, false, false}), 0);
  EXPECT_EQ(interpolate_faps(f, {false, false, true}), 1);  // 51 only
  EXPECT_TRUE(f.has(51));
  EXPECT_FALSE(f.has(20));
  EXPECT_EQ(interpolate_faps(f, {false, true, false}), 1);  // 20
  EXPECT_EQ(f.get(20), 5);
}

}  // namespace
}  // namespace m4face::codec
