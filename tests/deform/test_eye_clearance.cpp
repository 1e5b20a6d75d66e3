// The eye clearance (eye_clearance.h, issue 16): skin never goes into an eyeball. On the
// procedural head a cheek lift (lift_l_cheek, FAP 41, moves feature point 5.3 up) carries
// the skin under the left eye into the eyeball (measured without the rule: 3.4 mm at the
// range limit 600 ENS); with it, skin outside the eyeball at rest stays outside it by the
// margin, the ramp up to the limit stays smooth, and the fast path matches the reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <unistd.h>

#include "eye_clearance.h"
#include "m4face/fapu/tables.h"
#include "rigid.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

TEST(EyeClearanceRule, CarriedDistanceIsC1MonotoneAndNeverBelowTheFloor) {
  const double t = 10, w = 0.5;
  EXPECT_EQ(EyeClearance::carried_distance(12, t, w), 12);  // beyond the threshold: as is
  EXPECT_EQ(EyeClearance::carried_distance(t, t, w), t);
  EXPECT_DOUBLE_EQ(EyeClearance::carried_distance(t - 2 * w, t, w), t - w);
  EXPECT_DOUBLE_EQ(EyeClearance::carried_distance(0, t, w), t - w);  // deep: on the floor
  const double h = 1e-6;
  // Slope 1 at the threshold, 0 at the bottom of the ramp: C1 at both joints.
  EXPECT_NEAR(
      (EyeClearance::carried_distance(t, t, w) - EyeClearance::carried_distance(t - h, t, w)) / h,
      1.0, 1e-5);
  EXPECT_NEAR((EyeClearance::carried_distance(t - 2 * w + h, t, w) -
               EyeClearance::carried_distance(t - 2 * w, t, w)) /
                  h,
              0.0, 1e-5);
  double last = 0;
  for (double d = 0; d <= 12; d += 0.01) {
    const double g = EyeClearance::carried_distance(d, t, w);
    EXPECT_GE(g, t - w);
    EXPECT_GE(g, last);  // monotone: the skin's order along a radius is kept
    EXPECT_GE(g, d);     // never pulled inward
    last = g;
  }
}

class EyeClearanceTest : public ::testing::Test {
 protected:
  const face::FaceModel& f() const { return test::procedural_head(); }
  const ControlPointDesign& d() const { return test::procedural_design(); }
  // lift_l_cheek at `value` (ENS units): feature point 5.3 up.
  std::vector<double> lift_left_cheek(double value) const {
    std::vector<double> disp(3 * d().points.size(), 0.0);
    const int c = d().find_active_feature_point(*fapu::feature_point_index("5.3"));
    EXPECT_GE(c, 0);
    disp[3 * static_cast<size_t>(c) + 1] = value * f().fapus.ens;
    return disp;
  }
  std::vector<float> deform(Deformer& def, double value) const {
    std::vector<float> out(f().positions.size()), normals(f().positions.size());
    def.apply(lift_left_cheek(value), {}, out, normals);
    return out;
  }
  // The rule's sphere of the left eye (as the deformer builds it).
  void sphere(Vec3& centre, double& radius) const {
    std::array<bool, face::kNumRegions> dffd{};
    dffd.fill(true);
    const RigidSetup rigid = make_rigid_setup(f(), dffd);
    const EyeClearance c(f(), rigid, std::vector<int8_t>(f().vertex_count(), 0));
    centre = c.centre(0);
    radius = c.radius(0);
  }
  double distance(const std::vector<float>& x, size_t v, const Vec3& c) const {
    return norm(Vec3{x[3 * v], x[3 * v + 1], x[3 * v + 2]} - c);
  }
  bool skin(size_t v) const { return f().parts[f().vertex_part[v]].kind == face::PartKind::kSkin; }
};

TEST_F(EyeClearanceTest, ACheekLiftCarriesTheSkinOverTheEyeballNotIntoIt) {
  Vec3 c;
  double r = 0;
  sphere(c, r);
  ASSERT_GT(r, 0);
  // The fold guard off: the rule's own guarantee, not the guard's.
  auto off = test::make_deformer(f(), d(), test::settings([](DeformSettings& s) {
                                   s.fold_guard = false;
                                   s.eye_clearance = false;
                                 }));
  auto on = test::make_deformer(f(), d(),
                                test::settings([](DeformSettings& s) { s.fold_guard = false; }));
  const std::vector<float> raw = deform(*off, 600), kept = deform(*on, 600);
  const double outside = r * (1 + EyeClearance::kMargin + EyeClearance::kOnset);
  double raw_depth = 0, worst = -1e9;
  int carried = 0;
  for (size_t v = 0; v < f().vertex_count(); ++v) {
    if (!skin(v)) continue;
    const double d0 = distance(f().positions, v, c);
    if (d0 < outside) continue;  // the face has none nearer at rest; checked below
    raw_depth = std::max(raw_depth, r - distance(raw, v, c));
    worst = std::max(worst, r * (1 + EyeClearance::kMargin) - distance(kept, v, c));
    carried += distance(kept, v, c) != distance(raw, v, c);
  }
  // The face breaks the DFFD alone: the skin goes millimetres into the eyeball.
  EXPECT_GT(raw_depth, 2.0) << "the test face no longer pushes skin into the eye";
  // With the rule none comes nearer than the margin (float rounding aside).
  EXPECT_LE(worst, 1e-4 * r);
  EXPECT_GT(carried, 5);
  std::cout << "deepest without the rule: " << raw_depth << " mm; carried: " << carried << "\n";
}

TEST_F(EyeClearanceTest, TheFaceAtRestIsUnchangedAndFarSkinIsLeftAlone) {
  auto off = test::make_deformer(
      f(), d(), test::settings([](DeformSettings& s) { s.eye_clearance = false; }));
  auto on = test::make_deformer(f(), d());
  const std::vector<float> rest = deform(*on, 0);
  for (size_t i = 0; i < rest.size(); ++i) ASSERT_EQ(rest[i], f().positions[i]) << i / 3;
  // A small lift brings no skin near the eye: the rule changes nothing.
  const std::vector<float> a = deform(*off, 20), b = deform(*on, 20);
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << i / 3;
}

// Over a ramp of the lift from 0 to the limit, each carried vertex moves smoothly: no step
// is more than 3 times its mean step (the conformance check's `fap.continuity` bound), and
// none is longer than the longest step without the rule plus the margin.
TEST_F(EyeClearanceTest, ARampStaysSmooth) {
  auto off = test::make_deformer(f(), d(), test::settings([](DeformSettings& s) {
                                   s.fold_guard = false;
                                   s.eye_clearance = false;
                                 }));
  auto on = test::make_deformer(f(), d(),
                                test::settings([](DeformSettings& s) { s.fold_guard = false; }));
  constexpr int kSteps = 50;
  const size_t nv = f().vertex_count();
  std::vector<double> longest(nv, 0), total(nv, 0), longest_raw(nv, 0);
  std::vector<uint8_t> touched(nv, 0);
  std::vector<float> prev = f().positions, prev_raw = prev;
  for (int i = 1; i <= kSteps; ++i) {
    const std::vector<float> x = deform(*on, 600.0 * i / kSteps);
    const std::vector<float> y = deform(*off, 600.0 * i / kSteps);
    for (size_t v = 0; v < nv; ++v) {
      const double s = norm(Vec3{x[3 * v] - prev[3 * v], x[3 * v + 1] - prev[3 * v + 1],
                                 x[3 * v + 2] - prev[3 * v + 2]});
      const double s_raw = norm(Vec3{y[3 * v] - prev_raw[3 * v], y[3 * v + 1] - prev_raw[3 * v + 1],
                                     y[3 * v + 2] - prev_raw[3 * v + 2]});
      longest[v] = std::max(longest[v], s);
      longest_raw[v] = std::max(longest_raw[v], s_raw);
      total[v] += s;
      touched[v] |=
          x[3 * v] != y[3 * v] || x[3 * v + 1] != y[3 * v + 1] || x[3 * v + 2] != y[3 * v + 2];
    }
    prev = x;
    prev_raw = y;
  }
  Vec3 c;
  double r = 0;
  sphere(c, r);
  int n = 0;
  double worst_ratio = 0;
  for (size_t v = 0; v < nv; ++v) {
    if (!touched[v] || total[v] <= 0) continue;
    ++n;
    const double ratio = longest[v] / (total[v] / kSteps);
    worst_ratio = std::max(worst_ratio, ratio);
    EXPECT_LE(ratio, 3.0) << "vertex " << v;
    EXPECT_LE(longest[v], longest_raw[v] + EyeClearance::kMargin * r) << "vertex " << v;
  }
  EXPECT_GT(n, 5);
  std::cout << n << " vertices carried; largest step / mean step " << worst_ratio << "\n";
}

TEST_F(EyeClearanceTest, TheFastPathMatchesTheReference) {
  // One set of coefficients for both (through the cache): two computations of the
  // procedural head's may differ where its control points are co-spherical.
  const std::string cache = (std::filesystem::temp_directory_path() /
                             ("m4face_eye_clearance_" + std::to_string(::getpid())))
                                .string();
  // The fold guard off: its own fast path is not the subject here.
  auto ref = test::make_deformer(f(), d(), test::settings([&](DeformSettings& s) {
                                   s.scalar_reference = true;
                                   s.cache_dir = cache;
                                   s.fold_guard = false;
                                 }));
  auto fast = test::make_deformer(f(), d(), test::settings([&](DeformSettings& s) {
                                    s.cache_dir = cache;
                                    s.fold_guard = false;
                                  }));
  EXPECT_TRUE(fast->loaded_from_cache());
  std::filesystem::remove_all(cache);
  RigidMotion rigid;
  rigid.head_yaw = 0.2;  // the clearance works before the rigid motion: both paths place it
  rigid.eye_thrust = {0.1 * f().fapus.irisd * 1024, 0};  // the sphere moves with the eye
  std::vector<float> a(f().positions.size()), b(a.size()), na(a.size()), nb(a.size());
  fast->apply(lift_left_cheek(500), rigid, a, na);
  ref->apply(lift_left_cheek(500), rigid, b, nb);
  const double tol = 1e-5 * test::head_size(f());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], tol) << "vertex " << i / 3;
}

}  // namespace
}  // namespace m4face::deform
