#include "normals.h"

#include <algorithm>
#include <cmath>

namespace m4face::deform {

void compute_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                     std::span<float> normals) {
  std::fill(normals.begin(), normals.end(), 0.0f);
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const float* a = &positions[3 * triangles[t]];
    const float* b = &positions[3 * triangles[t + 1]];
    const float* c = &positions[3 * triangles[t + 2]];
    const float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const float e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    // The cross product's length is twice the area: area weighting for free.
    const float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                        e1[0] * e2[1] - e1[1] * e2[0]};
    for (int i = 0; i < 3; ++i) {
      float* o = &normals[3 * triangles[t + static_cast<size_t>(i)]];
      o[0] += n[0];
      o[1] += n[1];
      o[2] += n[2];
    }
  }
  for (size_t v = 0; v + 2 < normals.size(); v += 3) {
    float* o = &normals[v];
    const float len = std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
    if (len > 0 && std::isfinite(len)) {
      o[0] /= len;
      o[1] /= len;
      o[2] /= len;
    } else {
      o[0] = 0;
      o[1] = 0;
      o[2] = 1;
    }
  }
}

}  // namespace m4face::deform

namespace m4face::deform {

NormalBuilder::NormalBuilder(size_t vertex_count, std::span<const uint32_t> triangles)
    : triangles_(triangles.begin(), triangles.end()), offsets_(vertex_count + 1, 0),
      face_normals_(triangles.size()) {
  for (uint32_t v : triangles) ++offsets_[v + 1];
  for (size_t v = 0; v < vertex_count; ++v) offsets_[v + 1] += offsets_[v];
  corner_tris_.resize(triangles.size());
  std::vector<uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
  for (size_t c = 0; c < triangles.size(); ++c) corner_tris_[fill[triangles[c]]++] = static_cast<uint32_t>(c / 3);
}

namespace {

inline void triangle_normal(const float* p, const uint32_t* tri, float* out) {
  const float* a = p + 3 * tri[0];
  const float* b = p + 3 * tri[1];
  const float* c = p + 3 * tri[2];
  const float e1x = b[0] - a[0], e1y = b[1] - a[1], e1z = b[2] - a[2];
  const float e2x = c[0] - a[0], e2y = c[1] - a[1], e2z = c[2] - a[2];
  out[0] = e1y * e2z - e1z * e2y;
  out[1] = e1z * e2x - e1x * e2z;
  out[2] = e1x * e2y - e1y * e2x;
}

inline void vertex_normal(const float* fn, const uint32_t* tris, uint32_t count, float* out) {
  float x = 0, y = 0, z = 0;
  for (uint32_t e = 0; e < count; ++e) {
    const float* n = fn + 3 * tris[e];
    x += n[0];
    y += n[1];
    z += n[2];
  }
  const float len2 = x * x + y * y + z * z;
  if (len2 > 0 && len2 < 3.0e38f) {
    const float inv = 1.0f / std::sqrt(len2);
    out[0] = x * inv;
    out[1] = y * inv;
    out[2] = z * inv;
  } else {
    out[0] = 0;
    out[1] = 0;
    out[2] = 1;
  }
}

}  // namespace

void NormalBuilder::compute(std::span<const float> positions, std::span<float> normals) {
  const size_t nt = triangles_.size() / 3;
  for (size_t t = 0; t < nt; ++t) triangle_normal(positions.data(), &triangles_[3 * t], &face_normals_[3 * t]);
  const size_t nv = offsets_.size() - 1;
  for (size_t v = 0; v < nv; ++v) {
    vertex_normal(face_normals_.data(), corner_tris_.data() + offsets_[v], offsets_[v + 1] - offsets_[v],
                  &normals[3 * v]);
  }
}

void NormalBuilder::compute_subset(std::span<const float> positions, std::span<float> normals,
                                   std::span<const uint32_t> triangles, std::span<const uint32_t> vertices) {
  for (uint32_t t : triangles) triangle_normal(positions.data(), &triangles_[3 * t], &face_normals_[3 * t]);
  for (uint32_t v : vertices) {
    vertex_normal(face_normals_.data(), corner_tris_.data() + offsets_[v], offsets_[v + 1] - offsets_[v],
                  &normals[3 * v]);
  }
}

}  // namespace m4face::deform
