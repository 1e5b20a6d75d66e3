#include "m4face/drive/motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace m4face::drive {
namespace {

int fp(const char* name) {
  return *fapu::feature_point_index(name);
}

// A face reduced to what the mapper reads: FAPUs, feature points, parts. Control point k
// sits on feature point k.
face::FaceModel fake_face(bool tongue) {
  face::FaceModel f;
  f.fapus.irisd = 0.01;
  f.fapus.es = 0.06;
  f.fapus.ens = 0.045;
  f.fapus.mns = 0.018;
  f.fapus.mw = 0.05;
  for (int i = 0; i < fapu::kNumFeaturePoints; ++i) {
    f.feature_points[i].present = true;
    f.feature_points[i].vertex = i;
    f.feature_points[i].position = {0.1 * i, 0.2, 0.3};
  }
  f.feature_points[fp("6.3")].position = {5, -20, 40};
  f.feature_points[fp("6.4")].position = {-5, -20, 40};
  auto add = [&](face::PartKind k) {
    face::Part p;
    p.kind = k;
    f.parts.push_back(p);
  };
  add(face::PartKind::kSkin);
  add(face::PartKind::kEyeLeft);
  add(face::PartKind::kEyeRight);
  if (tongue) add(face::PartKind::kTongue);
  return f;
}

FeaturePointControl identity_controls() {
  FeaturePointControl c{};
  for (int i = 0; i < fapu::kNumFeaturePoints; ++i) c[i] = i;
  return c;
}

struct Mapped {
  std::vector<double> d = std::vector<double>(fapu::kNumFeaturePoints * 3);
  deform::RigidMotion rigid;
};

Mapped map_one(MotionMapper& m, int fap, double value) {
  FapValues v;
  v.at(fap) = value;
  Mapped out;
  m.map(v, out.d, out.rigid);
  return out;
}

TEST(Motion, TranslationsMoveTheirFeaturePointsControlPoint) {
  face::FaceModel f = fake_face(true);
  MotionMapper m(f, identity_controls(), fapu::kNumFeaturePoints);
  Mapped a = map_one(m, 6, 200);  // stretch_l_cornerlip: 2.4 to the face's left by 200 MW
  const int c = fp("2.4");
  EXPECT_DOUBLE_EQ(a.d[c * 3 + 0], 200 * 0.05);
  EXPECT_EQ(a.d[c * 3 + 1], 0);
  double total = 0;
  for (double x : a.d) total += std::abs(x);
  EXPECT_DOUBLE_EQ(total, 10);
  // Two FAPs on one point add up: 12 raises 2.4.
  FapValues v;
  v.at(6) = 200;
  v.at(12) = -100;
  m.map(v, a.d, a.rigid);
  EXPECT_DOUBLE_EQ(a.d[c * 3 + 0], 10);
  EXPECT_DOUBLE_EQ(a.d[c * 3 + 1], -100 * 0.018);
  Mapped b = map_one(m, 38, 100);  // squeeze_r_eyebrow: 4.2 to the left, ES
  EXPECT_DOUBLE_EQ(b.d[fp("4.2") * 3 + 0], 100 * 0.06);
  Mapped e = map_one(m, 68, -100);  // pull_r_ear negative: to the left
  EXPECT_DOUBLE_EQ(e.d[fp("10.4") * 3 + 0], 100 * 0.045);
}

TEST(Motion, RigidFieldsGetPhysicalValues) {
  face::FaceModel f = fake_face(true);
  MotionMapper m(f, identity_controls(), fapu::kNumFeaturePoints);
  EXPECT_DOUBLE_EQ(map_one(m, 3, 500).rigid.jaw_open, 500 * 0.018);
  EXPECT_DOUBLE_EQ(map_one(m, 3, -500).rigid.jaw_open, 0);  // unidirectional
  EXPECT_TRUE(m.clamped_seen().test(3 - 1));
  EXPECT_DOUBLE_EQ(map_one(m, 14, 100).rigid.jaw_thrust, 100 * 0.018);
  EXPECT_DOUBLE_EQ(map_one(m, 15, 100).rigid.jaw_shift, -100 * 0.05);  // right = -x
  EXPECT_DOUBLE_EQ(map_one(m, 19, 1024).rigid.upper_lid_close[0], 1024 * 0.01);
  EXPECT_DOUBLE_EQ(map_one(m, 20, 512).rigid.upper_lid_close[1], 512 * 0.01);
  EXPECT_DOUBLE_EQ(map_one(m, 22, -100).rigid.lower_lid_close[1], -100 * 0.01);
  EXPECT_DOUBLE_EQ(map_one(m, 24, 10000).rigid.eye_yaw[1], 0.1);
  EXPECT_DOUBLE_EQ(map_one(m, 25, -10000).rigid.eye_pitch[0], -0.1);
  EXPECT_DOUBLE_EQ(map_one(m, 28, 100).rigid.eye_thrust[1], 100 * 0.06);
  EXPECT_DOUBLE_EQ(map_one(m, 48, 20000).rigid.head_pitch, 0.2);
  EXPECT_DOUBLE_EQ(map_one(m, 49, -20000).rigid.head_yaw, -0.2);
  EXPECT_DOUBLE_EQ(map_one(m, 50, 20000).rigid.head_roll, 0.2);
  // Pupil: +value x IRISD on a neutral diameter of IRISD0 / 3.
  EXPECT_NEAR(map_one(m, 29, 100).rigid.pupil_scale[0], 1 + 100 * 0.01 / (1024 * 0.01 / 3), 1e-12);
  EXPECT_DOUBLE_EQ(map_one(m, 30, -100000).rigid.pupil_scale[1], kMinPupilScale);
  EXPECT_EQ(map_one(m, 30, 100).rigid.pupil_scale[0], 1);
}

TEST(Motion, TongueRollRotatesTheBordersIntoAU) {
  face::FaceModel f = fake_face(true);
  MotionMapper m(f, identity_controls(), fapu::kNumFeaturePoints);
  const double angle = 0.5;
  Mapped a = map_one(m, 47, angle / 1e-5);
  const int l = fp("6.3"), r = fp("6.4");
  // Borders 5 units either side of the midline: both rise by 5 sin(angle), move in by
  // 5 (1 - cos(angle)).
  EXPECT_NEAR(a.d[l * 3 + 1], 5 * std::sin(angle), 1e-12);
  EXPECT_NEAR(a.d[r * 3 + 1], 5 * std::sin(angle), 1e-12);
  EXPECT_NEAR(a.d[l * 3 + 0], -5 * (1 - std::cos(angle)), 1e-12);
  EXPECT_NEAR(a.d[r * 3 + 0], 5 * (1 - std::cos(angle)), 1e-12);
  EXPECT_EQ(a.d[l * 3 + 2], 0);
  Mapped neg = map_one(m, 47, -angle / 1e-5);
  for (double x : neg.d) EXPECT_EQ(x, 0);
}

TEST(Motion, WhatTheFaceLacksIsIgnoredAndFlagged) {
  face::FaceModel f = fake_face(false);
  FeaturePointControl c = identity_controls();
  c[fp("10.1")] = -1;
  f.parts.erase(f.parts.begin() + 2);  // no right eyeball
  MotionMapper m(f, c, fapu::kNumFeaturePoints);
  for (int t = 43; t <= 47; ++t) {
    EXPECT_FALSE(m.routable(t)) << t;
    EXPECT_EQ(m.unroutable_reason(t), "the face has no tongue part");
  }
  EXPECT_FALSE(m.routable(65));
  EXPECT_EQ(m.unroutable_reason(65), "no active control point on feature point 10.1");
  EXPECT_FALSE(m.routable(24));
  EXPECT_FALSE(m.routable(30));
  EXPECT_TRUE(m.routable(23));
  Mapped a = map_one(m, 44, 300);
  for (double x : a.d) EXPECT_EQ(x, 0);
  EXPECT_TRUE(m.ignored_seen().test(44 - 1));
  EXPECT_FALSE(m.ignored_seen().test(65 - 1));
  for (int t = 3; t <= 68; ++t) {
    const bool lacking =
        (t >= 43 && t <= 47) || t == 65 || t == 24 || t == 26 || t == 28 || t == 30;
    EXPECT_EQ(m.routable(t), !lacking) << t;
  }
}

TEST(Motion, RotateIsRightHanded) {
  auto v = rotate({0, 0, 1}, {0, 1, 0}, M_PI / 2);  // yaw left: forward turns to +x
  EXPECT_NEAR(v[0], 1, 1e-12);
  EXPECT_NEAR(v[2], 0, 1e-12);
  v = rotate({0, 0, 1}, {1, 0, 0}, M_PI / 2);  // pitch down: forward turns to -y
  EXPECT_NEAR(v[1], -1, 1e-12);
}

}  // namespace
}  // namespace m4face::drive
