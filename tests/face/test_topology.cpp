// face::Topology (topology.h): one-rings, corners, edges and flags of tiny meshes whose
// answers are known by hand, and of the procedural head against a brute-force count.
#include "m4face/face/topology.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <vector>

#include "m4face/face/geometry.h"
#include "m4face/face/mesh_io.h"
#include "m4face/face/procedural_head.h"

namespace m4face::face {
namespace {

using V = std::vector<uint32_t>;

V ring(const Topology& t, uint32_t v) {
  const auto r = t.one_ring(v);
  return V(r.begin(), r.end());
}
V corners(const Topology& t, uint32_t v) {
  const auto c = t.vertex_corners(v);
  return V(c.begin(), c.end());
}
// The uses of edge (a, b), 0 when there is no such edge.
uint32_t uses(const Topology& t, uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  for (size_t e = 0; e < t.edge_count(); ++e)
    if (t.edges[2 * e] == a && t.edges[2 * e + 1] == b) return t.edge_uses[e];
  return 0;
}

// The sides of edge (a, b) that run from min(a, b) to max(a, b); -1 when there is no edge.
int forward(const Topology& t, uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  for (size_t e = 0; e < t.edge_count(); ++e)
    if (t.edges[2 * e] == a && t.edges[2 * e + 1] == b) return static_cast<int>(t.edge_forward[e]);
  return -1;
}
bool all_wound_once(const Topology& t) {
  for (size_t e = 0; e < t.edge_count(); ++e)
    if (!t.is_wound_once(e)) return false;
  return true;
}

TEST(Topology, OneTriangle) {
  const V tris = {0, 1, 2};
  const Topology t = build_topology(tris, 3);
  EXPECT_EQ(t.vertex_count, 3u);
  EXPECT_EQ(t.triangle_count, 1u);
  EXPECT_EQ(ring(t, 0), (V{1, 2}));
  EXPECT_EQ(ring(t, 1), (V{0, 2}));
  EXPECT_EQ(ring(t, 2), (V{0, 1}));
  EXPECT_EQ(corners(t, 0), (V{0}));
  EXPECT_EQ(corners(t, 2), (V{2}));
  EXPECT_EQ(t.edges, (V{0, 1, 0, 2, 1, 2}));
  EXPECT_EQ(t.edge_uses, (V{1, 1, 1}));
  for (uint32_t v = 0; v < 3; ++v) EXPECT_EQ(t.vertex_flags[v], Topology::kBoundary) << v;
}

TEST(Topology, ClosedTetrahedronHasNoBoundary) {
  const V tris = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2};
  const Topology t = build_topology(tris, 4);
  EXPECT_EQ(t.edge_count(), 6u);
  for (uint32_t u : t.edge_uses) EXPECT_EQ(u, 2u);
  for (uint32_t v = 0; v < 4; ++v) {
    EXPECT_EQ(t.vertex_flags[v], 0) << v;
    EXPECT_EQ(t.one_ring(v).size(), 3u);
    EXPECT_EQ(t.vertex_corners(v).size(), 3u);
  }
  EXPECT_EQ(ring(t, 3), (V{0, 1, 2}));
  // Corners ascending: vertex 3 is corner 5 (triangle 1), 8 (triangle 2), 10 (triangle 3).
  EXPECT_EQ(corners(t, 3), (V{5, 8, 10}));
}

// A hexagon fan around vertex 0: 0 is interior, the rim is boundary.
TEST(Topology, FanInteriorAndRim) {
  V tris;
  for (uint32_t i = 0; i < 6; ++i) tris.insert(tris.end(), {0, 1 + i, 1 + (i + 1) % 6});
  const Topology t = build_topology(tris, 7);
  EXPECT_EQ(ring(t, 0), (V{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(ring(t, 1), (V{0, 2, 6}));
  EXPECT_EQ(t.vertex_flags[0], 0);
  for (uint32_t v = 1; v < 7; ++v) EXPECT_EQ(t.vertex_flags[v], Topology::kBoundary) << v;
  EXPECT_EQ(uses(t, 0, 3), 2u);
  EXPECT_EQ(uses(t, 3, 4), 1u);
  EXPECT_EQ(uses(t, 1, 4), 0u);
}

TEST(Topology, EdgeOfThreeTrianglesIsNonManifold) {
  const V tris = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  const Topology t = build_topology(tris, 5);
  EXPECT_EQ(uses(t, 0, 1), 3u);
  EXPECT_TRUE(t.vertex_flags[0] & Topology::kNonManifold);
  EXPECT_TRUE(t.vertex_flags[1] & Topology::kNonManifold);
  EXPECT_EQ(t.vertex_flags[2], Topology::kBoundary);
  EXPECT_EQ(ring(t, 0), (V{1, 2, 3, 4}));
}

// Two triangles that share vertex 0 only: two fans meet there.
TEST(Topology, BowTieVertexIsNonManifold) {
  const V tris = {0, 1, 2, 0, 3, 4};
  const Topology t = build_topology(tris, 5);
  EXPECT_EQ(t.vertex_flags[0], Topology::kBoundary | Topology::kNonManifold);
  EXPECT_EQ(t.vertex_flags[1], Topology::kBoundary);
  EXPECT_EQ(ring(t, 0), (V{1, 2, 3, 4}));
}

TEST(Topology, IsolatedVertexHasNothing) {
  const V tris = {0, 1, 2};
  const Topology t = build_topology(tris, 5);
  for (uint32_t v : {3u, 4u}) {
    EXPECT_TRUE(t.one_ring(v).empty());
    EXPECT_TRUE(t.vertex_corners(v).empty());
    EXPECT_EQ(t.vertex_flags[v], Topology::kIsolated);
  }
  EXPECT_EQ(t.ring_offsets.size(), 6u);
  EXPECT_EQ(t.corner_offsets.back(), 3u);
}

// Two tetrahedra (vertices 0-3 and 4-7): no ring, corner or edge crosses between them.
TEST(Topology, PartsStayApart) {
  V tris = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2};
  for (size_t i = 0; i < 12; ++i) tris.push_back(tris[i] + 4);
  const Topology t = build_topology(tris, 8);
  EXPECT_EQ(t.edge_count(), 12u);
  for (uint32_t v = 0; v < 8; ++v) {
    for (uint32_t w : t.one_ring(v)) EXPECT_EQ(w / 4, v / 4) << v << " " << w;
    for (uint32_t c : t.vertex_corners(v)) EXPECT_EQ(c / 12, v / 4) << v << " " << c;
    EXPECT_EQ(t.vertex_flags[v], 0);
  }
  EXPECT_EQ(ring(t, 5), (V{4, 6, 7}));
}

// A triangle naming a vertex twice: two corners, no edge to itself.
TEST(Topology, DegenerateTriangle) {
  const V tris = {0, 0, 1, 0, 1, 2};
  const Topology t = build_topology(tris, 3);
  EXPECT_EQ(corners(t, 0), (V{0, 1, 3}));
  EXPECT_EQ(ring(t, 0), (V{1, 2}));
  EXPECT_EQ(uses(t, 0, 0), 0u);
  EXPECT_EQ(uses(t, 0, 1), 3u);  // two sides of the degenerate triangle, one of the other
}

TEST(Topology, TrianglesOutOfRangeAreLeftOut) {
  const V tris = {0, 1, 2, 0, 2, 9, 2, 1};
  const Topology t = build_topology(tris, 3);
  EXPECT_EQ(t.triangle_count, 2u);
  EXPECT_EQ(t.corners.size(), 3u);
  EXPECT_EQ(ring(t, 2), (V{0, 1}));
  EXPECT_EQ(t.edge_count(), 3u);
}

TEST(Topology, DescribesOnlyItsOwnTriangles) {
  V tris = {0, 1, 2, 0, 2, 3};
  const Topology t = build_topology(tris, 4);
  EXPECT_TRUE(t.describes(tris, 4));
  EXPECT_FALSE(t.describes(tris, 5));
  tris[4] = 1;
  EXPECT_FALSE(t.describes(tris, 4));
  tris[4] = 2;
  tris.insert(tris.end(), {1, 3, 2});
  EXPECT_FALSE(t.describes(tris, 4));
}

// Directions (edge_forward): an open boundary, a consistent pair, a flipped triangle, an edge
// of three triangles.
TEST(Topology, EdgeDirections) {
  {  // One triangle (all boundary): 0->1 and 1->2 forward, 2->0 back.
    const Topology t = build_topology(V{0, 1, 2}, 3);
    EXPECT_EQ(forward(t, 0, 1), 1);
    EXPECT_EQ(forward(t, 1, 2), 1);
    EXPECT_EQ(forward(t, 0, 2), 0);
    EXPECT_TRUE(all_wound_once(t));
  }
  {  // Two triangles wound alike cross edge 0-2 once each way.
    const Topology t = build_topology(V{0, 1, 2, 0, 2, 3}, 4);
    EXPECT_EQ(uses(t, 0, 2), 2u);
    EXPECT_EQ(forward(t, 0, 2), 1);
    EXPECT_TRUE(all_wound_once(t));
  }
  {  // The second triangle flipped: both sides of edge 0-2 run 2->0.
    const Topology t = build_topology(V{0, 1, 2, 0, 3, 2}, 4);
    EXPECT_EQ(uses(t, 0, 2), 2u);
    EXPECT_EQ(forward(t, 0, 2), 0);
    EXPECT_FALSE(all_wound_once(t));
  }
  {  // Edge 0-1 of three triangles: 0->1 twice, 1->0 once.
    const Topology t = build_topology(V{0, 1, 2, 1, 0, 3, 0, 1, 4}, 5);
    EXPECT_EQ(uses(t, 0, 1), 3u);
    EXPECT_EQ(forward(t, 0, 1), 2);
    EXPECT_FALSE(all_wound_once(t));
  }
  {  // A degenerate triangle (2, 2, 1): its side 2->2 is no edge; 2->1 and 1->2 both are.
    const Topology t = build_topology(V{0, 1, 2, 2, 2, 1}, 3);
    EXPECT_EQ(t.edge_count(), 3u);
    EXPECT_EQ(uses(t, 1, 2), 3u);
    EXPECT_EQ(forward(t, 1, 2), 2);  // 1->2 of both triangles
  }
}

// check_manifold (mesh_io.h), which reads those directions: its error and its warning.
TEST(CheckManifold, FlippedNonManifoldAndOpen) {
  std::vector<std::string> warnings;
  const WarnFn warn = [&](const std::string& w) { warnings.push_back(w); };
  // An open boundary (one triangle, a consistent pair): fine, no warning.
  EXPECT_TRUE(check_manifold(V{0, 1, 2}, 3, "m.obj", warn).ok());
  EXPECT_TRUE(check_manifold(V{0, 1, 2, 0, 2, 3}, 4, "m.obj", warn).ok());
  EXPECT_TRUE(warnings.empty());
  // A flipped triangle: accepted with one warning naming the first such edge.
  EXPECT_TRUE(check_manifold(V{0, 1, 2, 0, 3, 2, 0, 4, 3}, 5, "m.obj", warn).ok());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0],
            "m.obj: triangles around edge 0-2 are wound inconsistently (some faces point inward)");
  // A non-manifold edge: the error names it and its uses.
  const Status nm = check_manifold(V{0, 1, 2, 1, 0, 3, 0, 1, 4}, 5, "m.obj", warn);
  ASSERT_FALSE(nm.ok());
  EXPECT_EQ(nm.error().kind, ErrorKind::kInvalid);
  EXPECT_EQ(nm.error().to_string(),
            "m.obj: the mesh is not manifold: edge 0-1 is used by 3 triangles");
  // An index out of range.
  const Status oor = check_manifold(V{0, 1, 7}, 3, "m.obj", warn);
  ASSERT_FALSE(oor.ok());
  EXPECT_EQ(oor.error().kind, ErrorKind::kOutOfRange);
  EXPECT_EQ(warnings.size(), 1u);
}

// The edges as build_topology made them before it bucketed the sides by their lower vertex
// (the scalar reference): every side between two different vertices as (low << 32 | high),
// sorted, and the keys of the sides that run low -> high sorted too, counted per edge.
struct RefEdges {
  V edges, uses, forward;
};
RefEdges reference_edges(const V& triangles, size_t nv) {
  const size_t nc = triangles.size() - triangles.size() % 3;
  std::vector<uint8_t> bad(nc / 3, 0);
  for (size_t c = 0; c < nc; ++c)
    if (triangles[c] >= nv) bad[c / 3] = 1;
  std::vector<uint64_t> sides, forward_sides;
  for (size_t c = 0; c < nc; ++c) {
    const uint32_t a = triangles[c], b = triangles[c - c % 3 + (c + 1) % 3];
    if (a == b || bad[c / 3]) continue;
    const uint64_t key = uint64_t{std::min(a, b)} << 32 | std::max(a, b);
    sides.push_back(key);
    if (a < b) forward_sides.push_back(key);
  }
  std::sort(sides.begin(), sides.end());
  std::sort(forward_sides.begin(), forward_sides.end());
  RefEdges r;
  size_t f = 0;
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    while (j < sides.size() && sides[j] == sides[i]) ++j;
    uint32_t fw = 0;
    for (; f < forward_sides.size() && forward_sides[f] == sides[i]; ++f) ++fw;
    r.edges.push_back(static_cast<uint32_t>(sides[i] >> 32));
    r.edges.push_back(static_cast<uint32_t>(sides[i]));
    r.uses.push_back(static_cast<uint32_t>(j - i));
    r.forward.push_back(fw);
    i = j;
  }
  return r;
}

void expect_reference_edges(const V& triangles, size_t nv) {
  const Topology t = build_topology(triangles, nv);
  const RefEdges r = reference_edges(triangles, nv);
  ASSERT_EQ(t.edges, r.edges);
  ASSERT_EQ(t.edge_uses, r.uses);
  ASSERT_EQ(t.edge_forward, r.forward);
  size_t ring_entries = 0;
  for (uint32_t v = 0; v < nv; ++v) {
    const V row = ring(t, v);
    ASSERT_TRUE(std::is_sorted(row.begin(), row.end())) << v;
    ring_entries += row.size();
  }
  EXPECT_EQ(ring_entries, 2 * t.edge_count());
}

// The edges (order, uses, directions) match the reference on the procedural head and on
// random soups: degenerate and flipped triangles, indices out of range, edges of 3+
// triangles, a vertex on many triangles (a bucket past the insertion sort's 32), a last
// incomplete triple.
TEST(Topology, EdgesMatchTheSortingReference) {
  const FaceModel head = make_procedural_head();
  expect_reference_edges(head.triangles, head.vertex_count());
  std::mt19937 rng(18);
  for (int round = 0; round < 200; ++round) {
    const uint32_t nv = 3 + rng() % 60;
    V tris;
    const size_t nt = rng() % 120;
    for (size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) {
        const uint32_t r = rng() % 100;
        // Mostly vertex 0 or few vertices (many uses per edge), some out of range.
        tris.push_back(r < 20 ? 0 : r < 97 ? rng() % nv : nv + rng() % 3);
      }
    if (round % 5 == 0) tris.push_back(rng() % nv);  // an incomplete triple
    expect_reference_edges(tris, nv);
    if (HasFatalFailure()) return;
  }
}

// hash_triangles is FNV-1a over the vertex count, the index count and every index, each
// as 8 little-endian bytes (the scalar reference, a byte at a time).
TEST(Topology, HashIsByteWiseFnv1a) {
  const auto reference = [](const V& tris, size_t nv) {
    uint64_t h = 1469598103934665603ull;
    const auto mix = [&h](uint64_t x) {
      for (int i = 0; i < 8; ++i) {
        h ^= (x >> (8 * i)) & 0xff;
        h *= 1099511628211ull;
      }
    };
    mix(nv);
    mix(tris.size());
    for (uint32_t i : tris) mix(i);
    return h;
  };
  std::mt19937 rng(7);
  for (int round = 0; round < 50; ++round) {
    V tris(rng() % 40);
    for (uint32_t& i : tris) i = round % 2 ? static_cast<uint32_t>(rng()) : rng() % 300;
    const size_t nv = rng() % 1000;
    ASSERT_EQ(hash_triangles(tris, nv), reference(tris, nv)) << round;
  }
  EXPECT_EQ(hash_triangles({}, 0), reference({}, 0));
}

// The head's topology is built when it is made, and agrees with a brute-force count.
TEST(Topology, ProceduralHeadAgainstBruteForce) {
  FaceModel f = make_procedural_head();
  ASSERT_TRUE(f.topology.describes(f.triangles, f.vertex_count()));
  const Topology& t = f.topology;
  std::vector<std::set<uint32_t>> rings(f.vertex_count());
  std::vector<V> around(f.vertex_count());
  for (size_t c = 0; c < f.triangles.size(); ++c) {
    const uint32_t v = f.triangles[c];
    around[v].push_back(static_cast<uint32_t>(c));
    for (size_t k = c - c % 3; k < c - c % 3 + 3; ++k)
      if (f.triangles[k] != v) rings[v].insert(f.triangles[k]);
  }
  for (uint32_t v = 0; v < f.vertex_count(); ++v) {
    ASSERT_EQ(ring(t, v), V(rings[v].begin(), rings[v].end())) << v;
    ASSERT_EQ(corners(t, v), around[v]) << v;
  }
  // current_topology: the face's own while it is current, a fresh one once edited.
  Topology scratch;
  EXPECT_EQ(&current_topology(f, scratch), &f.topology);
  f.triangles.resize(f.triangles.size() - 3);
  const Topology& fresh = current_topology(f, scratch);
  EXPECT_EQ(&fresh, &scratch);
  EXPECT_EQ(fresh.triangle_count + 1, f.topology.triangle_count);
}

}  // namespace
}  // namespace m4face::face
