// The fast vertex normals (NormalBuilder, normals.h) against the scalar reference
// (face::smooth_normals, area-weighted) on the procedural head in a jittered pose: every
// vertex, a subset, the sparse masks, and the builder made from the face's topology and from
// bare triangles; then on random meshes and on the default head, and the fast deformer's
// normals against the reference normals of its own positions.
//
// Tolerances (per coordinate of a unit normal): the builder forms the same float triangle
// normals as the reference (same edges, same cross product) and sums them in the same
// triangle order, but normalises by a multiply with 1 / sqrt where the reference divides:
// kBuilderTolerance, a few float ulps (seen: 6e-8 on every mesh here). The fast deformer also turns
// a vertex's neutral normal by its rigid transform where nothing else moved, instead of recomputing
// it from the turned, float-rounded positions: kDeformerTolerance (seen with a head turn: 1.7e-4 on
// the default head, whose commissure triangles are under a millimetre at 1.5 m coordinates, 3.8e-6
// on the procedural head; 6e-8 without rigid motion).
#include "normals.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "m4face/deform/control_points.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/geometry.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

constexpr float kBuilderTolerance = 1e-6f;
constexpr float kDeformerTolerance = 1e-3f;

struct Pose {
  std::vector<float> positions;  // #V by 3
  std::vector<V4f> positions4;   // #V, fourth lane 0
  std::vector<float> reference;  // face::smooth_normals
};

Pose jittered(const face::FaceModel& f, unsigned seed) {
  Pose p;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-0.3f, 0.3f);
  p.positions = f.positions;
  for (float& x : p.positions) x += jitter(rng);
  for (size_t v = 0; v < f.vertex_count(); ++v)
    p.positions4.push_back(
        V4f{p.positions[3 * v], p.positions[3 * v + 1], p.positions[3 * v + 2], 0});
  p.reference.resize(p.positions.size());
  face::smooth_normals(p.positions, f.triangles, p.reference);
  return p;
}

void expect_near(const std::vector<float>& got, const std::vector<float>& want, size_t v) {
  for (size_t k = 0; k < 3; ++k) ASSERT_NEAR(got[3 * v + k], want[3 * v + k], 2e-5f) << v;
}

TEST(Normals, FastMatchesTheReferenceOnEveryVertex) {
  const face::FaceModel& f = test::procedural_head();
  ASSERT_TRUE(f.topology.describes(f.triangles, f.vertex_count()));
  const Pose p = jittered(f, 1);
  std::vector<uint32_t> all(f.vertex_count());
  for (uint32_t v = 0; v < all.size(); ++v) all[v] = v;
  for (const bool from_topology : {true, false}) {
    NormalBuilder b = from_topology ? NormalBuilder(f.topology, f.triangles, all)
                                    : NormalBuilder(f.vertex_count(), f.triangles, all);
    std::vector<float> fast(p.positions.size(), -7.0f);
    b.compute(p.positions4, fast);
    for (size_t v = 0; v < f.vertex_count(); ++v) expect_near(fast, p.reference, v);
  }
}

// A subset with masks: only the vertices whose mask meets `moved` are written, each as
// the reference says; the others keep what the array held.
TEST(Normals, SparseMasksWriteOnlyTheirVertices) {
  const face::FaceModel& f = test::procedural_head();
  const Pose p = jittered(f, 2);
  std::vector<uint32_t> some;
  std::vector<uint64_t> deps;
  for (uint32_t v = 0; v < f.vertex_count(); v += 3) {
    some.push_back(v);
    deps.push_back(uint64_t{1} << (v % 4));
  }
  NormalBuilder b(f.topology, f.triangles, some, deps);
  std::vector<float> fast(p.positions.size(), -7.0f);
  b.compute(p.positions4, fast, uint64_t{0b0101});
  std::vector<bool> written(f.vertex_count(), false);
  for (size_t j = 0; j < some.size(); ++j) written[some[j]] = (deps[j] & 0b0101) != 0;
  for (size_t v = 0; v < f.vertex_count(); ++v) {
    if (written[v]) {
      expect_near(fast, p.reference, v);
    } else {
      for (size_t k = 0; k < 3; ++k) ASSERT_EQ(fast[3 * v + k], -7.0f) << v;
    }
  }
}

// A vertex on no triangle and one whose triangles are degenerate get (0, 0, 1), as in
// the reference.
TEST(Normals, IsolatedAndDegenerateVertices) {
  const std::vector<float> pos = {0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 5, 5, 2, 2, 2};
  const std::vector<uint32_t> tris = {0, 1, 2, 4, 4, 4};
  std::vector<float> ref(pos.size());
  face::smooth_normals(pos, tris, ref);
  std::vector<V4f> pos4;
  for (size_t v = 0; v < 5; ++v) pos4.push_back(V4f{pos[3 * v], pos[3 * v + 1], pos[3 * v + 2], 0});
  const std::vector<uint32_t> all = {0, 1, 2, 3, 4};
  std::vector<float> fast(pos.size());
  NormalBuilder(face::build_topology(tris, 5), tris, all).compute(pos4, fast);
  for (size_t v = 0; v < 5; ++v) expect_near(fast, ref, v);
  EXPECT_EQ(fast[3 * 3 + 2], 1.0f);
  EXPECT_EQ(fast[3 * 4 + 2], 1.0f);
  EXPECT_EQ(fast[2], 1.0f);  // the triangle faces +z
}

// The double overload (the default head's builder, tools/headgen): the same computation on
// double positions. Where the float edges are exact in double too (small integers) and the
// sums need no rounding, it gives the float overload's normals to float rounding, the same
// (0, 0, 1) for an isolated or degenerate vertex, and unit length everywhere.
TEST(Normals, DoublePositionsGiveTheSameNormals) {
  const std::vector<float> pos = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 2, 5, 5, 5, 2, 2, 2};
  const std::vector<uint32_t> tris = {0, 1, 2, 1, 3, 2, 5, 5, 5, 0, 2, 9};  // 9: no vertex
  std::vector<float> ref(pos.size());
  face::smooth_normals(pos, tris, ref);
  const std::vector<double> pos_d(pos.begin(), pos.end());
  std::vector<double> got(pos.size(), -7.0);
  face::smooth_normals(pos_d, tris, got);
  for (size_t i = 0; i < ref.size(); ++i) EXPECT_NEAR(got[i], ref[i], 1e-7) << i;
  for (size_t v = 0; v < 6; ++v)
    EXPECT_NEAR(std::hypot(got[3 * v], got[3 * v + 1], got[3 * v + 2]), 1.0, 1e-15) << v;
  EXPECT_EQ(got[3 * 4 + 2], 1.0);  // on no triangle
  EXPECT_EQ(got[3 * 5 + 2], 1.0);  // on a degenerate triangle only
  // Double positions are used as they are, not rounded to float: a sliver 1e-12 high at
  // y = 1 (flat in float, which gives it the degenerate (0, 0, 1)) faces -z.
  const std::vector<double> sliver = {0, 1, 0, 1, 1, 0, 0.5, 1 + 1e-12, 0};
  std::vector<double> n(9);
  face::smooth_normals(sliver, std::vector<uint32_t>{0, 2, 1}, n);
  EXPECT_EQ(n[2], -1.0);
}

std::vector<V4f> padded(const std::vector<float>& positions) {
  std::vector<V4f> p4;
  for (size_t v = 0; 3 * v < positions.size(); ++v)
    p4.push_back(V4f{positions[3 * v], positions[3 * v + 1], positions[3 * v + 2], 0});
  return p4;
}

// The largest coordinate difference between the builder's normals (every vertex) and the
// reference's, on one mesh.
float builder_error(const std::vector<float>& positions, const std::vector<uint32_t>& triangles) {
  const size_t nv = positions.size() / 3;
  std::vector<float> ref(positions.size()), fast(positions.size(), -7.0f);
  face::smooth_normals(positions, triangles, ref);
  std::vector<uint32_t> all(nv);
  for (uint32_t v = 0; v < nv; ++v) all[v] = v;
  NormalBuilder(nv, triangles, all).compute(padded(positions), fast);
  float worst = 0;
  for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(fast[i] - ref[i]));
  return worst;
}

// Random meshes: height fields (a grid, jittered, its triangles shuffled and some turned
// over) and triangle soups (random corners, some triangles degenerate, some vertices on
// none), at scales from 1e-3 to 1e3 and offset from the origin by up to 100 times their size.
TEST(Normals, FastMatchesTheReferenceOnRandomMeshes) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::uniform_real_distribution<double> exponent(-3, 3);
  float worst = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const float scale = static_cast<float>(std::pow(10.0, exponent(rng)));
    const float offset[3] = {100 * scale * unit(rng), 100 * scale * unit(rng), scale * unit(rng)};
    std::vector<float> pos;
    std::vector<uint32_t> tris;
    if (trial % 2 == 0) {
      const uint32_t w = 5 + static_cast<uint32_t>(rng() % 30),
                     h = 5 + static_cast<uint32_t>(rng() % 30);
      for (uint32_t y = 0; y < h; ++y) {
        for (uint32_t x = 0; x < w; ++x) {
          pos.insert(pos.end(), {offset[0] + scale * (float(x) + 0.3f * unit(rng)),
                                 offset[1] + scale * (float(y) + 0.3f * unit(rng)),
                                 offset[2] + scale * 2.0f * unit(rng)});
        }
      }
      std::vector<std::array<uint32_t, 3>> t;
      for (uint32_t y = 0; y + 1 < h; ++y) {
        for (uint32_t x = 0; x + 1 < w; ++x) {
          const uint32_t a = y * w + x, b = a + 1, c = a + w, d = c + 1;
          t.push_back({a, b, d});
          t.push_back({a, d, c});
        }
      }
      std::shuffle(t.begin(), t.end(), rng);
      for (auto& tri : t) {
        if (rng() % 8 == 0) std::swap(tri[1], tri[2]);
        tris.insert(tris.end(), tri.begin(), tri.end());
      }
    } else {
      const uint32_t nv = 20 + static_cast<uint32_t>(rng() % 200);
      for (uint32_t v = 0; v < nv; ++v) {
        for (int k = 0; k < 3; ++k) pos.push_back(offset[k] + scale * unit(rng));
      }
      const uint32_t nt = nv + static_cast<uint32_t>(rng() % (2 * nv));
      for (uint32_t t = 0; t < nt; ++t) {
        uint32_t a = rng() % nv, b = rng() % nv, c = rng() % nv;
        if (a == b || b == c || a == c) continue;
        if (rng() % 10 == 0) {  // degenerate: c on the line through a and b
          for (int k = 0; k < 3; ++k) pos[3 * c + k] = 0.5f * (pos[3 * a + k] + pos[3 * b + k]);
        }
        tris.insert(tris.end(), {a, b, c});
      }
    }
    const float e = builder_error(pos, tris);
    ASSERT_LE(e, kBuilderTolerance) << "trial " << trial << ", scale " << scale;
    worst = std::max(worst, e);
  }
  RecordProperty("worst_error", (std::ostringstream() << worst).str());
}

// The default head (the real mesh the player shows), neutral and jittered by up to 0.3 mm.
TEST(Normals, FastMatchesTheReferenceOnTheDefaultHead) {
  auto f = face::load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  EXPECT_LE(builder_error(f->positions, f->triangles), kBuilderTolerance);
  const Pose p = jittered(f.value(), 3);
  EXPECT_LE(builder_error(p.positions, f->triangles), kBuilderTolerance);
}

// The fast deformer's normals (the builder where a normal's sources moved, the neutral normal
// turned by its rigid transform elsewhere) against the reference normals of the positions it
// returns, in poses that exercise each: random displacements, with and without head, jaw and
// eye motion.
void expect_deformer_normals_match(const face::FaceModel& f, const ControlPointDesign& d) {
  auto deformer = test::make_deformer(f, d);
  ASSERT_NE(deformer, nullptr);
  const double mns = f.fapus.mns > 0 ? f.fapus.mns : 1e-3 * test::head_size(f);
  std::mt19937 rng(5);
  std::vector<float> pos(f.positions.size()), nrm(pos.size()), ref(pos.size());
  for (int trial = 0; trial < 6; ++trial) {
    const std::vector<double> disp =
        test::random_displacements(d, (trial % 3 == 0 ? 0 : 300) * mns, rng);
    RigidMotion rigid;
    if (trial % 2 == 1) {
      rigid.head_yaw = 0.3;
      rigid.head_pitch = -0.2;
      rigid.jaw_open = 400 * mns;
      rigid.eye_yaw = {0.2, -0.1};
    }
    deformer->apply(disp, rigid, pos, nrm);
    face::smooth_normals(pos, f.triangles, ref);
    float worst = 0;
    for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(nrm[i] - ref[i]));
    EXPECT_LE(worst, kDeformerTolerance) << "trial " << trial;
    ::testing::Test::RecordProperty(
        "worst_error_" + std::to_string(f.vertex_count()) + "_" + std::to_string(trial),
        (std::ostringstream() << worst).str());
  }
}

TEST(Normals, FastDeformerMatchesTheReferenceOfItsPositions) {
  expect_deformer_normals_match(test::procedural_head(), test::procedural_design());
  auto f = face::load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  auto d = design_control_points(f.value());
  ASSERT_TRUE(d.ok()) << d.error().to_string();
  expect_deformer_normals_match(f.value(), d.value());
}

// FaceModel::normals at load (face::compute_normals) are the reference's computation summed
// in double: the reference's to float rounding.
TEST(Normals, LoadNormalsAreTheReferenceToFloatRounding) {
  face::FaceModel f = test::procedural_head();
  face::compute_normals(f);
  std::vector<float> ref(f.positions.size());
  face::smooth_normals(f.positions, f.triangles, ref);
  for (size_t i = 0; i < ref.size(); ++i) ASSERT_NEAR(f.normals[i], ref[i], 1e-5f) << i;
}

}  // namespace
}  // namespace m4face::deform
