// order_for_vertex_reuse (RendererSettings::vertex_reuse_order): every triangle kept with
// its winding, and far fewer misses of a vertex cache than the rows of a grid give. That
// the pictures stay the same: test_render_offscreen FrontFacesFirstMatchesOnePassReference
// (bit for bit) and, for the default head, test_cli_render
// HeadPictureDoesNotDependOnTriangleOrder.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include "m4face/render/renderer.h"
#include "test_meshes.h"

namespace m4face::render {
namespace {

using Triangle = std::array<uint32_t, 3>;

// The triangles as a sorted list, each rotated to start at its smallest index (the same
// triangle with the same winding compares equal; a flipped one does not).
std::vector<Triangle> canonical(const std::vector<uint32_t>& t) {
  std::vector<Triangle> out;
  for (size_t i = 0; i + 2 < t.size(); i += 3) {
    Triangle x{t[i], t[i + 1], t[i + 2]};
    std::rotate(x.begin(), std::min_element(x.begin(), x.end()), x.end());
    out.push_back(x);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Vertices shaded per triangle with a FIFO cache of `size` vertices (ACMR).
double fifo_misses_per_triangle(const std::vector<uint32_t>& t, size_t size) {
  std::deque<uint32_t> cache;
  size_t misses = 0;
  for (uint32_t v : t) {
    if (std::find(cache.begin(), cache.end(), v) != cache.end()) continue;
    ++misses;
    cache.push_back(v);
    if (cache.size() > size) cache.pop_front();
  }
  return static_cast<double>(misses) / static_cast<double>(t.size() / 3);
}

// An n x n grid of quads, two triangles each, row after row (the order of a generated mesh).
std::vector<uint32_t> grid_rows(uint32_t n) {
  std::vector<uint32_t> t;
  const auto at = [n](uint32_t i, uint32_t j) { return i * (n + 1) + j; };
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t j = 0; j < n; ++j) {
      t.insert(t.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1),
                         at(i, j + 1)});
    }
  }
  return t;
}

TEST(OrderForVertexReuse, KeepsEveryTriangleWithItsWinding) {
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  for (const std::vector<uint32_t>& before : {grid_rows(40), sphere.triangles}) {
    std::vector<uint32_t> after = before;
    const uint32_t nv = *std::max_element(before.begin(), before.end()) + 1;
    order_for_vertex_reuse(after, nv, 32);
    EXPECT_EQ(canonical(after), canonical(before));
    EXPECT_NE(after, before);  // it did reorder
  }
}

TEST(OrderForVertexReuse, FarFewerCacheMissesThanRows) {
  const std::vector<uint32_t> rows = grid_rows(80);  // rows longer than the cache
  std::vector<uint32_t> reordered = rows;
  order_for_vertex_reuse(reordered, 81 * 81, 32);
  const double before = fifo_misses_per_triangle(rows, 32);
  const double after = fifo_misses_per_triangle(reordered, 32);
  EXPECT_GT(before, 0.95);  // every vertex shaded about twice: ~1 per triangle
  EXPECT_LT(after, 0.8);    // Tipsify's paper: about 0.7 for a cache of 32 on such meshes
}

TEST(OrderForVertexReuse, SmallAndOddInputs) {
  std::vector<uint32_t> none;
  order_for_vertex_reuse(none, 0, 32);
  EXPECT_TRUE(none.empty());
  std::vector<uint32_t> one{2, 0, 1};
  order_for_vertex_reuse(one, 3, 32);
  EXPECT_EQ(one, (std::vector<uint32_t>{2, 0, 1}));
  // Degenerate triangles (a vertex twice), vertices no triangle uses, disjoint pieces.
  std::vector<uint32_t> odd{5, 5, 6, 9, 10, 11, 6, 5, 7, 11, 10, 12, 0, 0, 0};
  const std::vector<uint32_t> before = odd;
  order_for_vertex_reuse(odd, 20, 4);
  EXPECT_EQ(canonical(odd), canonical(before));
  // A cache of 0: left as it is.
  std::vector<uint32_t> rows = grid_rows(4);
  order_for_vertex_reuse(rows, 25, 0);
  EXPECT_EQ(rows, grid_rows(4));
}

}  // namespace
}  // namespace m4face::render
