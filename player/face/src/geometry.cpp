#include "m4face/face/geometry.h"

#include <algorithm>
#include <cmath>

#include "m4face/face/vec3.h"

namespace m4face::face {

void compute_normals(FaceModel& face) {
  const size_t nv = face.vertex_count();
  std::vector<double> acc(nv * 3, 0.0);
  const float* p = face.positions.data();
  for (size_t t = 0; t + 2 < face.triangles.size(); t += 3) {
    const uint32_t a = face.triangles[t], b = face.triangles[t + 1], c = face.triangles[t + 2];
    // The edges are differences in float, the cross product is taken in double.
    const Vec3f pa = vertex<float>(p, a);
    const Vec3 e1 = vec3_cast<double>(vertex<float>(p, b) - pa);
    const Vec3 e2 = vec3_cast<double>(vertex<float>(p, c) - pa);
    // The cross product's length is twice the area: area weighting for free.
    const Vec3 n = cross(e1, e2);
    for (uint32_t v : {a, b, c})
      for (int k = 0; k < 3; ++k) acc[3 * v + k] += n[k];
  }
  face.normals.assign(nv * 3, 0.0f);
  for (size_t v = 0; v < nv; ++v) {
    const double len = std::sqrt(acc[3 * v] * acc[3 * v] + acc[3 * v + 1] * acc[3 * v + 1] +
                                 acc[3 * v + 2] * acc[3 * v + 2]);
    if (len > 1e-300 && std::isfinite(len)) {
      for (int k = 0; k < 3; ++k)
        face.normals[3 * v + k] = static_cast<float>(acc[3 * v + k] / len);
    } else {
      face.normals[3 * v + 2] = 1.0f;
    }
  }
}

void smooth_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                    std::span<float> normals, std::span<const uint32_t> weld) {
  const size_t nv = std::min(positions.size(), normals.size()) / 3;
  const bool welded = weld.size() >= nv;
  std::fill(normals.begin(), normals.end(), 0.0f);
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const uint32_t a = triangles[t], b = triangles[t + 1], c = triangles[t + 2];
    if (a >= nv || b >= nv || c >= nv) continue;
    const Vec3f pa = vertex<float>(positions, a);
    // The cross product's length is twice the area: area weighting for free.
    const Vec3f n = cross(vertex<float>(positions, b) - pa, vertex<float>(positions, c) - pa);
    for (uint32_t v : {a, b, c}) {
      const size_t r = welded && weld[v] < nv ? weld[v] : v;
      normals[3 * r] += n[0];
      normals[3 * r + 1] += n[1];
      normals[3 * r + 2] += n[2];
    }
  }
  for (size_t v = 0; v < nv; ++v) {
    float* n = &normals[3 * v];
    if (welded && weld[v] < v) {
      // Its representative comes earlier and is already normalised.
      const float* r = &normals[3 * size_t{weld[v]}];
      n[0] = r[0];
      n[1] = r[1];
      n[2] = r[2];
      continue;
    }
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0.0f && std::isfinite(len)) {
      n[0] /= len;
      n[1] /= len;
      n[2] /= len;
    } else {
      n[0] = 0.0f;
      n[1] = 0.0f;
      n[2] = 1.0f;
    }
  }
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
