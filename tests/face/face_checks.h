// Checks shared by the face tests: structural soundness of a FaceModel.
#pragma once

#include <gtest/gtest.h>

#include <map>
#include <utility>

#include "m4face/face/face_model.h"

namespace m4face::face::testing {

// Parts tile the vertex and triangle arrays in order, triangles stay inside their part,
// every array has the documented shape, and no edge of a part is used by more than two
// triangles (manifold with boundary).
inline void expect_well_formed(const FaceModel& f) {
  const size_t nv = f.vertex_count();
  ASSERT_GT(nv, 0u);
  EXPECT_EQ(f.positions.size(), 3 * nv);
  EXPECT_EQ(f.normals.size(), 3 * nv);
  EXPECT_EQ(f.colors.size(), 4 * nv);
  EXPECT_EQ(f.uvs.size(), 2 * nv);
  EXPECT_EQ(f.vertex_part.size(), nv);
  EXPECT_EQ(f.vertex_region.size(), nv);
  EXPECT_EQ(f.triangles.size() % 3, 0u);
  uint32_t next_v = 0, next_t = 0;
  for (size_t pi = 0; pi < f.parts.size(); ++pi) {
    const Part& p = f.parts[pi];
    EXPECT_EQ(p.first_vertex, next_v) << p.name;
    EXPECT_EQ(p.first_triangle, next_t) << p.name;
    next_v += p.vertex_count;
    next_t += p.triangle_count;
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = f.triangles[3 * t + k], b = f.triangles[3 * t + (k + 1) % 3];
        ASSERT_GE(a, p.first_vertex) << p.name;
        ASSERT_LT(a, p.first_vertex + p.vertex_count) << p.name;
        ASSERT_NE(a, b) << p.name << " triangle " << t;
        ++edges[{std::min(a, b), std::max(a, b)}];
      }
    }
    for (const auto& [e, n] : edges)
      EXPECT_LE(n, 2) << p.name << " edge " << e.first << "-" << e.second;
    for (uint32_t v = p.first_vertex; v < p.first_vertex + p.vertex_count; ++v)
      ASSERT_EQ(f.vertex_part[v], pi);
  }
  EXPECT_EQ(next_v, nv);
  EXPECT_EQ(next_t, f.triangle_count());
  for (Region r : f.vertex_region) EXPECT_LT(static_cast<int>(r), kNumRegions);
}

}  // namespace m4face::face::testing
