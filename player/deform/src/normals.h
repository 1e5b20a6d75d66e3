// Area-weighted vertex normals of a triangle mesh, written into the caller's array.
#pragma once

#include <cstdint>
#include <span>

namespace m4face::deform {

// `positions` and `normals` are #V by 3, `triangles` #T by 3 (indices < #V, checked by
// the caller at load). Unit normals; a vertex on no (or only degenerate) triangles gets
// (0, 0, 1). Allocates nothing.
void compute_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                     std::span<float> normals);

}  // namespace m4face::deform
