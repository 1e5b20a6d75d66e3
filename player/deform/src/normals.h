// Area-weighted vertex normals of a triangle mesh, written into the caller's array.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "simd.h"

namespace m4face::deform {

// The reference: scatters every triangle's area-weighted normal to its corners, then
// normalises. `positions` and `normals` are #V by 3, `triangles` #T by 3 (indices < #V,
// checked by the caller at load). Unit normals; a vertex on no (or only degenerate)
// triangles gets (0, 0, 1). Allocates nothing.
void compute_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                     std::span<float> normals);

// The fast path for a fixed set of vertices, same result up to rounding: the normals of
// the triangles around those vertices (renumbered into one compact scratch array, 4 floats
// each), then a gather per vertex over its triangles, so there are no read-modify-write
// chains through memory and every load is one 4-float vector.
class NormalBuilder {
 public:
  NormalBuilder() = default;
  // `triangles` is #T by 3 with indices < vertex_count; `vertices` are the vertices whose
  // normals compute() writes (distinct, < vertex_count).
  NormalBuilder(size_t vertex_count, std::span<const uint32_t> triangles, std::span<const uint32_t> vertices);
  // `positions` is #V (the fourth lane must be 0), `normals` #V by 3; only the builder's
  // vertices are written. Allocates nothing.
  void compute(std::span<const V4f> positions, std::span<float> normals);

 private:
  std::vector<uint32_t> corners_;         // #T' by 3: the vertices of each triangle used
  std::vector<uint32_t> vertices_;        // the vertices written
  std::vector<uint32_t> vertex_offsets_;  // #vertices + 1, into vertex_tris_
  std::vector<uint32_t> vertex_tris_;     // compact triangle numbers
  std::vector<V4f> face_normals_;         // #T' scratch
};

}  // namespace m4face::deform
