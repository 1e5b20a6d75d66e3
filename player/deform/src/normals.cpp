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
