// Area-weighted vertex normals of a triangle mesh, written into the caller's array.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace m4face::deform {

// The reference: scatters every triangle's area-weighted normal to its corners, then
// normalises. `positions` and `normals` are #V by 3, `triangles` #T by 3 (indices < #V,
// checked by the caller at load). Unit normals; a vertex on no (or only degenerate)
// triangles gets (0, 0, 1). Allocates nothing.
void compute_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                     std::span<float> normals);

// The fast path, same result up to rounding: triangle normals into a scratch array, then
// a gather per vertex over its triangles (vertex-to-triangle CSR built once), so there
// are no read-modify-write chains through memory. compute() allocates nothing.
class NormalBuilder {
 public:
  // `triangles` is #T by 3, indices < vertex_count.
  NormalBuilder() = default;
  NormalBuilder(size_t vertex_count, std::span<const uint32_t> triangles);
  void compute(std::span<const float> positions, std::span<float> normals);
  // The same for a subset: the triangle normals of `triangles` (triangle indices), then the
  // vertex normals of `vertices`, whose triangles must all be in `triangles`.
  void compute_subset(std::span<const float> positions, std::span<float> normals,
                      std::span<const uint32_t> triangles, std::span<const uint32_t> vertices);
  // Vertex v's triangles (indices).
  std::span<const uint32_t> triangles_of(size_t v) const {
    return {corner_tris_.data() + offsets_[v], offsets_[v + 1] - offsets_[v]};
  }

 private:
  std::vector<uint32_t> triangles_;
  std::vector<uint32_t> offsets_, corner_tris_;  // vertex -> its triangles
  std::vector<float> face_normals_;              // #T by 3 scratch
};

}  // namespace m4face::deform
