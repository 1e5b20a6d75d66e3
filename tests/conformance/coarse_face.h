// A coarse face for tests and measurements: the procedural head's skin alone, without a
// neck, decimated (OpenMesh). Needs OpenMeshCore and OpenMeshTools.
#pragma once

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <vector>

#include "m4face/face/face_model.h"
#include "m4face/face/procedural_head.h"

namespace m4face::conformance::testing {

// A coarse face: the procedural head's skin alone (no eyes, teeth or tongue), its neck cut
// off below the chin, decimated (OpenMesh, quadric error) to about `target` vertices with
// the feature points kept.
inline face::FaceModel coarse_head(size_t target) {
  using Mesh = OpenMesh::TriMesh_ArrayKernelT<>;
  static const face::FaceModel f = face::make_procedural_head();
  const face::Part& skin = f.parts[0];
  const double chin_y = f.feature_point("2.1")->position.y;
  Mesh mesh;
  std::vector<Mesh::VertexHandle> vh;
  OpenMesh::VPropHandleT<int> original;
  mesh.add_property(original);
  for (uint32_t v = 0; v < skin.vertex_count; ++v) {
    vh.push_back(
        mesh.add_vertex({f.positions[v * 3], f.positions[v * 3 + 1], f.positions[v * 3 + 2]}));
    mesh.property(original, vh.back()) = static_cast<int>(v);
  }
  for (uint32_t t = skin.first_triangle; t < skin.first_triangle + skin.triangle_count; ++t) {
    const uint32_t* tri = &f.triangles[t * 3];
    double y = 0;
    for (int k = 0; k < 3; ++k) y += f.positions[tri[k] * 3 + 1] / 3;
    if (y < chin_y - 2) continue;  // the neck
    mesh.add_face(vh[tri[0]], vh[tri[1]], vh[tri[2]]);
  }
  mesh.request_vertex_status();
  mesh.request_edge_status();
  mesh.request_face_status();
  mesh.request_face_normals();
  mesh.update_face_normals();
  for (const face::FeaturePoint& p : f.feature_points)
    if (p.present && p.vertex >= 0 && static_cast<uint32_t>(p.vertex) < skin.vertex_count)
      mesh.status(vh[static_cast<size_t>(p.vertex)]).set_locked(true);
  for (auto v : mesh.vertices())
    if (mesh.is_isolated(v)) mesh.delete_vertex(v, false);
  mesh.garbage_collection();
  OpenMesh::Decimater::DecimaterT<Mesh> dec(mesh);
  OpenMesh::Decimater::ModQuadricT<Mesh>::Handle quadric;
  dec.add(quadric);
  dec.initialize();
  dec.decimate_to(target);
  mesh.garbage_collection();

  face::FaceModel out;
  out.name = "coarse";
  out.unit_mm = f.unit_mm;
  std::vector<int> to_new(skin.vertex_count, -1);
  for (auto v : mesh.vertices()) {
    const auto p = mesh.point(v);
    for (int k = 0; k < 3; ++k) out.positions.push_back(p[k]);
    to_new[static_cast<size_t>(mesh.property(original, v))] = v.idx();
  }
  for (auto fh : mesh.faces())
    for (auto v : mesh.fv_range(fh)) out.triangles.push_back(static_cast<uint32_t>(v.idx()));
  face::Part part;
  part.name = "skin";
  part.vertex_count = static_cast<uint32_t>(mesh.n_vertices());
  part.triangle_count = static_cast<uint32_t>(mesh.n_faces());
  out.parts.push_back(part);
  for (size_t i = 0; i < f.feature_points.size(); ++i) {
    const face::FeaturePoint& p = f.feature_points[i];
    face::FeaturePoint& q = out.feature_points[i];
    q = p;
    q.vertex = -1;  // a position only, unless its vertex was kept
    if (p.present && p.vertex >= 0 && static_cast<uint32_t>(p.vertex) < skin.vertex_count)
      q.vertex = to_new[static_cast<size_t>(p.vertex)];
  }
  return out;
}

}  // namespace m4face::conformance::testing
