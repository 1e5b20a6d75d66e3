// The fast vertex normals (NormalBuilder, normals.h) against the scalar reference
// (face::smooth_normals) on the procedural head in a jittered pose: every vertex, a subset, the
// sparse masks, and the builder made from the face's topology and from bare triangles.
#include "normals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "m4face/face/geometry.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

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

}  // namespace
}  // namespace m4face::deform
