// compute_smooth_normals: exact cases, a sphere against its analytic normals, and the
// documented handling of degenerate input.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "m4face/render/renderer.h"
#include "test_meshes.h"

namespace m4face::render {
namespace {

TEST(SmoothNormals, FlatQuadPointsAlongZ) {
  const std::vector<float> p = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const std::vector<uint32_t> t = {0, 1, 2, 0, 2, 3};
  std::vector<float> n(12, -7.0f);
  compute_smooth_normals(p, t, n);
  for (int v = 0; v < 4; ++v) {
    EXPECT_FLOAT_EQ(n[3 * v], 0.0f);
    EXPECT_FLOAT_EQ(n[3 * v + 1], 0.0f);
    EXPECT_FLOAT_EQ(n[3 * v + 2], 1.0f);
  }
}

TEST(SmoothNormals, AreaWeightedAtASharedVertex) {
  // Vertex 0 is shared by a large triangle in the z = 0 plane (normal +z, area 2) and a
  // small one in the x = 0 plane (normal +x, area 0.5): the sum weighs 4:1.
  const std::vector<float> p = {0, 0, 0, 2, 0, 0, 0, 2, 0, 0, 1, 0, 0, 0, 1};
  const std::vector<uint32_t> t = {0, 1, 2, 0, 3, 4};
  std::vector<float> n(15);
  compute_smooth_normals(p, t, n);
  const float len = std::sqrt(4.0f * 4.0f + 1.0f);
  EXPECT_NEAR(n[0], 1.0f / len, 1e-6);
  EXPECT_NEAR(n[1], 0.0f, 1e-6);
  EXPECT_NEAR(n[2], 4.0f / len, 1e-6);
}

TEST(SmoothNormals, SphereMatchesAnalyticNormals) {
  const face::FaceModel s = testing::make_sphere(32, 64);
  // The seam (first and last column) and the poles are split vertices: welded, they get
  // the full neighbourhood.
  const std::vector<uint32_t> weld = weld_coincident_vertices(s.positions, s.vertex_part);
  std::vector<float> n(s.positions.size());
  compute_smooth_normals(s.positions, s.triangles, n, weld);
  double worst = 0;
  for (size_t v = 0; v < s.vertex_count(); ++v) {
    const double d = n[3 * v] * s.normals[3 * v] + n[3 * v + 1] * s.normals[3 * v + 1] +
                     n[3 * v + 2] * s.normals[3 * v + 2];
    worst = std::max(worst, std::acos(std::min(1.0, d)));
  }
  EXPECT_LT(worst, 0.06);  // radians, about the angle between neighbouring rings
}

TEST(SmoothNormals, SplitSeamIsOneSidedWithoutWeld) {
  const face::FaceModel s = testing::make_sphere(32, 64);
  std::vector<float> n(s.positions.size());
  compute_smooth_normals(s.positions, s.triangles, n);
  // Vertex (ring 16, column 0) sits on the seam: without welding it only sees one side.
  const size_t v = 16 * 65;
  EXPECT_LT(n[3 * v] * s.normals[3 * v] + n[3 * v + 1] * s.normals[3 * v + 1] +
                n[3 * v + 2] * s.normals[3 * v + 2],
            0.9995);
}

TEST(WeldCoincidentVertices, GroupsByPositionAndPart) {
  // 0 and 2 coincide; 3 coincides with 0 too but is in another part; 1 and 4 coincide.
  const std::vector<float> p = {0, 0, 0, 1, 2, 3, 0, 0, 0, 0, 0, 0, 1, 2, 3};
  const std::vector<uint16_t> part = {0, 0, 0, 1, 0};
  EXPECT_EQ(weld_coincident_vertices(p, part), (std::vector<uint32_t>{0, 1, 0, 3, 1}));
  EXPECT_EQ(weld_coincident_vertices(p, {}), (std::vector<uint32_t>{0, 1, 0, 0, 1}));
  EXPECT_TRUE(weld_coincident_vertices({}, {}).empty());
}

TEST(SmoothNormals, DegenerateAndUnusedVerticesGetZ) {
  // Vertex 3 is in no triangle; triangle 1 is degenerate; triangle 2 has a bad index.
  const std::vector<float> p = {0, 0, 0, 1, 0, 0, 2, 0, 0, 5, 5, 5};
  const std::vector<uint32_t> t = {0, 1, 2, 0, 0, 1, 0, 1, 99};
  std::vector<float> n(12);
  compute_smooth_normals(p, t, n);
  for (int v = 0; v < 4; ++v) {
    EXPECT_EQ(n[3 * v + 2], 1.0f) << v;
  }
}

}  // namespace
}  // namespace m4face::render
