// Folds fixed where they arise (issue 15), each rule on a face built to break it, the fold
// guard off (the rule, not the guard).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "../sanitizer_build.h"
#include "m4face/face/procedural_head.h"
#include "m4face/face/vec3.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

using face::operator-;
using face::Region;

// Skin triangles of `regions` whose normal turned by 90 degrees or more.
int folded(const face::FaceModel& f, const std::vector<float>& out,
           std::initializer_list<Region> regions) {
  auto normal = [&](const std::vector<float>& p, const uint32_t* t) {
    const face::Vec3 a = face::vertex(p, t[0]);
    return face::cross(face::vertex(p, t[1]) - a, face::vertex(p, t[2]) - a);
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
    const double d = face::dot(n0, n1);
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

// Rule (control_points.cpp, Sweep): no seam or border point lies ahead of a feature point
// that a FAP translates, closer than the point travels at half of the FAP's range (inside
// the balls |d|^2 < T |d.u|, T = half the travel at the limit). The procedural head is the
// face that broke it: seams of the cheek on its border with the upper lip sat 0.07-0.15
// ES0 ahead of 5.1, border points of the forehead 0.1 ES0 beside and ahead of 4.1, and
// squeeze_*_eyebrow and puff_*_cheek (0.88 ES0 at the limit) folded the skin from an
// eighth of their range on (1 triangle at 1/8 and 2 at 1/4 for each cheek, 2 at 1/4 for
// the left brow). Each FAP here moves its feature point alone, guard off, at +-1/8 and
// +-1/4 of its range: nothing folds in its region.
TEST(FoldCauses, NoStillPointLiesAheadOfASqueezedBrowOrAPuffedCheek) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& design = test::procedural_design();
  auto d = test::make_deformer(f, design,
                               test::settings([](DeformSettings& s) { s.fold_guard = false; }));
  struct Case {
    int fap;
    const char* fp;
    double axis_x;  // the FAP's positive direction along x
    Region region;
  };
  const Case cases[] = {{37, "4.1", -1, Region::kForehead},
                        {38, "4.2", 1, Region::kForehead},
                        {39, "5.1", 1, Region::kCheekLeft},
                        {40, "5.2", -1, Region::kCheekRight}};
  std::vector<float> out(f.positions.size()), nrm(f.positions.size());
  for (const Case& c : cases) {
    const int cp = design.find(c.fp);
    ASSERT_GE(cp, 0) << c.fp;
    const ControlPoint& m = design.points[static_cast<size_t>(cp)];
    ASSERT_EQ(m.role, CpRole::kActive) << c.fp;
    ASSERT_EQ(m.region, c.region) << c.fp;
    const double limit = 900 * f.fapus.es;  // FAP 37-40: i_max 900 ES units
    // The design: no still point of the region in the sweep.
    const double reach = 0.5 * limit;
    for (const ControlPoint& s : design.points) {
      const bool seam_or_border = s.name.rfind("seam.", 0) == 0 || s.name.rfind("border.", 0) == 0;
      if (s.region != c.region || !seam_or_border) {
        continue;
      }
      const double dx = s.position[0] - m.position[0], dy = s.position[1] - m.position[1],
                   dz = s.position[2] - m.position[2];
      EXPECT_GE(dx * dx + dy * dy + dz * dz, reach * std::fabs(dx))
          << s.name << " lies ahead of " << c.fp << " (FAP " << c.fap << ")";
    }
    // The skin: nothing folds at +-1/8 and +-1/4 of the range.
    for (const double fraction : {-0.25, -0.125, 0.125, 0.25}) {
      std::vector<double> disp(3 * design.points.size(), 0.0);
      disp[3 * static_cast<size_t>(cp)] = fraction * limit * c.axis_x;
      d->apply(disp, RigidMotion{}, out, nrm);
      EXPECT_NEAR(
          out[3 * static_cast<size_t>(m.vertex)] - f.positions[3 * static_cast<size_t>(m.vertex)],
          fraction * limit * c.axis_x, 1e-6 * limit)
          << c.fp;
      EXPECT_EQ(folded(f, out, {c.region}), 0)
          << "FAP " << c.fap << " at " << fraction << " of its range";
    }
  }
}

// Rule (geometry.h, lid_rotation_for_dy): a lid opening past neutral turns about the
// eyeball centre by an angle linear in its rise, at the slope of the exact slide at
// neutral; the rest of the rise is a translation. Sliding exactly over the globe, a lid
// raised towards the top of its circle turns ever faster (the angle's slope is infinite
// at the top): on the default head close_t_l_eyelid's limit (-1080 IRISD) took 3.1 to 88
// of the circle's 90 degrees and the last ramp step turned the lid by 7 times its mean
// (m4face check's fap.continuity failed, 6.2x without the guard, 15x with it). The
// procedural head breaks it as well (its lids' worst ramp steps, sliding exactly: 6.3 (upper)
// and 5.3 (lower) times their mean). Here each lid of the procedural head opens from 0 to the
// standard's limit in the check's 50 steps, guard off: the lid centre rises exactly as asked, and
// no lid vertex that moves steps by more than 3 times its mean step.
TEST(FoldCauses, ALidOpeningPastNeutralTurnsSmoothly) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& design = test::procedural_design();
  auto d = test::make_deformer(f, design,
                               test::settings([](DeformSettings& s) { s.fold_guard = false; }));
  const std::vector<double> zero(3 * design.points.size(), 0.0);
  const double limit = 1080 * f.fapus.irisd;  // FAPs 19-22: i_max 1080 IRISD units
  ASSERT_GT(limit, 0);
  constexpr int kSteps = 50;
  struct Case {
    const char* fp;
    bool upper;
    size_t side;
    Region region;
  };
  const Case cases[] = {{"3.1", true, 0, Region::kEyelidLeft},
                        {"3.3", false, 0, Region::kEyelidLeft},
                        {"3.2", true, 1, Region::kEyelidRight},
                        {"3.4", false, 1, Region::kEyelidRight}};
  std::vector<float> prev(f.positions.size()), out(f.positions.size()), nrm(f.positions.size());
  // All four lids; the left two in the sanitizer build (tests/sanitizer_build.h): the right
  // ones run the same code on the mirrored lids.
  const size_t lids = normal_or_sanitized<size_t>(std::size(cases), 2);
  for (size_t i = 0; i < lids; ++i) {
    const Case& c = cases[i];
    const face::FeaturePoint* q = f.feature_point(c.fp);
    ASSERT_TRUE(q && q->present && q->vertex >= 0) << c.fp;
    const size_t fv = static_cast<size_t>(q->vertex);
    std::vector<double> travel(f.vertex_count(), 0.0), largest(f.vertex_count(), 0.0);
    prev = f.positions;
    for (int k = 1; k <= kSteps; ++k) {
      RigidMotion rigid;
      // Opening: the upper lid up (close < 0), the lower lid down (close < 0).
      (c.upper ? rigid.upper_lid_close : rigid.lower_lid_close)[c.side] = -limit * k / kSteps;
      d->apply(zero, rigid, out, nrm);
      for (size_t v = 0; v < f.vertex_count(); ++v) {
        const double s = face::norm(face::vertex(out, v) - face::vertex(prev, v));
        travel[v] += s;
        largest[v] = std::max(largest[v], s);
      }
      std::swap(prev, out);
    }
    const double rise = prev[3 * fv + 1] - f.positions[3 * fv + 1];
    EXPECT_NEAR(rise, c.upper ? limit : -limit, 1e-4 * limit) << c.fp;
    const double fp_moved = face::norm(face::vertex(prev, fv) - face::vertex(f.positions, fv));
    double worst = 0;
    size_t worst_v = 0;
    for (size_t v = 0; v < f.vertex_count(); ++v) {
      if (f.vertex_region[v] != c.region || travel[v] <= 0.01 * fp_moved) continue;
      const double ratio = largest[v] / (travel[v] / kSteps);
      if (ratio > worst) worst = ratio, worst_v = v;
    }
    EXPECT_LE(worst, 3.0) << c.fp << ": vertex " << worst_v;
  }
}

}  // namespace
}  // namespace m4face::deform
