// The muscle driver on real faces: neutral, zones, mirror symmetry, the sphincter, the
// built-in expressions' directions, no folded skin, FAPs and muscles together, and no
// allocation per frame.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "alloc_counter.h"
#include "m4face/face/vec3.h"
#include "muscle_fixture.h"

namespace m4face::drive {
namespace {

using namespace face::vec3_ops;
using testing::MuscleFace;

std::vector<double> expression(const MuscleFace& h, const std::string& name, double w = 1) {
  std::vector<double> c = h.zero();
  const MuscleExpressions& e = builtin_expressions();
  const int i = e.find(name);
  EXPECT_GE(i, 0) << name;
  if (i >= 0) {
    EXPECT_TRUE(add_muscle_expression(h.set, e.expressions[static_cast<size_t>(i)], w, c).ok());
  }
  return c;
}

// Skin triangles whose normal turned by 90 degrees or more from the neutral one.
int flipped_skin_triangles(const face::FaceModel& f, const std::vector<float>& pos) {
  int n = 0;
  for (size_t t = 0; t < f.triangle_count(); ++t) {
    const uint32_t* tri = &f.triangles[3 * t];
    if (f.parts[f.vertex_part[tri[0]]].kind != face::PartKind::kSkin) continue;
    const auto normal = [&](const std::vector<float>& p) {
      const Vec3 a = vertex(p, tri[0]);
      return cross(vertex(p, tri[1]) - a, vertex(p, tri[2]) - a);
    };
    const Vec3 n0 = normal(f.positions), n1 = normal(pos);
    if (norm(n0) == 0) continue;
    if (dot(n0, n1) <= 0) ++n;
  }
  return n;
}

TEST(MuscleDriver, ZeroContractionIsTheNeutralFaceExactly) {
  for (MuscleFace* h : {&testing::procedural(), testing::default_head()}) {
    if (!h) continue;
    ASSERT_TRUE(h->error.empty()) << h->error;
    for (MuscleDriver* d : {h->cp.get(), h->classic.get()}) {
      const std::vector<float> pos = h->pose(*d, h->zero());
      ASSERT_EQ(pos.size(), h->face.positions.size());
      for (size_t i = 0; i < pos.size(); ++i) ASSERT_EQ(pos[i], h->face.positions[i]) << i;
    }
  }
}

TEST(MuscleDriver, ALinearMuscleMovesOnlyItsZone) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  const int zm = h->set.find("Left_Zygomatic_Major");
  const Muscle& m = h->set.muscles[static_cast<size_t>(zm)];
  // Control-point mode: only active control points in the zone get a displacement.
  h->pose(*h->cp, h->one(m.name, 1));
  const auto& design = h->cp->fap_driver().deformer().design();
  const auto disp = h->cp->muscle_displacements();
  int moved = 0;
  for (size_t c = 0; c < design.points.size(); ++c) {
    const double l =
        std::fabs(disp[3 * c]) + std::fabs(disp[3 * c + 1]) + std::fabs(disp[3 * c + 2]);
    if (l > 0) {
      ++moved;
      EXPECT_EQ(design.points[c].role, deform::CpRole::kActive) << design.points[c].name;
      EXPECT_TRUE(in_muscle_zone(m, design.points[c].position)) << design.points[c].name;
    }
  }
  EXPECT_GT(moved, 2);
  // The lip corner (the insertion) moves towards the attachment.
  const std::vector<float> pos = h->pose(*h->cp, h->one(m.name, 1));
  const auto d = h->moved(pos, "8.3");
  const face::FeaturePoint* fp = h->face.feature_point("8.3");
  const Vec3 to_o = m.attachment - Vec3{fp->position.x, fp->position.y, fp->position.z};
  const double dn = norm(d);
  const double on = norm(to_o);
  EXPECT_GT(dot(d, to_o) / (dn * on), 0.99);
  EXPECT_NEAR(dn, kStrain * on, 0.05 * kStrain * on);
  // The right lip corner stays.
  const auto r = h->moved(pos, "8.4");
  EXPECT_LT(norm(r), 1e-3 * dn);
  // Classic mode: no vertex outside the zone moves at all.
  const std::vector<float> cl = h->pose(*h->classic, h->one(m.name, 1));
  int inside = 0;
  for (size_t v = 0; v < h->face.vertex_count(); ++v) {
    const Vec3 p = {h->face.positions[3 * v], h->face.positions[3 * v + 1],
                    h->face.positions[3 * v + 2]};
    const bool same = cl[3 * v] == h->face.positions[3 * v] &&
                      cl[3 * v + 1] == h->face.positions[3 * v + 1] &&
                      cl[3 * v + 2] == h->face.positions[3 * v + 2];
    if (!in_muscle_zone(m, p)) {
      ASSERT_TRUE(same) << "vertex " << v << " outside the zone moved";
    } else {
      inside += !same;
    }
  }
  EXPECT_GT(inside, 20);
}

TEST(MuscleDriver, MirroredMusclesGiveMirroredMotion) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  const std::pair<const char*, const char*> pairs[] = {{"8.3", "8.4"}, {"4.1", "4.2"},
                                                       {"4.3", "4.4"}, {"8.5", "8.6"},
                                                       {"8.7", "8.8"}, {"5.1", "5.2"}};
  for (const char* base : {"Zygomatic_Major", "Frontalis_Inner", "Angular_Depressor",
                           "Lateral_Corigator", "Risorius", "Labi_Nasi"}) {
    const std::vector<float> l = h->pose(*h->cp, h->one(std::string("Left_") + base, 1));
    const std::vector<float> r = h->pose(*h->cp, h->one(std::string("Right_") + base, 1));
    for (const auto& [a, b] : pairs) {
      const auto dl = h->moved(l, a), dr = h->moved(r, b);
      const double scale = std::max({std::fabs(dl[0]), std::fabs(dl[1]), std::fabs(dl[2]), 1e-4});
      // The default head is symmetric to within its modelling: 15% of the motion.
      EXPECT_NEAR(dl[0], -dr[0], 0.15 * scale) << base << " " << a;
      EXPECT_NEAR(dl[1], dr[1], 0.15 * scale) << base << " " << a;
      EXPECT_NEAR(dl[2], dr[2], 0.15 * scale) << base << " " << a;
    }
  }
}

TEST(MuscleDriver, OrbicularisOrisPursesTheLips) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  for (MuscleDriver* d : {h->cp.get(), h->classic.get()}) {
    const std::vector<float> pos = h->pose(*d, h->one("Orbicularis_Oris", 1));
    const auto l = h->moved(pos, "8.3"), r = h->moved(pos, "8.4");
    EXPECT_LT(l[0], -1e-3 * 1);  // the corners come in (model units: metres here)
    EXPECT_GT(r[0], 1e-3);
    for (const char* fp : {"8.1", "8.2"}) EXPECT_GT(h->moved(pos, fp)[2], 1e-3) << fp;  // forward
    EXPECT_LT(h->moved(pos, "8.1")[1], 0);  // the lips close towards the centre
    EXPECT_GT(h->moved(pos, "8.2")[1], 0);
  }
}

TEST(MuscleDriver, OrbicularisOculiSquints) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  const std::vector<float> pos = h->pose(*h->cp, h->one("Left_Orbicularis_Oculi", 1.5));
  EXPECT_GT(h->moved(pos, "3.3")[1], 0);  // the lower lid rises
  EXPECT_LT(h->moved(pos, "3.1")[1], 0);  // the upper lid comes down
  EXPECT_NEAR(h->moved(pos, "3.4")[1], 0, 1e-6);
}

TEST(MuscleDriver, TheJawChannelOpensTheJaw) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  const std::vector<float> pos = h->pose(*h->cp, h->one("Jaw", 0.5));
  EXPECT_NEAR(-h->moved(pos, "2.1")[1], 0.5 * h->face.fapus.mns * 1024,
              0.1 * 0.5 * h->face.fapus.mns * 1024);
}

TEST(MuscleDriver, BuiltinExpressionsMoveTheirFeaturePointsTheRightWay) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  const double mm = 1 / h->face.unit_mm;  // one millimetre in model units (unit_mm: mm per unit)
  for (MuscleDriver* d : {h->cp.get(), h->classic.get()}) {
    const std::string mode = d == h->cp.get() ? "control points" : "classic";
    {  // happiness lifts and widens the lip corners
      const auto pos = h->pose(*d, expression(*h, "happiness"));
      const auto l = h->moved(pos, "8.3"), r = h->moved(pos, "8.4");
      EXPECT_GT(l[1], 2 * mm) << mode;
      EXPECT_GT(r[1], 2 * mm) << mode;
      EXPECT_GT(l[0], 1 * mm) << mode;
      EXPECT_LT(r[0], -1 * mm) << mode;
    }
    {  // surprise raises the eyebrows
      const auto pos = h->pose(*d, expression(*h, "surprise"));
      for (const char* fp : {"4.1", "4.2", "4.3", "4.4", "4.5", "4.6"})
        EXPECT_GT(h->moved(pos, fp)[1], 2 * mm) << mode << fp;
      EXPECT_LT(h->moved(pos, "2.1")[1], -2 * mm) << mode;  // the jaw drops
    }
    {  // sadness raises the inner brows and lowers the lip corners
      const auto pos = h->pose(*d, expression(*h, "sadness"));
      EXPECT_GT(h->moved(pos, "4.1")[1], 1 * mm) << mode;
      EXPECT_GT(h->moved(pos, "4.2")[1], 1 * mm) << mode;
      EXPECT_LT(h->moved(pos, "8.3")[1], -1 * mm) << mode;
      EXPECT_LT(h->moved(pos, "8.4")[1], -1 * mm) << mode;
    }
    {  // anger lowers the inner brows and draws them together
      const auto pos = h->pose(*d, expression(*h, "anger"));
      const auto l = h->moved(pos, "4.1"), r = h->moved(pos, "4.2");
      EXPECT_LT(l[1], -1 * mm) << mode;
      EXPECT_LT(r[1], -1 * mm) << mode;
      EXPECT_LT(l[0], -1 * mm) << mode;
      EXPECT_GT(r[0], 1 * mm) << mode;
    }
    {  // fear raises the inner brows and stretches the lips
      const auto pos = h->pose(*d, expression(*h, "fear"));
      EXPECT_GT(h->moved(pos, "4.1")[1], 1 * mm) << mode;
      EXPECT_GT(h->moved(pos, "8.3")[0], 1 * mm) << mode;
      EXPECT_LT(h->moved(pos, "8.4")[0], -1 * mm) << mode;
    }
    {  // disgust raises the upper lip
      const auto pos = h->pose(*d, expression(*h, "disgust"));
      EXPECT_GT(h->moved(pos, "8.5")[1], 1 * mm) << mode;
      EXPECT_GT(h->moved(pos, "8.6")[1], 1 * mm) << mode;
      EXPECT_GT(h->moved(pos, "8.1")[1], 0.5 * mm) << mode;
    }
  }
}

TEST(MuscleDriver, BuiltinExpressionsFoldNoSkinTriangle) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  for (const MuscleExpression& e : builtin_expressions().expressions) {
    for (double w : {0.5, 1.0, 1.5}) {
      const auto pos = h->pose(*h->cp, expression(*h, e.name, w));
      for (float x : pos) ASSERT_TRUE(std::isfinite(x));
      EXPECT_EQ(flipped_skin_triangles(h->face, pos), 0) << e.name << " at " << w;
    }
  }
}

// The lips as the contact sheet shows them: the lip heights (outer to inner contour,
// 8.1-2.2 above and 2.3-8.2 below), the lower lip's forward motion (a pout) and the gap
// between the inner lips (teeth showing). The first sheet showed swollen lips (happiness
// and disgust: the lower lip 17.7 and 17.2 mm high against 11.5 at rest, as the upper-lip
// muscles pulled the inner lower lip up with them), disgust's lower lip pushed up into a
// pout, and fear baring the teeth (inner lips 7.1 mm apart).
struct Lips {
  double upper_height = 0, lower_height = 0, pout = 0, gap = 0;  // mm
};
Lips lips(const MuscleFace& h, const std::vector<float>& pos) {
  const double mm = 1 / h.face.unit_mm;  // one millimetre in model units
  const auto at = [&](const char* fp) {
    const face::FeaturePoint* p = h.face.feature_point(fp);
    const size_t v = static_cast<size_t>(p->vertex);
    return std::array<double, 3>{pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]};
  };
  Lips l;
  l.upper_height = (at("8.1")[1] - at("2.2")[1]) / mm;
  l.lower_height = (at("2.3")[1] - at("8.2")[1]) / mm;
  l.pout = (at("8.2")[2] - h.face.feature_point("8.2")->position.z) / mm;
  l.gap = (at("2.2")[1] - at("2.3")[1]) / mm;
  return l;
}

TEST(MuscleDriver, BuiltinExpressionsNeitherPoutNorSwellTheLipsNorBareTheTeeth) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  const Lips rest = lips(*h, h->face.positions);
  for (const MuscleExpression& e : builtin_expressions().expressions) {
    const Lips l = lips(*h, h->pose(*h->cp, expression(*h, e.name)));
    std::printf(
        "%-9s upper lip %.1f mm (rest %.1f), lower lip %.1f mm (rest %.1f), pout %.1f mm, "
        "inner lip gap %.1f mm (rest %.1f)\n",
        e.name.c_str(), l.upper_height, rest.upper_height, l.lower_height, rest.lower_height,
        l.pout, l.gap, rest.gap);
    // Swelling: a lip that grows by more than a third of its height at rest. The lip
    // muscles move their own lip (MuscleLip), so a lip can thin as it is pulled, not
    // thicken.
    EXPECT_LT(l.upper_height, rest.upper_height * 4 / 3) << e.name;
    EXPECT_LT(l.lower_height, rest.lower_height * 4 / 3) << e.name;
    // A pout: the lower lip pushed forward by more than 2 mm (the sphincter's purse does
    // that; none of the six basic expressions is a pout).
    EXPECT_LT(l.pout, 2.0) << e.name;
    // Teeth: anger presses the lips together (FACS AU 23/24), sadness and fear keep them
    // nearly closed (fear's AU 20 stretches them sideways): they part by less than 4 mm.
    // Happiness, surprise and disgust may show the teeth (AU 25/26, and AU 10 lifts the
    // upper lip off them).
    if (e.name == "anger" || e.name == "sadness" || e.name == "fear") {
      EXPECT_LT(l.gap - rest.gap, 4.0) << e.name;
    }
  }
}

TEST(MuscleDriver, FapsAndMusclesAdd) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  // A FAP on one point and a muscle elsewhere: each control point's displacement is the
  // sum of the two.
  FapValues faps;
  faps.at(31) = 200;  // raise_l_i_eyebrow
  std::vector<float> pos(h->face.positions.size());
  const auto c = h->one("Left_Zygomatic_Major", 1);
  h->cp->apply(c, faps, pos, {});
  const auto both = h->cp->fap_driver().displacements();
  std::vector<double> sum(both.begin(), both.end());
  h->cp->apply(h->zero(), faps, pos, {});
  const std::vector<double> fap_only(h->cp->fap_driver().displacements().begin(),
                                     h->cp->fap_driver().displacements().end());
  h->cp->apply(c, FapValues{}, pos, {});
  const auto mus = h->cp->muscle_displacements();
  for (size_t i = 0; i < sum.size(); ++i) EXPECT_NEAR(sum[i], fap_only[i] + mus[i], 1e-12) << i;
}

TEST(MuscleDriver, TheFrameLoopAllocatesNothing) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  std::vector<float> pos(h->face.positions.size()), nrm(pos.size());
  const auto c = expression(*h, "happiness");
  for (MuscleDriver* d : {h->cp.get(), h->classic.get()}) {
    d->apply(c, FapValues{}, pos, nrm);  // warm up
    const long before = alloc_counter::allocations();
    for (int i = 0; i < 5; ++i) d->apply(c, FapValues{}, pos, nrm);
    EXPECT_EQ(alloc_counter::allocations(), before);
  }
}

TEST(MuscleDriver, RejectsABadSet) {
  MuscleFace& p = testing::procedural();
  MuscleSet s = p.set;
  s.muscles.push_back(s.muscles[0]);
  auto d = MuscleDriver::create(p.face, s);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("two muscles"), std::string::npos);
  s = p.set;
  s.muscles[0].zone_angle_deg = 0;
  EXPECT_FALSE(MuscleDriver::create(p.face, s).ok());
}

}  // namespace
}  // namespace m4face::drive
