#include "m4face/drive/resolver.h"

#include <gtest/gtest.h>

namespace m4face::drive {
namespace {

using codec::FapFrame;
using codec::FapMask;

TEST(Resolver, HoldsUntransmittedFapsByDefault) {
  ResolveSettings s;
  s.fill_absent = false;
  FapResolver r(s);
  FapFrame a;
  a.set(4, 100);
  a.set(31, -50);
  FapValues out;
  r.resolve(a, out);
  EXPECT_EQ(out.get(4), 100);
  EXPECT_EQ(out.get(31), -50);
  FapFrame b;
  b.set(4, 20);
  r.resolve(b, out);
  EXPECT_EQ(out.get(4), 20);
  EXPECT_EQ(out.get(31), -50);  // held
  r.reset();
  r.resolve(FapFrame{}, out);
  EXPECT_EQ(out, FapValues{});
}

TEST(Resolver, AbsentFapsAreFilledFromTransmittedCounterpartsFirst) {
  FapResolver r;
  FapFrame a;
  a.set(51, 100);  // outer upper midlip only (as VREng writes)
  a.set(31, -50);  // left inner brow only
  FapValues out;
  r.resolve(a, out);
  EXPECT_EQ(out.get(4), 100);   // inner from outer
  EXPECT_EQ(out.get(32), -50);  // right from left
  FapFrame b;
  b.set(4, 20);
  r.resolve(b, out);
  EXPECT_EQ(out.get(51), 20);   // outer from inner, this frame
  EXPECT_EQ(out.get(31), -50);  // held
  EXPECT_EQ(out.get(32), -50);  // held (it was filled, so it counts as transmitted)
}

TEST(Resolver, ReturnsToNeutralWhenAsked) {
  ResolveSettings s;
  s.untransmitted = Untransmitted::kNeutral;
  FapResolver r(s);
  FapFrame a;
  a.set(4, 100);
  a.viseme = {10, 0, 63, false};
  a.mask[0] = FapMask::kPresent;
  FapValues out;
  r.resolve(a, out);
  EXPECT_GT(out.get(3), 0);
  r.resolve(FapFrame{}, out);
  EXPECT_EQ(out, FapValues{});
}

TEST(Resolver, InterpolatesFromLeftRightThenLipCounterparts) {
  FapResolver r;
  FapFrame f;
  f.set(6, 70);                            // stretch_l_cornerlip
  f.mask[7 - 1] = FapMask::kInterpolate;   // stretch_r_cornerlip <- 6
  f.set(51, 33);                           // lower_t_midlip_o
  f.mask[4 - 1] = FapMask::kInterpolate;   // lower_t_midlip <- 51 (no L/R pair)
  f.set(12, 15);                           // raise_l_cornerlip
  f.mask[59 - 1] = FapMask::kInterpolate;  // raise_l_cornerlip_o <- 12 (inner -> outer)
  f.mask[13 - 1] = FapMask::kInterpolate;  // raise_r_cornerlip <- 12 (L/R)
  f.mask[31 - 1] = FapMask::kInterpolate;  // no counterpart transmitted: held (0)
  FapValues out;
  r.resolve(f, out);
  EXPECT_EQ(out.get(7), 70);
  EXPECT_EQ(out.get(4), 33);
  EXPECT_EQ(out.get(59), 15);
  EXPECT_EQ(out.get(13), 15);
  EXPECT_EQ(out.get(31), 0);

  // L/R comes before inner/outer; outer -> inner corner raises are copied too (13 from
  // 60 directly, or from 59 after its L/R fill).
  FapFrame g;
  g.set(60, 9);
  g.mask[59 - 1] = FapMask::kInterpolate;
  g.mask[13 - 1] = FapMask::kInterpolate;
  r.reset();
  r.resolve(g, out);
  EXPECT_EQ(out.get(59), 9);
  EXPECT_EQ(out.get(13), 9);
}

TEST(Resolver, HighLevelFirstThenLowLevelAddedOnTop) {
  const HighLevelTable& t = HighLevelTable::standard();
  FapResolver r;
  FapFrame f;
  f.mask[0] = FapMask::kPresent;
  f.viseme = {10, 0, 63, false};
  f.mask[1] = FapMask::kPresent;
  f.expression = {1, 63, 0, 0, false, false};
  f.set(3, 50);
  FapValues out;
  r.resolve(f, out);
  EXPECT_DOUBLE_EQ(out.get(3), t.visemes[10].get(3) + t.expressions[1].get(3) + 50);
  EXPECT_DOUBLE_EQ(out.get(6), t.visemes[10].get(6) + t.expressions[1].get(6));
  EXPECT_EQ(out.value[0], 0);
  EXPECT_EQ(out.value[1], 0);
  // The viseme is held while FAP 1 is not transmitted (hold policy).
  r.resolve(FapFrame{}, out);
  EXPECT_DOUBLE_EQ(out.get(3), t.visemes[10].get(3) + t.expressions[1].get(3) + 50);
  EXPECT_FALSE(r.clamped_high_level());
  FapFrame bad;
  bad.mask[0] = FapMask::kPresent;
  bad.viseme = {40, 0, 63, false};
  r.resolve(bad, out);
  EXPECT_TRUE(r.clamped_high_level());
}

TEST(Resolver, Lerp) {
  FapValues a, b, out;
  a.at(5) = 10;
  b.at(5) = 30;
  b.at(48) = -100;
  lerp(a, b, 0.25, out);
  EXPECT_DOUBLE_EQ(out.get(5), 15);
  EXPECT_DOUBLE_EQ(out.get(48), -25);
}

}  // namespace
}  // namespace m4face::drive
