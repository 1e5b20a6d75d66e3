// The muscle model alone (muscles.h): Waters' linear muscle, the sphincter, the default set.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "m4face/face/vec3.h"
#include "muscle_fixture.h"

namespace m4face::drive {
namespace {

using face::norm;
using testing::default_head;
using testing::MuscleFace;

Muscle straight() {
  Muscle m;
  m.name = "m";
  m.attachment = {0, 0, 0};
  m.insertion = {1, 0, 0};
  m.zone_angle_deg = 30;
  m.falloff_start = 1;
  m.falloff_finish = 1.5;
  return m;
}

TEST(MuscleModel, ZeroContractionMovesNothing) {
  const Muscle m = straight();
  for (double x : {0.2, 0.5, 1.0, 1.2}) EXPECT_EQ(norm(muscle_displacement(m, 0, {x, 0.05, 0})), 0);
}

TEST(MuscleModel, PullsTheInsertionTowardsTheAttachment) {
  const Muscle m = straight();
  const Vec3 d = muscle_displacement(m, 1, m.insertion);
  // At the insertion dA = dF = 1: the point moves kStrain of the way to O.
  EXPECT_NEAR(d[0], -kStrain, 1e-12);
  EXPECT_NEAR(d[1], 0, 1e-12);
  EXPECT_NEAR(d[2], 0, 1e-12);
  // Twice the contraction, twice the motion (below the strain cap).
  EXPECT_NEAR(muscle_displacement(m, 2, m.insertion)[0], -2 * kStrain, 1e-12);
  // Capped: never past kMaxStrain of the way.
  EXPECT_NEAR(muscle_displacement(m, kMaxContraction * 10, m.insertion)[0], -kMaxStrain, 1e-12);
}

TEST(MuscleModel, WatersFallOffs) {
  const Muscle m = straight();
  // Radial: cos((1 - D/Rs) pi/2) inside Rs, cos((D-Rs)/(Rf-Rs) pi/2) between Rs and Rf.
  const double d05 = -muscle_displacement(m, 1, {0.5, 0, 0})[0] / (kStrain * 0.5);
  EXPECT_NEAR(d05, std::cos(0.5 * std::numbers::pi / 2), 1e-12);
  const double d125 = -muscle_displacement(m, 1, {1.25, 0, 0})[0] / (kStrain * 1.25);
  EXPECT_NEAR(d125, std::cos(0.5 * std::numbers::pi / 2), 1e-12);
  // Angular: (cos b - cos a) / (1 - cos a).
  const double b = 15 * std::numbers::pi / 180;
  const Vec3 p = {std::cos(b), std::sin(b), 0};
  const Vec3 d = muscle_displacement(m, 1, p);
  const double ca = std::cos(30 * std::numbers::pi / 180);
  EXPECT_NEAR(norm(d) / kStrain, (std::cos(b) - ca) / (1 - ca), 1e-12);
}

TEST(MuscleModel, NothingOutsideTheZone) {
  const Muscle m = straight();
  EXPECT_EQ(norm(muscle_displacement(m, 1, {1.6, 0, 0})), 0);    // beyond Rf
  EXPECT_EQ(norm(muscle_displacement(m, 1, {-0.5, 0, 0})), 0);   // behind O
  EXPECT_EQ(norm(muscle_displacement(m, 1, {0.5, 0.5, 0})), 0);  // 45 degrees > alpha
  EXPECT_FALSE(in_muscle_zone(m, {0.5, 0.5, 0}));
  EXPECT_TRUE(in_muscle_zone(m, {0.5, 0.1, 0}));
}

TEST(MuscleModel, MirroredMuscleMirroredMotion) {
  Muscle l = straight();
  l.attachment = {0.3, 0.2, -0.1};
  l.insertion = {0.9, -0.4, 0.3};
  Muscle r = l;
  r.attachment[0] = -r.attachment[0];
  r.insertion[0] = -r.insertion[0];
  for (const Vec3& p : {Vec3{0.7, -0.2, 0.2}, Vec3{0.85, -0.45, 0.25}, Vec3{0.5, 0, 0}}) {
    const Vec3 a = muscle_displacement(l, 0.8, p);
    const Vec3 b = muscle_displacement(r, 0.8, {-p[0], p[1], p[2]});
    EXPECT_DOUBLE_EQ(a[0], -b[0]);
    EXPECT_DOUBLE_EQ(a[1], b[1]);
    EXPECT_DOUBLE_EQ(a[2], b[2]);
  }
}

TEST(MuscleModel, SphincterDrawsInAndPurses) {
  Muscle s;
  s.name = "s";
  s.kind = MuscleKind::kSphincter;
  s.attachment = s.insertion = {0, 0, 0};
  s.semi_axes = {2, 1, 1};
  s.falloff_start = 0.5;
  s.falloff_finish = 1;
  s.purse = 0.1;
  ASSERT_TRUE(validate_muscle(s).ok());
  const Vec3 corner = muscle_displacement(s, 1, {0.8, 0, 0});
  EXPECT_LT(corner[0], 0);  // towards the centre
  EXPECT_GT(corner[2], 0);  // forward
  const Vec3 other = muscle_displacement(s, 1, {-0.8, 0, 0});
  EXPECT_DOUBLE_EQ(other[0], -corner[0]);
  const Vec3 top = muscle_displacement(s, 1, {0, 0.4, 0});
  EXPECT_LT(top[1], 0);
  EXPECT_EQ(norm(muscle_displacement(s, 1, {2.1, 0, 0})), 0);  // outside the ellipsoid
}

TEST(MuscleModel, ValidationNamesTheProblem) {
  Muscle m = straight();
  m.zone_angle_deg = 180;
  EXPECT_NE(validate_muscle(m).error().message.find("zone angle"), std::string::npos);
  m = straight();
  m.falloff_start = 2;
  EXPECT_NE(validate_muscle(m).error().message.find("Rs < Rf"), std::string::npos);
  m = straight();
  m.insertion = m.attachment;
  EXPECT_NE(validate_muscle(m).error().message.find("attachment equals the insertion"),
            std::string::npos);
  m = straight();
  m.tension = -1;
  EXPECT_FALSE(validate_muscle(m).ok());
}

TEST(DefaultMuscleSet, HasWatersMusclesAndTheRest) {
  MuscleFace& p = testing::procedural();
  ASSERT_TRUE(p.error.empty()) << p.error;
  for (const char* n :
       {"Zygomatic_Major", "Angular_Depressor", "Frontalis_Inner", "Frontalis_Major",
        "Frontalis_Outer", "Labi_Nasi", "Inner_Labi_Nasi", "Lateral_Corigator",
        "Secondary_Frontalis", "Risorius", "Depressor_Labii_Inferioris", "Mentalis",
        "Levator_Labii_Superioris", "Orbicularis_Oculi"})
    for (const char* side : {"Left_", "Right_"})
      EXPECT_GE(p.set.find(std::string(side) + n), 0) << side << n;
  EXPECT_GE(p.set.find("Orbicularis_Oris"), 0);
  EXPECT_GE(p.set.find("jaw"), 0);  // case-insensitive
  for (const Muscle& m : p.set.muscles) {
    EXPECT_TRUE(validate_muscle(m).ok()) << m.name;
    // Left_ muscles act on the face's own left, +x.
    if (m.kind != MuscleKind::kJaw && m.name.rfind("Left_", 0) == 0) {
      EXPECT_GT(m.insertion[0], 0) << m.name;
    }
    if (m.kind != MuscleKind::kJaw && m.name.rfind("Right_", 0) == 0) {
      EXPECT_LT(m.insertion[0], 0) << m.name;
    }
  }
}

TEST(DefaultMuscleSet, LinearMusclesPullTheirInsertionOnTheDefaultHead) {
  MuscleFace* h = default_head();
  if (!h) GTEST_SKIP() << "the default head is not built";
  ASSERT_TRUE(h->error.empty()) << h->error;
  for (const Muscle& m : h->set.muscles) {
    if (m.kind != MuscleKind::kLinear) continue;
    const Vec3 d = muscle_displacement(m, 1, m.insertion);
    const Vec3 to_o = {m.attachment[0] - m.insertion[0], m.attachment[1] - m.insertion[1],
                       m.attachment[2] - m.insertion[2]};
    const double cosang =
        (d[0] * to_o[0] + d[1] * to_o[1] + d[2] * to_o[2]) / (norm(d) * norm(to_o));
    EXPECT_NEAR(cosang, 1, 1e-9) << m.name;
    EXPECT_NEAR(norm(d), kStrain * norm(to_o), 1e-9) << m.name;
  }
}

TEST(DefaultMuscleSet, MissingFeaturePointIsNamed) {
  face::FaceModel f = face::make_procedural_head();
  f.feature_points[static_cast<size_t>(*fapu::feature_point_index("5.3"))].present = false;
  auto s = default_muscle_set(f);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("5.3"), std::string::npos);
}

TEST(BuiltinExpressions, SixWithFapNumbers) {
  const MuscleExpressions& e = builtin_expressions();
  ASSERT_EQ(e.expressions.size(), 6u);
  EXPECT_EQ(fap_expression_number("Happiness"), 1);
  EXPECT_EQ(fap_expression_number("sadness"), 2);
  EXPECT_EQ(fap_expression_number("anger"), 3);
  EXPECT_EQ(fap_expression_number("fear"), 4);
  EXPECT_EQ(fap_expression_number("disgust"), 5);
  EXPECT_EQ(fap_expression_number("SURPRISE"), 6);
  MuscleFace& p = testing::procedural();
  for (const MuscleExpression& x : e.expressions) {
    std::vector<double> c(p.set.size(), 0.0);
    EXPECT_TRUE(add_muscle_expression(p.set, x, 1, c).ok()) << x.name;
  }
}

}  // namespace
}  // namespace m4face::drive
