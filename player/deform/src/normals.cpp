#include "normals.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace m4face::deform {

NormalBuilder::NormalBuilder(size_t vertex_count, std::span<const uint32_t> triangles,
                             std::span<const uint32_t> vertices, std::span<const uint64_t> deps)
    : NormalBuilder(face::build_topology(triangles, vertex_count), triangles, vertices, deps) {}

NormalBuilder::NormalBuilder(const face::Topology& topology, std::span<const uint32_t> triangles,
                             std::span<const uint32_t> vertices, std::span<const uint64_t> deps)
    : vertices_(vertices.begin(), vertices.end()), deps_(vertices.size(), ~uint64_t{0}) {
  if (!deps.empty()) deps_.assign(deps.begin(), deps.end());
  // The triangles needed, in mesh order (for locality), and their compact numbers.
  constexpr uint32_t kUnused = UINT32_MAX;
  std::vector<uint32_t> slot(triangles.size() / 3, kUnused);
  for (uint32_t v : vertices_) {
    for (uint32_t c : topology.vertex_corners(v)) slot[c / 3] = 0;
  }
  uint32_t used = 0;
  for (size_t t = 0; t < slot.size(); ++t) {
    if (slot[t] == kUnused) continue;
    slot[t] = used++;
    for (size_t k = 0; k < 3; ++k) corners_.push_back(triangles[3 * t + k]);
  }
  vertex_offsets_.reserve(vertices_.size() + 1);
  vertex_offsets_.push_back(0);
  for (uint32_t v : vertices_) {
    for (uint32_t c : topology.vertex_corners(v)) vertex_tris_.push_back(slot[c / 3]);
    vertex_offsets_.push_back(static_cast<uint32_t>(vertex_tris_.size()));
  }
  face_normals_.assign(used, V4f{0, 0, 0, 0});
  tri_deps_.assign(used, 0);
  for (size_t j = 0; j < vertices_.size(); ++j) {
    for (uint32_t e = vertex_offsets_[j]; e < vertex_offsets_[j + 1]; ++e)
      tri_deps_[vertex_tris_[e]] |= deps_[j];
  }
}

namespace {

struct NormalPass {
  const V4f* positions;
  const uint32_t* corners;
  size_t triangles;
  const uint64_t* tri_deps;
  V4f* face_normals;
  const uint32_t* vertices;
  size_t vertex_count;
  const uint32_t* offsets;
  const uint32_t* vertex_tris;
  const uint64_t* deps;
  uint64_t moved;
  float* normals;
};

[[gnu::always_inline]] inline void normal_pass_body(const NormalPass& a) {
  const V4f* p = a.positions;
  V4f* fn = a.face_normals;
  for (size_t t = 0; t < a.triangles; ++t) {
    if (!(a.tri_deps[t] & a.moved)) continue;
    const uint32_t* corner = a.corners + 3 * t;
    const V4f c0 = p[corner[0]];
    const V4f e1 = p[corner[1]] - c0;
    const V4f e2 = p[corner[2]] - c0;
    // cross(e1, e2) = (e1 * e2.yzx - e1.yzx * e2).yzx; the fourth lane stays 0. Its
    // length is twice the area: area weighting for free.
    const V4f c = e1 * __builtin_shufflevector(e2, e2, 1, 2, 0, 3) -
                  __builtin_shufflevector(e1, e1, 1, 2, 0, 3) * e2;
    fn[t] = __builtin_shufflevector(c, c, 1, 2, 0, 3);
  }
  for (size_t j = 0; j < a.vertex_count; ++j) {
    if (!(a.deps[j] & a.moved)) continue;
    V4f s = {0, 0, 0, 0};
    for (uint32_t e = a.offsets[j]; e < a.offsets[j + 1]; ++e) s += fn[a.vertex_tris[e]];
    const V4f s2 = s * s;
    const float len2 = s2[0] + s2[1] + s2[2];
    const V4f n = len2 > 0 && len2 < 3.0e38f ? s * (1.0f / std::sqrt(len2)) : V4f{0, 0, 1, 0};
    float* out = a.normals + 3 * size_t{a.vertices[j]};
    out[0] = n[0];
    out[1] = n[1];
    out[2] = n[2];
  }
}
void normal_pass_baseline(const NormalPass& a) {
  normal_pass_body(a);
}
M4FACE_TARGET_AVX2 void normal_pass_avx2(const NormalPass& a) {
  normal_pass_body(a);
}

}  // namespace

void NormalBuilder::compute(std::span<const V4f> positions, std::span<float> normals,
                            uint64_t moved) {
  const NormalPass pass{positions.data(),
                        corners_.data(),
                        corners_.size() / 3,
                        tri_deps_.data(),
                        face_normals_.data(),
                        vertices_.data(),
                        vertices_.size(),
                        vertex_offsets_.data(),
                        vertex_tris_.data(),
                        deps_.data(),
                        moved,
                        normals.data()};
  if (simd_level() == SimdLevel::kAvx2) {
    normal_pass_avx2(pass);
  } else {
    normal_pass_baseline(pass);
  }
}

}  // namespace m4face::deform
