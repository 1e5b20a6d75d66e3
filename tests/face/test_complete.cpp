// complete_face: procedural eyes, teeth, tongue and mouth cavity for faces that lack them
// (skin-only variants of the procedural head, the coarse face of the conformance tests,
// a face in metres), placed and sized from the face's own feature points and FAPUs, kept
// out of the skin, and moved by the FAPs like the procedural head's own parts.
#include "m4face/face/complete.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "../conformance/coarse_face.h"
#include "../shared_cache_dir.h"
#include "face_checks.h"
#include "m4face/codec/fap_frame.h"
#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/geometry.h"
#include "m4face/face/procedural_head.h"
#include "m4face/face/regions.h"
#include "m4face/face/vec3.h"

namespace m4face::face {
namespace {

Vec3 fpp(const FaceModel& f, const char* n) {
  const auto& p = f.feature_point(n)->position;
  return {p.x, p.y, p.z};
}
// The face without the parts of the given kinds (and, with drop_other, without its kOther
// parts): feature points on removed parts become positions only, as in a user's file.
FaceModel without(const FaceModel& f, std::set<PartKind> drop, bool drop_other) {
  if (drop_other) drop.insert(PartKind::kOther);
  FaceModel out;
  out.name = f.name;
  out.unit_mm = f.unit_mm;
  out.fapus = f.fapus;
  std::vector<int64_t> map(f.vertex_count(), -1);
  for (const Part& p : f.parts) {
    if (drop.count(p.kind)) continue;
    Part q = p;
    q.first_vertex = static_cast<uint32_t>(out.vertex_count());
    q.first_triangle = static_cast<uint32_t>(out.triangle_count());
    for (uint32_t v = p.first_vertex; v < p.first_vertex + p.vertex_count; ++v) {
      map[v] = static_cast<int64_t>(out.vertex_count());
      for (int k = 0; k < 3; ++k) out.positions.push_back(f.positions[3 * v + k]);
      for (int k = 0; k < 3; ++k) out.normals.push_back(f.normals[3 * v + k]);
      for (int k = 0; k < 4; ++k) out.colors.push_back(f.colors[4 * v + k]);
      for (int k = 0; k < 2; ++k) out.uvs.push_back(f.uvs[2 * v + k]);
      out.vertex_part.push_back(static_cast<uint16_t>(out.parts.size()));
      out.vertex_region.push_back(f.vertex_region[v]);
    }
    for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t)
      for (int k = 0; k < 3; ++k)
        out.triangles.push_back(static_cast<uint32_t>(map[f.triangles[3 * t + k]]));
    out.parts.push_back(q);
  }
  out.feature_points = f.feature_points;
  for (FeaturePoint& fp : out.feature_points)
    if (fp.vertex >= 0) fp.vertex = static_cast<int32_t>(map[static_cast<size_t>(fp.vertex)]);
  return out;
}

const FaceModel& head() {
  static const FaceModel h = make_procedural_head();
  return h;
}

FaceModel skin_only() {
  return without(head(),
                 {PartKind::kEyeLeft, PartKind::kEyeRight, PartKind::kTeethUpper,
                  PartKind::kTeethLower, PartKind::kTongue},
                 true);
}

// The coarse face (~100 vertices) made whole as a loader would: regions, normals, FAPUs.
FaceModel coarse() {
  FaceModel f = conformance::testing::coarse_head(100);
  const size_t nv = f.vertex_count();
  f.vertex_part.assign(nv, 0);
  f.colors.assign(4 * nv, 1.0f);
  f.uvs.assign(2 * nv, 0.0f);
  update_feature_point_positions(f);
  compute_normals(f);
  EXPECT_TRUE(compute_regions(f).ok());
  auto fapus = fapu::compute_fapus(feature_point_set(f));
  EXPECT_TRUE(fapus.ok());
  if (fapus.ok()) f.fapus = fapus.value();
  return f;
}

struct Box {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
};
Box box(const FaceModel& f, const Part& p) {
  Box b;
  for (uint32_t v = p.first_vertex; v < p.first_vertex + p.vertex_count; ++v) {
    const Vec3 q = vertex(f.positions, v);
    b.lo = {std::min(b.lo[0], q[0]), std::min(b.lo[1], q[1]), std::min(b.lo[2], q[2])};
    b.hi = {std::max(b.hi[0], q[0]), std::max(b.hi[1], q[1]), std::max(b.hi[2], q[2])};
  }
  return b;
}
const Part& part(const FaceModel& f, PartKind k) {
  const int i = f.find_part(k);
  EXPECT_GE(i, 0) << part_kind_name(k);
  return f.parts[static_cast<size_t>(std::max(i, 0))];
}
const Part* named(const FaceModel& f, const std::string& n) {
  for (const Part& p : f.parts)
    if (p.name == n) return &p;
  return nullptr;
}

// The centre of an eye part's ball: its back pole, one radius forward (the cornea bulges
// in front of the ball).
Vec3 ball_centre(const FaceModel& f, const Part& e) {
  const Box b = box(f, e);
  const double r = 0.5 * (b.hi[1] - b.lo[1]);
  return {0.5 * (b.lo[0] + b.hi[0]), 0.5 * (b.lo[1] + b.hi[1]), b.lo[2] + r};
}

// The nearest skin vertex to any vertex of the part.
double clearance(const FaceModel& f, const Part& p) {
  double best = 1e300;
  const Part& skin = f.parts[0];
  for (uint32_t v = p.first_vertex; v < p.first_vertex + p.vertex_count; ++v)
    for (uint32_t s = skin.first_vertex; s < skin.first_vertex + skin.vertex_count; ++s)
      best = std::min(best, distance(vertex(f.positions, v), vertex(f.positions, s)));
  return best;
}

// The eyeball: a sphere sized from IRISD0 behind the given pupil point, the lids outside
// it; its iris a flat disc at the iris's plane with the pupil point at its centre, under a
// clear cornea (colour alpha 0) whose apex is at the given pupil point or a little in front.
void expect_eye_fitted(const FaceModel& f, PartKind kind, const char* pupil,
                       std::initializer_list<const char*> lids, const Vec3& pupil_given) {
  const Part& e = part(f, kind);
  ASSERT_GT(e.triangle_count, 100u);
  const FeaturePoint* fp = f.feature_point(pupil);
  ASSERT_GE(fp->vertex, 0);
  EXPECT_EQ(f.vertex_part[static_cast<size_t>(fp->vertex)], &e - f.parts.data());
  const auto clear = [&](uint32_t v) { return f.colors[4 * size_t{v} + 3] < 0.5f; };
  Box b;  // the opaque ball
  double apex = -1e300;
  size_t n_clear = 0;
  for (uint32_t v = e.first_vertex; v < e.first_vertex + e.vertex_count; ++v) {
    const Vec3 q = vertex(f.positions, v);
    if (clear(v)) {
      apex = std::max(apex, q[2]);
      ++n_clear;
      continue;
    }
    b.lo = {std::min(b.lo[0], q[0]), std::min(b.lo[1], q[1]), std::min(b.lo[2], q[2])};
    b.hi = {std::max(b.hi[0], q[0]), std::max(b.hi[1], q[1]), std::max(b.hi[2], q[2])};
  }
  const double r = 0.5 * (b.hi[1] - b.lo[1]);
  const Vec3 c{0.5 * (b.lo[0] + b.hi[0]), 0.5 * (b.lo[1] + b.hi[1]), b.lo[2] + r};
  EXPECT_NEAR(c[0], pupil_given[0], 1e-3 * r);
  EXPECT_NEAR(c[1], pupil_given[1], 1e-3 * r);
  // The cornea's apex on the pupil point or up to 6% of the radius in front of it.
  EXPECT_GT(n_clear, 100u);
  EXPECT_GE(apex, pupil_given[2] - 1e-3 * r);
  EXPECT_LE(apex, pupil_given[2] + 0.061 * r);
  // The pupil point: the iris disc's centre, on the gaze axis, behind the cornea.
  const Vec3 pp = fpp(f, pupil);
  EXPECT_FALSE(clear(static_cast<uint32_t>(fp->vertex)));
  EXPECT_NEAR(pp[0], pupil_given[0], 1e-3 * r);
  EXPECT_NEAR(pp[1], pupil_given[1], 1e-3 * r);
  EXPECT_LT(pp[2], c[2] + 0.97 * r);
  EXPECT_GT(pp[2], c[2] + 0.7 * r);
  // Every opaque vertex on the ball, or on the iris's plane inside the limbus.
  size_t on_disc = 0;
  for (uint32_t v = e.first_vertex; v < e.first_vertex + e.vertex_count; ++v) {
    const Vec3 q = vertex(f.positions, v);
    const double d = distance(q, c);
    if (clear(v)) {
      EXPECT_GE(d, r * 0.999) << "the cornea inside the ball";
      EXPECT_GE(q[2], pp[2] - 1e-4 * r) << "the cornea behind the iris";
      continue;
    }
    if (std::abs(q[2] - pp[2]) < 1e-4 * r && d <= r * 1.0001) {
      ++on_disc;
      continue;
    }
    EXPECT_NEAR(d, r, 1e-3 * r);
    EXPECT_LT(q[2], pp[2] + 1e-4 * r) << "the ball in front of the iris";
  }
  EXPECT_GE(on_disc, 6u * 24u);  // the pupil's and the iris's rings
  const double irisd = f.fapus.irisd * 1024;
  EXPECT_GE(r, 0.6 * irisd);
  EXPECT_LE(r, 1.7 * irisd);
  for (const char* n : lids)
    EXPECT_GE(distance(fpp(f, n), c), r * 0.999) << n << " inside the eyeball";
  for (uint32_t v = e.first_vertex; v < e.first_vertex + e.vertex_count; ++v)
    EXPECT_EQ(f.vertex_region[v],
              kind == PartKind::kEyeLeft ? Region::kEyeballLeft : Region::kEyeballRight);
}

TEST(CompleteFace, SkinOnlyHeadGetsEyesTeethTongueAndMouth) {
  FaceModel f = skin_only();
  ASSERT_EQ(f.parts.size(), 1u);
  const FaceModel before = f;
  auto added = complete_face(f);
  ASSERT_TRUE(added.ok()) << added.error().to_string();
  EXPECT_EQ(added.value(), (std::vector<std::string>{"eye_left", "eye_right", "teeth_upper",
                                                     "teeth_lower", "tongue", "mouth"}));
  testing::expect_well_formed(f);
  // The skin is as it was.
  ASSERT_GE(f.vertex_count(), before.vertex_count());
  EXPECT_TRUE(std::equal(before.positions.begin(), before.positions.end(), f.positions.begin()));
  EXPECT_TRUE(std::equal(before.vertex_region.begin(), before.vertex_region.end(),
                         f.vertex_region.begin()));
  EXPECT_EQ(named(f, "mouth")->kind, PartKind::kOther);
}

TEST(CompleteFace, EyeballsSitBehindThePupilsUnderTheLids) {
  FaceModel f = skin_only();
  const Vec3 l = fpp(f, "3.5"), r = fpp(f, "3.6");
  ASSERT_TRUE(complete_face(f).ok());
  expect_eye_fitted(f, PartKind::kEyeLeft, "3.5", {"3.1", "3.3", "3.7", "3.11"}, l);
  expect_eye_fitted(f, PartKind::kEyeRight, "3.6", {"3.2", "3.4", "3.8", "3.12"}, r);
  // Near the procedural head's own eyeballs (radius 12 mm, centres 31 mm off the midline).
  const Box b = box(f, part(f, PartKind::kEyeLeft));
  EXPECT_NEAR(0.5 * (b.hi[1] - b.lo[1]), 12, 2.5);
  EXPECT_NEAR(0.5 * (b.lo[0] + b.hi[0]), 31, 1);
}

TEST(CompleteFace, TeethAndTongueSitBehindTheLipsSizedByTheMouth) {
  FaceModel f = skin_only();
  ASSERT_TRUE(complete_face(f).ok());
  const double mw = f.fapus.mw * 1024, mns = f.fapus.mns * 1024;
  const Vec3 ui = fpp(f, "2.2"), li = fpp(f, "2.3");
  const double y_slit = 0.5 * (ui[1] + li[1]), z_lips = std::max(ui[2], li[2]);
  const Box up = box(f, part(f, PartKind::kTeethUpper)),
            lo = box(f, part(f, PartKind::kTeethLower));
  // Behind the lips, upper in front of the lower.
  EXPECT_LT(up.hi[2], z_lips);
  EXPECT_LT(lo.hi[2], up.hi[2]);
  // As wide as the mouth, symmetric.
  EXPECT_GT(up.hi[0], 0.35 * mw);
  EXPECT_LT(up.hi[0], 0.75 * mw);
  EXPECT_NEAR(up.hi[0], -up.lo[0], 0.02 * mw);
  // The upper crowns' edges just below the slit, roots above it; the lower edges at most a
  // tenth of MNS0 over it (behind the upper teeth: an overbite), the roots below.
  EXPECT_LT(up.lo[1], y_slit);
  EXPECT_GT(up.lo[1], y_slit - 0.3 * mns);
  EXPECT_GT(up.hi[1], y_slit + 0.3 * mns);
  EXPECT_LT(lo.hi[1], y_slit + 0.1 * mns);
  EXPECT_LT(lo.lo[1], y_slit - 0.3 * mns);
  // Feature points on them.
  for (const char* n : {"9.8", "9.10"})
    EXPECT_EQ(f.parts[f.vertex_part[f.feature_point(n)->vertex]].kind, PartKind::kTeethUpper) << n;
  for (const char* n : {"9.9", "9.11"})
    EXPECT_EQ(f.parts[f.vertex_part[f.feature_point(n)->vertex]].kind, PartKind::kTeethLower) << n;
  EXPECT_GT(fpp(f, "9.8")[1], fpp(f, "9.10")[1]);
  EXPECT_GT(fpp(f, "9.11")[1], fpp(f, "9.9")[1]);
  // The tongue: behind the lower incisors, below the slit, narrower than the mouth.
  const Box t = box(f, part(f, PartKind::kTongue));
  EXPECT_LT(t.hi[2], lo.hi[2]);
  EXPECT_LT(t.hi[1], y_slit);
  EXPECT_LT(t.hi[0], 0.5 * mw);
  for (const char* n : {"6.1", "6.2", "6.3", "6.4"})
    EXPECT_EQ(f.parts[f.vertex_part[f.feature_point(n)->vertex]].kind, PartKind::kTongue) << n;
  EXPECT_NEAR(fpp(f, "6.3")[0], -fpp(f, "6.4")[0], 1e-3 * mw);
  // Nothing touches the skin.
  for (PartKind k : {PartKind::kTeethUpper, PartKind::kTeethLower, PartKind::kTongue})
    EXPECT_GT(clearance(f, part(f, k)), 0.5) << part_kind_name(k);
}

TEST(CompleteFace, TheCavityClosesTheMouthBehindTheLips) {
  FaceModel f = skin_only();
  ASSERT_TRUE(complete_face(f).ok());
  const Part* m = named(f, "mouth");
  ASSERT_NE(m, nullptr);
  const Vec3 ui = fpp(f, "2.2"), li = fpp(f, "2.3");
  const double y_slit = 0.5 * (ui[1] + li[1]);
  const Box b = box(f, *m);
  EXPECT_LT(b.hi[2], std::max(ui[2], li[2]));
  EXPECT_LT(b.lo[1], y_slit - 10);
  EXPECT_GT(b.hi[1], y_slit + 5);
  EXPECT_GT(clearance(f, *m), 0.3);
  // Looking back through the slit's middle, the cavity is met (a triangle across x = 0,
  // y = y_slit facing the viewer), its floor region goes with the jaw.
  bool closes = false;
  for (uint32_t t = m->first_triangle; t < m->first_triangle + m->triangle_count && !closes; ++t) {
    const Vec3 a = vertex(f.positions, f.triangles[3 * t]),
               c = vertex(f.positions, f.triangles[3 * t + 1]),
               d = vertex(f.positions, f.triangles[3 * t + 2]);
    // 2D point-in-triangle at (0, y_slit), and the normal toward +z.
    const auto side = [&](Vec3 p, Vec3 q) {
      return (q[0] - p[0]) * (y_slit - p[1]) - (q[1] - p[1]) * (0 - p[0]);
    };
    const double s1 = side(a, c), s2 = side(c, d), s3 = side(d, a);
    const bool inside = (s1 >= 0 && s2 >= 0 && s3 >= 0) || (s1 <= 0 && s2 <= 0 && s3 <= 0);
    const double nz = (c[0] - a[0]) * (d[1] - a[1]) - (c[1] - a[1]) * (d[0] - a[0]);
    closes = inside && nz > 0 && a[2] < ui[2] - 10;
  }
  EXPECT_TRUE(closes);
  // Every vertex moves as the skin nearest to it: the floor with the lower mouth.
  int floor = 0, roof = 0;
  for (uint32_t v = m->first_vertex; v < m->first_vertex + m->vertex_count; ++v) {
    floor += f.vertex_region[v] == Region::kLowerMouth;
    roof += f.vertex_region[v] != Region::kLowerMouth && vertex(f.positions, v)[1] > y_slit;
    EXPECT_NE(f.vertex_region[v], Region::kEyeballLeft);
  }
  EXPECT_GT(floor, 20);
  EXPECT_GT(roof, 20);
}

TEST(CompleteFace, PartsPresentAreKept) {
  FaceModel f = head();
  auto added = complete_face(f);
  ASSERT_TRUE(added.ok());
  EXPECT_TRUE(added->empty());
  EXPECT_EQ(f.positions, head().positions);
  EXPECT_EQ(f.triangles, head().triangles);

  // Without the eyes only: the eyes come back, nothing else is added.
  FaceModel no_eyes = without(head(), {PartKind::kEyeLeft, PartKind::kEyeRight}, false);
  added = complete_face(no_eyes);
  ASSERT_TRUE(added.ok());
  EXPECT_EQ(added.value(), (std::vector<std::string>{"eye_left", "eye_right"}));
  testing::expect_well_formed(no_eyes);

  // Without the lower teeth and the tongue: those two; the upper teeth and the cavity stay.
  FaceModel partial = without(head(), {PartKind::kTeethLower, PartKind::kTongue}, false);
  const Box up_before = box(partial, part(partial, PartKind::kTeethUpper));
  added = complete_face(partial);
  ASSERT_TRUE(added.ok());
  EXPECT_EQ(added.value(), (std::vector<std::string>{"teeth_lower", "tongue"}));
  const Box up_after = box(partial, part(partial, PartKind::kTeethUpper));
  EXPECT_EQ(up_before.hi[2], up_after.hi[2]);
  EXPECT_EQ(partial.find_part(PartKind::kTeethUpper), 3);

  // Options leave parts out.
  FaceModel s = skin_only();
  CompleteOptions o;
  o.teeth = o.tongue = o.mouth = false;
  added = complete_face(s, o);
  ASSERT_TRUE(added.ok());
  EXPECT_EQ(added.value(), (std::vector<std::string>{"eye_left", "eye_right"}));
}

// The default head's teeth and tongue are complete_face's own (tools/headgen completes the
// head without them): taking them away and completing the head gives them back, vertex
// for vertex, with the same feature points.
TEST(CompleteFace, TheDefaultHeadsTeethAndTongueAreTheCompletedOnes) {
  auto loaded = load_default_face();
  if (!loaded.ok()) GTEST_SKIP() << loaded.error().to_string();
  const FaceModel& d = loaded.value();
  const std::set<PartKind> mouth = {PartKind::kTeethUpper, PartKind::kTeethLower,
                                    PartKind::kTongue};
  FaceModel f = without(d, mouth, false);
  CompleteOptions o;
  o.eyes = o.mouth = false;
  auto added = complete_face(f, o);
  ASSERT_TRUE(added.ok()) << added.error().to_string();
  ASSERT_EQ(added.value(), (std::vector<std::string>{"teeth_upper", "teeth_lower", "tongue"}));
  for (PartKind k : mouth) {
    const Part& want = part(d, k);
    const Part& got = part(f, k);
    ASSERT_EQ(got.vertex_count, want.vertex_count) << part_kind_name(k);
    ASSERT_EQ(got.triangle_count, want.triangle_count) << part_kind_name(k);
    double worst = 0;
    for (uint32_t v = 0; v < want.vertex_count; ++v)
      worst = std::max(worst, distance(vertex(d.positions, want.first_vertex + v),
                                       vertex(f.positions, got.first_vertex + v)));
    // Float positions in the PLY files: a micrometre.
    EXPECT_LT(worst, 1e-6) << part_kind_name(k);
    for (uint32_t t = 0; t < want.triangle_count; ++t)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(d.triangles[3 * (want.first_triangle + t) + c] - want.first_vertex,
                  f.triangles[3 * (got.first_triangle + t) + c] - got.first_vertex);
  }
  for (const char* n : {"9.8", "9.10", "9.11", "9.9", "6.1", "6.2", "6.3", "6.4"}) {
    const FeaturePoint* w = d.feature_point(n);
    const FeaturePoint* g = f.feature_point(n);
    ASSERT_GE(w->vertex, 0) << n;
    ASSERT_GE(g->vertex, 0) << n;
    const Part& pw = d.parts[d.vertex_part[static_cast<size_t>(w->vertex)]];
    const Part& pg = f.parts[f.vertex_part[static_cast<size_t>(g->vertex)]];
    EXPECT_EQ(pw.kind, pg.kind) << n;
    EXPECT_EQ(w->vertex - static_cast<int32_t>(pw.first_vertex),
              g->vertex - static_cast<int32_t>(pg.first_vertex))
        << n;
  }
}

TEST(CompleteFace, ACoarseFaceIsCompleted) {
  FaceModel f = coarse();
  ASSERT_LT(f.vertex_count(), 200u);
  const Vec3 l = fpp(f, "3.5");
  auto added = complete_face(f);
  ASSERT_TRUE(added.ok()) << added.error().to_string();
  EXPECT_EQ(added->size(), 6u);
  testing::expect_well_formed(f);
  expect_eye_fitted(f, PartKind::kEyeLeft, "3.5", {"3.1", "3.3", "3.7", "3.11"}, l);
  const double mw = f.fapus.mw * 1024;
  const Box up = box(f, part(f, PartKind::kTeethUpper));
  EXPECT_GT(up.hi[0], 0.25 * mw);
  EXPECT_LT(up.hi[2], fpp(f, "2.2")[2]);
}

// The coarse face's lips' hole is closed by seven long skin triangles (its lips' inner edge
// joined across to the corners and to a vertex behind one): they are taken out, and its
// teeth sit behind its lips as on the skin-only procedural head, not pushed back behind
// them (22 mm back they were hidden by the triangles, a dark sheet across the open mouth).
TEST(CompleteFace, ACoarseFacesMouthIsOpenedAndItsTeethSitBehindItsLips) {
  FaceModel f = coarse();
  const uint32_t before = f.parts[0].triangle_count;
  std::vector<std::string> warnings;
  CompleteOptions o;
  o.warn = [&](const std::string& w) { warnings.push_back(w); };
  ASSERT_TRUE(complete_face(f, o).ok());
  EXPECT_TRUE(warnings.empty()) << warnings[0];
  EXPECT_EQ(f.parts[0].triangle_count, before - 7);
  testing::expect_well_formed(f);
  const double s = f.fapus.mw * 1024 / 50;
  const double z_lips = std::max(fpp(f, "2.2")[2], fpp(f, "2.3")[2]);
  const Box up = box(f, part(f, PartKind::kTeethUpper)),
            low = box(f, part(f, PartKind::kTeethLower));
  EXPECT_GT(up.hi[2], z_lips - 8 * s);
  EXPECT_GT(low.hi[2], z_lips - 11 * s);
  // The skin-only procedural head keeps its skin whole (its lips' inner walls are short).
  FaceModel p = skin_only();
  const uint32_t skin = p.parts[0].triangle_count;
  ASSERT_TRUE(complete_face(p).ok());
  EXPECT_EQ(p.parts[0].triangle_count, skin);
}

TEST(CompleteFace, FollowsTheFacesUnits) {
  // The skin-only head in metres: the same parts, a thousandth of the size.
  FaceModel mm = skin_only(), m = skin_only();
  for (float& x : m.positions) x *= 0.001f;
  m.unit_mm = 1000;
  for (FeaturePoint& p : m.feature_points) {
    p.position.x *= 0.001;
    p.position.y *= 0.001;
    p.position.z *= 0.001;
  }
  auto fapus = fapu::compute_fapus(feature_point_set(m));
  ASSERT_TRUE(fapus.ok());
  m.fapus = fapus.value();
  ASSERT_TRUE(complete_face(mm).ok());
  ASSERT_TRUE(complete_face(m).ok());
  ASSERT_EQ(mm.parts.size(), m.parts.size());
  for (size_t i = 1; i < mm.parts.size(); ++i) {
    const Box a = box(mm, mm.parts[i]), b = box(m, m.parts[i]);
    EXPECT_NEAR(b.hi[0] * 1000, a.hi[0], 0.05) << mm.parts[i].name;
    EXPECT_NEAR(b.lo[1] * 1000, a.lo[1], 0.05) << mm.parts[i].name;
    EXPECT_NEAR(b.lo[2] * 1000, a.lo[2], 0.05) << mm.parts[i].name;
  }
}

TEST(CompleteFace, BareMeshWithoutFeaturePointsIsLeftAsItIs) {
  FaceModel f = skin_only();
  for (FeaturePoint& p : f.feature_points) p = {};
  f.fapus = {};
  std::vector<std::string> warnings;
  CompleteOptions o;
  o.warn = [&](const std::string& w) { warnings.push_back(w); };
  const size_t nv = f.vertex_count();
  auto added = complete_face(f, o);
  ASSERT_TRUE(added.ok());
  EXPECT_TRUE(added->empty());
  EXPECT_EQ(f.vertex_count(), nv);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("no FAPUs"), std::string::npos) << warnings[0];
}

// ---- motion: the added parts move with their FAPs like the procedural head's ----------

struct Moved {
  double max = 0;  // largest displacement of the part's vertices
  Vec3 mean{0, 0, 0};
};
Moved moved(const FaceModel& f, const Part& p, const std::vector<float>& pos) {
  Moved m;
  for (uint32_t v = p.first_vertex; v < p.first_vertex + p.vertex_count; ++v) {
    const Vec3 a = vertex(f.positions, v), b{pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]};
    m.max = std::max(m.max, distance(a, b));
    m.mean = {m.mean[0] + (b[0] - a[0]) / p.vertex_count,
              m.mean[1] + (b[1] - a[1]) / p.vertex_count,
              m.mean[2] + (b[2] - a[2]) / p.vertex_count};
  }
  return m;
}

// A fresh driver per call (no FAP held from the call before), its coefficients and
// corrective shapes read back from the test binary's shared cache folder
// (tests/shared_cache_dir.h) after the first call on the same face computed them.
std::vector<float> apply(const FaceModel& f, std::initializer_list<std::pair<int, int>> faps) {
  drive::DriverSettings ds;
  ds.deform.cache_dir = shared_test_cache_dir();
  auto driver = drive::Driver::create(f, ds);
  EXPECT_TRUE(driver.ok()) << driver.error().to_string();
  std::vector<float> pos(f.positions.size());
  if (!driver.ok()) return f.positions;
  codec::FapFrame frame;
  for (auto [fap, value] : faps) frame.set(fap, value);
  (*driver)->apply(frame, pos, {});
  return pos;
}

// The coarse face's cavity stays inside its chin when the mouth opens (viseme aa): looking
// forward from every cavity vertex 5 MNS under the opened lower lip (2.3 deformed), the
// deformed skin is in front of it (with a 2 mm margin the chin's big triangles, bent by the
// jaw, cut the cavity's floor: two dark slivers under the chin). The vertices between that
// and the neutral lip's height are behind the opened mouth: nothing is in front of them
// once the skin's triangles that closed the lips' hole are taken out.
TEST(CompleteFace, TheCoarseFacesCavityStaysInsideItsChinWhenTheMouthOpens) {
  FaceModel f = coarse();
  ASSERT_TRUE(complete_face(f).ok());
  const Part* mouth = named(f, "mouth");
  ASSERT_NE(mouth, nullptr);
  auto driver = drive::Driver::create(f);
  ASSERT_TRUE(driver.ok()) << driver.error().to_string();
  codec::FapFrame frame;
  frame.mask[0] = codec::FapMask::kPresent;
  frame.viseme.select1 = frame.viseme.select2 = 10;
  frame.viseme.blend = 63;
  std::vector<float> pos(f.positions.size());
  (*driver)->apply(frame, pos, {});
  const auto at = [&](uint32_t v) { return Vec3{pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]}; };
  const Part& skin = f.parts[0];
  // Whether the ray o + t (0, 0, 1), t > 0, meets a skin triangle.
  const auto skin_ahead = [&](Vec3 o) {
    for (uint32_t t = skin.first_triangle; t < skin.first_triangle + skin.triangle_count; ++t) {
      const Vec3 a = at(f.triangles[3 * t]), b = at(f.triangles[3 * t + 1]),
                 c = at(f.triangles[3 * t + 2]);
      // Barycentric test in the xy plane, then the hit's z.
      const double d = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
      if (std::abs(d) < 1e-12) continue;
      const double l1 = ((b[1] - c[1]) * (o[0] - c[0]) + (c[0] - b[0]) * (o[1] - c[1])) / d;
      const double l2 = ((c[1] - a[1]) * (o[0] - c[0]) + (a[0] - c[0]) * (o[1] - c[1])) / d;
      const double l3 = 1 - l1 - l2;
      if (l1 < 0 || l2 < 0 || l3 < 0) continue;
      if (l1 * a[2] + l2 * b[2] + l3 * c[2] > o[2]) return true;
    }
    return false;
  };
  const FeaturePoint* lip = f.feature_point("2.3");
  ASSERT_TRUE(lip != nullptr && lip->vertex >= 0);
  const double y_lip = at(static_cast<uint32_t>(lip->vertex))[1] - 5 * f.fapus.mns * 1024 / 18;
  int checked = 0;
  for (uint32_t v = mouth->first_vertex; v < mouth->first_vertex + mouth->vertex_count; ++v) {
    if (at(v)[1] > y_lip) continue;
    ++checked;
    EXPECT_TRUE(skin_ahead(at(v))) << "cavity vertex " << v << " is in front of the chin";
  }
  EXPECT_GT(checked, 10);
}

TEST(CompleteFace, AddedPartsMoveWithTheirFaps) {
  FaceModel f = skin_only();
  ASSERT_TRUE(complete_face(f).ok());
  const Part& eye_l = part(f, PartKind::kEyeLeft);
  const Part& eye_r = part(f, PartKind::kEyeRight);
  const Part& up = part(f, PartKind::kTeethUpper);
  const Part& lo = part(f, PartKind::kTeethLower);
  const Part& tongue = part(f, PartKind::kTongue);
  const Part& mouth = *named(f, "mouth");

  // FAP 23 yaw_l_eyeball: the left eye turns (its pupil moves sideways), the right stays.
  {
    const auto pos = apply(f, {{23, 20000}, {24, 0}});  // 0.2 rad; 24 sent as 0
    const uint32_t pupil = static_cast<uint32_t>(f.feature_point("3.5")->vertex);
    EXPECT_GT(std::abs(pos[3 * pupil] - f.positions[3 * pupil]), 1.0);
    EXPECT_LT(moved(f, eye_r, pos).max, 1e-4);
    EXPECT_LT(moved(f, up, pos).max, 1e-4);
    // The eyeball turns about its centre: every vertex keeps its distance from it.
    const Vec3 c = ball_centre(f, eye_l);
    for (uint32_t v = eye_l.first_vertex; v < eye_l.first_vertex + eye_l.vertex_count; ++v)
      EXPECT_NEAR(distance({pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]}, c),
                  distance(vertex(f.positions, v), c), 0.02);
  }
  // FAP 26 pitch_r_eyeball: the right eye.
  {
    const auto pos = apply(f, {{26, 20000}, {25, 0}});
    EXPECT_GT(moved(f, eye_r, pos).max, 1.0);
    EXPECT_LT(moved(f, eye_l, pos).max, 1e-4);
  }
  // FAP 29 dilate_l_pupil: the iris rings of the left eye move, its back does not.
  {
    const auto pos = apply(f, {{29, 300}});
    EXPECT_GT(moved(f, eye_l, pos).max, 0.1);
    uint32_t back = eye_l.first_vertex;
    for (uint32_t v = eye_l.first_vertex; v < eye_l.first_vertex + eye_l.vertex_count; ++v)
      if (f.positions[3 * v + 2] < f.positions[3 * back + 2]) back = v;
    EXPECT_EQ(pos[3 * back + 2], f.positions[3 * back + 2]);
  }
  // FAP 3 open_jaw: the lower teeth, the tongue and the cavity's floor go down; the upper
  // teeth stay, and the cavity's roof moves less than its floor.
  {
    const auto pos = apply(f, {{3, 600}});
    EXPECT_LT(moved(f, lo, pos).mean[1], -2.0);
    EXPECT_LT(moved(f, tongue, pos).mean[1], -2.0);
    EXPECT_LT(moved(f, up, pos).max, 1e-4);
    double floor_dy = 0, roof_dy = 0;
    int nf = 0, nr = 0;
    for (uint32_t v = mouth.first_vertex; v < mouth.first_vertex + mouth.vertex_count; ++v) {
      const double dy = pos[3 * v + 1] - f.positions[3 * v + 1];
      if (f.vertex_region[v] == Region::kLowerMouth) {
        floor_dy += dy;
        ++nf;
      } else if (f.positions[3 * v + 1] > fpp(f, "2.2")[1]) {
        roof_dy += dy;
        ++nr;
      }
    }
    EXPECT_LT(floor_dy / std::max(nf, 1), -1.0);
    EXPECT_GT(roof_dy / std::max(nr, 1), 0.5 * floor_dy / std::max(nf, 1));
  }
  // FAP 14 thrust_jaw and 15 shift_jaw move the lower teeth forward and sideways.
  {
    const auto pos = apply(f, {{14, 300}});
    EXPECT_GT(moved(f, lo, pos).mean[2], 0.5);
    const auto pos2 = apply(f, {{15, 300}});
    EXPECT_GT(std::abs(moved(f, lo, pos2).mean[0]), 0.5);
  }
  // FAP 44 raise_tongue_tip (6.1 lifted) moves the tongue.
  {
    const auto pos = apply(f, {{44, 300}});
    EXPECT_GT(moved(f, tongue, pos).max, 0.5);
  }
}

}  // namespace
}  // namespace m4face::face
