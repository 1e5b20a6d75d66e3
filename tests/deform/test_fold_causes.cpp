// Folds fixed where they arise (issue 15), each rule on a face built to break it, the fold
// guard off (the rule, not the guard).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "m4face/face/procedural_head.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

using face::Region;

// Skin triangles of `regions` whose normal turned by 90 degrees or more.
int folded(const face::FaceModel& f, const std::vector<float>& out,
           std::initializer_list<Region> regions) {
  auto at = [](const std::vector<float>& p, uint32_t v) {
    return std::array<double, 3>{p[3 * v], p[3 * v + 1], p[3 * v + 2]};
  };
  auto normal = [&](const std::vector<float>& p, const uint32_t* t) {
    const auto a = at(p, t[0]), b = at(p, t[1]), c = at(p, t[2]);
    const std::array<double, 3> u{b[0] - a[0], b[1] - a[1], b[2] - a[2]},
        w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    return std::array<double, 3>{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                                 u[0] * w[1] - u[1] * w[0]};
  };
  int n = 0;
  for (size_t t = 0; t < f.triangle_count(); ++t) {
    const uint32_t* tri = &f.triangles[3 * t];
    if (f.parts[f.vertex_part[tri[0]]].kind != face::PartKind::kSkin) continue;
    bool in = false;
    for (int k = 0; k < 3; ++k) {
      for (Region r : regions) in |= f.vertex_region[tri[k]] == r;
    }
    if (!in) continue;
    const auto n0 = normal(f.positions, tri), n1 = normal(out, tri);
    const double d = n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2];
    const double l0 = std::hypot(n0[0], n0[1], n0[2]);
    if (l0 > 0 && d <= 0) ++n;
  }
  return n;
}

// Rule (rigid.cpp, jaw_shift_shares): a lower-lip key takes the jaw's sideways shift in
// proportion to its room to the mouth corner ahead, so that at the standard's widest shift
// (1080 MW, FAP 15's range) it has covered 3/4 of that room and never passes the corner;
// the chin 2.1 rides the shift whole; the share is constant (the motion linear in the
// shift). The widest shift is the face built to break it: on the procedural head it is
// more than five times the room of 2.8 and 2.9 to their corners, and riding the jaw whole
// they passed them (7 triangles folded at half of it, 47 at the limits).
TEST(FoldCauses, AJawShiftNeverTakesALowerLipKeyPastTheCornerAhead) {
  const face::FaceModel& f = test::procedural_head();
  auto d = test::make_deformer(f, test::procedural_design(),
                               test::settings([](DeformSettings& s) { s.fold_guard = false; }));
  const std::vector<double> zero(3 * test::procedural_design().points.size(), 0.0);
  std::vector<float> out(f.positions.size()), nrm(f.positions.size());
  const double range = 1080 * f.fapus.mw;
  ASSERT_GT(range, 0);
  struct Key {
    const char* fp;
    const char* corner_a;
    const char* corner_b;
  };
  const Key keys[] = {{"2.3", "2.4", "2.5"}, {"2.8", "2.4", "2.5"}, {"2.9", "2.4", "2.5"},
                      {"8.2", "8.3", "8.4"}, {"8.7", "8.3", "8.4"}, {"8.8", "8.3", "8.4"}};
  const auto x_of = [&](const std::vector<float>& p, const char* fp) {
    const face::FeaturePoint* q = f.feature_point(fp);
    EXPECT_TRUE(q && q->present && q->vertex >= 0) << fp;
    return static_cast<double>(p[3 * static_cast<size_t>(q->vertex)]);
  };
  for (const double sign : {-1.0, 1.0}) {
    std::vector<double> full_ride(std::size(keys), 0.0);
    for (const double fraction : {1.0, 0.5, 0.25, 0.125}) {
      RigidMotion rigid;
      rigid.jaw_shift = sign * fraction * range;
      d->apply(zero, rigid, out, nrm);
      EXPECT_NEAR(x_of(out, "2.1") - x_of(f.positions, "2.1"), rigid.jaw_shift, 1e-4 * range);
      for (size_t k = 0; k < std::size(keys); ++k) {
        const double x0 = x_of(f.positions, keys[k].fp), x1 = x_of(out, keys[k].fp);
        const double xa = x_of(f.positions, keys[k].corner_a);
        const double xb = x_of(f.positions, keys[k].corner_b);
        const double ahead = sign > 0 ? std::max(xa, xb) : std::min(xa, xb);
        const double covered = (x1 - x0) / (ahead - x0);  // of the way to the corner ahead
        EXPECT_GE(covered, 0) << keys[k].fp << " at " << rigid.jaw_shift;
        EXPECT_LE(covered, 0.75 * fraction + 1e-6) << keys[k].fp << " at " << rigid.jaw_shift;
        if (fraction == 1) {
          full_ride[k] = x1 - x0;
        } else {  // linear in the shift: a ramp moves evenly
          EXPECT_NEAR(x1 - x0, fraction * full_ride[k], 1e-4 * range) << keys[k].fp;
        }
      }
      if (fraction <= 0.5) {
        EXPECT_EQ(folded(f, out, {Region::kUpperMouth, Region::kLowerMouth}), 0)
            << "shift " << rigid.jaw_shift;
      }
    }
  }
}

}  // namespace
}  // namespace m4face::deform
