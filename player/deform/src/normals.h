// Area-weighted vertex normals of a triangle mesh, written into the caller's array.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "m4face/face/topology.h"
#include "simd.h"

namespace m4face::deform {

// The fast path for a fixed set of vertices, the reference face::smooth_normals
// (m4face/face/geometry.h) up to rounding: the normals of
// the triangles around those vertices (renumbered into one compact scratch array, 4 floats
// each), then a gather per vertex over its triangles, so there are no read-modify-write
// chains through memory and every load is one 4-float vector.
//
// Sparse frames: each vertex may carry a bit mask of what its normal depends on (the
// caller's meaning: which regions, which motions). compute() then recomputes only the
// vertices whose mask meets the frame's `moved` mask, and only the triangles they need.
class NormalBuilder {
 public:
  NormalBuilder() = default;
  // `triangles` is #T by 3 with indices < vertex_count; `vertices` are the vertices whose
  // normals compute() writes (distinct, < vertex_count); `deps` is empty (every vertex is
  // always recomputed) or one mask per entry of `vertices`.
  NormalBuilder(size_t vertex_count, std::span<const uint32_t> triangles,
                std::span<const uint32_t> vertices, std::span<const uint64_t> deps = {});
  // The same with the triangles' topology already built (face::FaceModel::topology):
  // `topology` must describe `triangles` (Topology::describes).
  NormalBuilder(const face::Topology& topology, std::span<const uint32_t> triangles,
                std::span<const uint32_t> vertices, std::span<const uint64_t> deps = {});
  // `positions` is #V (the fourth lane must be 0), `normals` #V by 3; writes the builder's
  // vertices whose mask meets `moved` and leaves every other entry as it was. Allocates
  // nothing.
  void compute(std::span<const V4f> positions, std::span<float> normals,
               uint64_t moved = ~uint64_t{0});

 private:
  std::vector<uint32_t> corners_;         // #T' by 3: the vertices of each triangle used
  std::vector<uint32_t> vertices_;        // the vertices written
  std::vector<uint32_t> vertex_offsets_;  // #vertices + 1, into vertex_tris_
  std::vector<uint32_t> vertex_tris_;     // compact triangle numbers
  std::vector<uint64_t> deps_;            // #vertices: what each normal depends on
  std::vector<uint64_t> tri_deps_;        // #T': the union of deps_ over the triangle's users
  std::vector<V4f> face_normals_;         // #T' scratch
};

}  // namespace m4face::deform
