#include "m4face/drive/routing.h"

#include <gtest/gtest.h>

#include <cmath>

namespace m4face::drive {
namespace {

using A = std::array<double, 3>;

TEST(Routing, EveryLowLevelFapHasARouteAndAFeaturePoint) {
  const RoutingTable& t = standard_routing();
  for (int f = 3; f <= 68; ++f) {
    const Route& r = t[f - 1];
    EXPECT_EQ(r.fap, f);
    ASSERT_GE(r.feature_point, 0) << f;
    EXPECT_EQ(fapu::feature_points()[r.feature_point].name, fapu::fap(f).feature_point) << f;
    EXPECT_EQ(r.unit, fapu::fap(f).unit) << f;
    if (r.target != Target::kPupil) {
      double n = std::hypot(r.axis[0], r.axis[1], r.axis[2]);
      EXPECT_NEAR(n, 1.0, 1e-12) << f;
    }
  }
}

TEST(Routing, DirectionsAreTheFacesOwn) {
  const RoutingTable& t = standard_routing();
  EXPECT_EQ(t[3 - 1].axis, (A{0, -1, 0}));   // open_jaw: down
  EXPECT_EQ(t[5 - 1].axis, (A{0, 1, 0}));    // raise_b_midlip: up
  EXPECT_EQ(t[6 - 1].axis, (A{1, 0, 0}));    // stretch_l_cornerlip: the face's left = +x
  EXPECT_EQ(t[7 - 1].axis, (A{-1, 0, 0}));   // stretch_r_cornerlip: right = -x
  EXPECT_EQ(t[15 - 1].axis, (A{-1, 0, 0}));  // shift_jaw: right
  EXPECT_EQ(t[16 - 1].axis, (A{0, 0, 1}));   // push_b_lip: forward
  EXPECT_EQ(t[37 - 1].axis, (A{-1, 0, 0}));  // squeeze_l_eyebrow: towards the right
  EXPECT_EQ(t[38 - 1].axis, (A{1, 0, 0}));   // squeeze_r_eyebrow: towards the left
  EXPECT_EQ(t[43 - 1].axis, (A{-1, 0, 0}));  // shift_tongue_tip: right
  EXPECT_EQ(t[45 - 1].axis, (A{0, 0, 1}));   // thrust_tongue_tip: forward
  EXPECT_EQ(t[64 - 1].axis, (A{-1, 0, 0}));  // bend_nose: right
  EXPECT_EQ(t[67 - 1].axis, (A{1, 0, 0}));   // pull_l_ear: left
}

TEST(Routing, RotationsAreRightHandedAboutTheFacesAxes) {
  const RoutingTable& t = standard_routing();
  EXPECT_EQ(t[23 - 1].target, Target::kEyeYaw);
  EXPECT_EQ(t[23 - 1].axis, (A{0, 1, 0}));  // yaw left about +y: +z turns towards +x
  EXPECT_EQ(t[24 - 1].axis, (A{0, 1, 0}));  // both eyeballs: positive = left
  EXPECT_EQ(t[25 - 1].axis, (A{1, 0, 0}));  // pitch down about +x: +z turns towards -y
  EXPECT_EQ(t[48 - 1].target, Target::kHeadPitch);
  EXPECT_EQ(t[48 - 1].axis, (A{1, 0, 0}));
  EXPECT_EQ(t[49 - 1].axis, (A{0, 1, 0}));
  EXPECT_EQ(t[50 - 1].axis, (A{0, 0, 1}));  // roll right about +z: +y turns towards -x
  EXPECT_EQ(t[47 - 1].target, Target::kTongueRoll);
}

TEST(Routing, SidesAndRigidTargets) {
  const RoutingTable& t = standard_routing();
  EXPECT_EQ(t[19 - 1].target, Target::kUpperLid);
  EXPECT_EQ(t[19 - 1].side, 0);
  EXPECT_EQ(t[20 - 1].side, 1);
  EXPECT_EQ(t[21 - 1].target, Target::kLowerLid);
  EXPECT_EQ(t[22 - 1].side, 1);
  EXPECT_EQ(t[27 - 1].target, Target::kEyeThrust);
  EXPECT_EQ(t[30 - 1].target, Target::kPupil);
  EXPECT_EQ(t[30 - 1].side, 1);
  EXPECT_EQ(t[3 - 1].target, Target::kJawOpen);
  EXPECT_EQ(t[14 - 1].target, Target::kJawThrust);
  EXPECT_EQ(t[15 - 1].target, Target::kJawShift);
  for (int f : {4, 5, 6, 12, 16, 18, 31, 39, 41, 43, 46, 51, 60, 61, 64, 65, 68})
    EXPECT_EQ(t[f - 1].target, Target::kPoint) << f;
}

TEST(Routing, PhysicalAmountScalesByTheFapuAndClampsUnidirectionalNegatives) {
  fapu::Fapus u;
  u.mns = 0.5;
  u.mw = 2;
  u.irisd = 0.25;
  const RoutingTable& t = standard_routing();
  EXPECT_DOUBLE_EQ(physical_amount(t[4 - 1], 100, u), 50);
  EXPECT_DOUBLE_EQ(physical_amount(t[4 - 1], -100, u), -50);  // bidirectional
  EXPECT_DOUBLE_EQ(physical_amount(t[6 - 1], 10, u), 20);     // MW
  EXPECT_DOUBLE_EQ(physical_amount(t[3 - 1], 100, u), 50);    // open_jaw, MNS
  EXPECT_DOUBLE_EQ(physical_amount(t[3 - 1], -100, u), 0);    // unidirectional
  EXPECT_DOUBLE_EQ(physical_amount(t[14 - 1], -5, u), 0);
  EXPECT_DOUBLE_EQ(physical_amount(t[47 - 1], -5, u), 0);
  EXPECT_DOUBLE_EQ(physical_amount(t[41 - 1], -5, u), 0);
  EXPECT_DOUBLE_EQ(physical_amount(t[48 - 1], 100000, u), 1.0);  // AU = 1e-5 rad
  EXPECT_DOUBLE_EQ(physical_amount(t[19 - 1], 1024, u), 256);    // IRISD
}

TEST(Routing, FieldAxesMatchTheRigidMotionContract) {
  EXPECT_EQ(target_field_axis(Target::kJawOpen), (A{0, -1, 0}));
  EXPECT_EQ(target_field_axis(Target::kJawShift), (A{1, 0, 0}));
  EXPECT_EQ(target_field_axis(Target::kLowerLid), (A{0, 1, 0}));
  EXPECT_EQ(target_field_axis(Target::kHeadRoll), (A{0, 0, 1}));
}

}  // namespace
}  // namespace m4face::drive
