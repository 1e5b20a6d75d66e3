#include "m4face/face/geometry.h"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

namespace m4face::face {

namespace {

// The one vertex-normal computation (geometry.h, smooth_normals): area-weighted, each
// triangle's cross product of two edges (twice its area) added to its corners in triangle
// order, then each sum normalised. T is the type the sums are formed and normalised in
// (float per frame, double at load); the edges are differences in the positions' type P
// (float, but for the default head's builder's double meshes). `sum` is #V by 3 and zero; a
// triangle with an index >= #V is skipped; `weld` is empty or #V.
template <typename T, typename P = float>
void area_weighted_normals(std::span<const std::type_identity_t<P>> positions,
                           std::span<const uint32_t> triangles, size_t nv, T* sum,
                           std::span<const uint32_t> weld) {
  const bool welded = weld.size() >= nv;
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const uint32_t a = triangles[t], b = triangles[t + 1], c = triangles[t + 2];
    if (a >= nv || b >= nv || c >= nv) continue;
    const P* pa = &positions[3 * size_t{a}];
    const P* pb = &positions[3 * size_t{b}];
    const P* pc = &positions[3 * size_t{c}];
    const T e1[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
    const T e2[3] = {pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]};
    // The cross product's length is twice the area: area weighting for free.
    const T n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                    e1[0] * e2[1] - e1[1] * e2[0]};
    for (uint32_t v : {a, b, c}) {
      const size_t r = welded && weld[v] < nv ? weld[v] : v;
      sum[3 * r] += n[0];
      sum[3 * r + 1] += n[1];
      sum[3 * r + 2] += n[2];
    }
  }
  for (size_t v = 0; v < nv; ++v) {
    T* n = &sum[3 * v];
    if (welded && weld[v] < v) {
      // Its representative comes earlier and is already normalised.
      const T* r = &sum[3 * size_t{weld[v]}];
      n[0] = r[0];
      n[1] = r[1];
      n[2] = r[2];
      continue;
    }
    // With float edges every non-zero sum is at least 2^-298 long (the products are
    // multiples of 2^-298), so `len > 0` means the same in float and in double.
    const T len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > T{0} && std::isfinite(len)) {
      n[0] /= len;
      n[1] /= len;
      n[2] /= len;
    } else {
      n[0] = T{0};
      n[1] = T{0};
      n[2] = T{1};
    }
  }
}

}  // namespace

void compute_normals(FaceModel& face) {
  const size_t nv = face.vertex_count();
  std::vector<double> sum(nv * 3, 0.0);
  area_weighted_normals<double>(face.positions, face.triangles, nv, sum.data(), {});
  face.normals.assign(nv * 3, 0.0f);
  for (size_t i = 0; i < sum.size(); ++i) face.normals[i] = static_cast<float>(sum[i]);
}

void smooth_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                    std::span<float> normals, std::span<const uint32_t> weld) {
  const size_t nv = std::min(positions.size(), normals.size()) / 3;
  std::fill(normals.begin(), normals.end(), 0.0f);
  area_weighted_normals<float>(positions, triangles, nv, normals.data(), weld);
}

void smooth_normals(std::span<const double> positions, std::span<const uint32_t> triangles,
                    std::span<double> normals) {
  const size_t nv = std::min(positions.size(), normals.size()) / 3;
  std::fill(normals.begin(), normals.end(), 0.0);
  area_weighted_normals<double, double>(positions, triangles, nv, normals.data(), {});
}

void update_topology(FaceModel& face) {
  face.topology = build_topology(face.triangles, face.vertex_count());
}

const Topology& current_topology(const FaceModel& face, Topology& scratch) {
  if (face.topology.describes(face.triangles, face.vertex_count())) return face.topology;
  scratch = build_topology(face.triangles, face.vertex_count());
  return scratch;
}

void update_feature_point_positions(FaceModel& face) {
  for (FeaturePoint& fp : face.feature_points) {
    if (!fp.present || fp.vertex < 0) continue;
    const size_t v = static_cast<size_t>(fp.vertex);
    fp.position = {face.positions[3 * v], face.positions[3 * v + 1], face.positions[3 * v + 2]};
  }
}

fapu::FeaturePointSet feature_point_set(const FaceModel& face) {
  fapu::FeaturePointSet set{};
  for (size_t i = 0; i < face.feature_points.size(); ++i)
    if (face.feature_points[i].present) set[i] = face.feature_points[i].position;
  return set;
}

}  // namespace m4face::face
