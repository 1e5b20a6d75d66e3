// The renderer's vertex normals: the reference face::smooth_normals (area-weighted,
// m4face/face/geometry.h), shared across coincident vertices of a part.
#include <algorithm>
#include <tuple>
#include <vector>

#include "m4face/face/geometry.h"
#include "m4face/render/renderer.h"

namespace m4face::render {

void compute_smooth_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                            std::span<float> normals, std::span<const uint32_t> weld) {
  face::smooth_normals(positions, triangles, normals, weld);
}

std::vector<uint32_t> weld_coincident_vertices(std::span<const float> positions,
                                               std::span<const uint16_t> vertex_part) {
  const size_t nv = positions.size() / 3;
  const bool parts = vertex_part.size() == nv;
  auto key = [&](uint32_t v) {
    return std::tuple(parts ? vertex_part[v] : uint16_t{0}, positions[3 * size_t{v}],
                      positions[3 * size_t{v} + 1], positions[3 * size_t{v} + 2]);
  };
  std::vector<uint32_t> order(nv);
  for (uint32_t v = 0; v < nv; ++v) {
    order[v] = v;
  }
  // Ties in the key are sorted by index, so each run starts with its lowest vertex.
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const auto ka = key(a), kb = key(b);
    return ka < kb || (ka == kb && a < b);
  });
  std::vector<uint32_t> weld(nv);
  for (size_t i = 0; i < nv; ++i) {
    const bool same = i > 0 && key(order[i]) == key(order[i - 1]);
    weld[order[i]] = same ? weld[order[i - 1]] : order[i];
  }
  return weld;
}

}  // namespace m4face::render
