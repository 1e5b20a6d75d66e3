// Small geometric helpers on a FaceModel's flat arrays.
#pragma once

#include <cstdint>
#include <span>

#include "m4face/face/face_model.h"

namespace m4face::face {

// Recomputes FaceModel::normals (#V by 3, unit length) at load: smooth_normals' computation
// (below) with its sums formed and normalised in double rather than float, so the result
// is smooth_normals' to float rounding. A vertex on no triangle, or whose triangles cancel
// out, gets (0, 0, 1). Safe on any model whose triangle indices are < vertex_count()
// (check with validate_face first).
void compute_normals(FaceModel& face);

// The reference vertex normals of a posed mesh, in float: AREA-weighted (not
// angle-weighted), each triangle's normal weighted by its area (the cross product of two
// edges, twice the area) added to its corners in triangle order, then each sum
// normalised. It is the project's one vertex-normal computation: the renderer's
// compute_smooth_normals, the muscle engine's recompute_normals, the deformer's scalar
// reference, compute_normals and the default head's builder (tools/headgen, through the
// double overload below) call it (or its code), and the deformer's fast
// NormalBuilder is tested against it (tests/deform/test_normals.cpp). `positions` and
// `normals` are #V by 3 (#V: the smaller of the two); a triangle with an index >= #V is
// skipped; a vertex on no triangle, or whose sum is 0 or not finite, gets (0, 0, 1).
// `weld` is empty or #V: weld[v] <= v is the vertex whose normal v shares (render's
// weld_coincident_vertices), so that a mesh split along UV seams shades smoothly. Scalar,
// allocates nothing.
void smooth_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                    std::span<float> normals, std::span<const uint32_t> weld = {});
// The same computation on double positions, summed and normalised in double (the default
// head's builder, tools/headgen, whose meshes are double).
void smooth_normals(std::span<const double> positions, std::span<const uint32_t> triangles,
                    std::span<double> normals);

// Builds FaceModel::topology from the triangles (indices must be < vertex_count()).
void update_topology(FaceModel& face);

// face.topology when it describes face.triangles (Topology::describes), else `scratch`
// rebuilt from them (a face edited after load: tests, tools). Indices must be valid.
const Topology& current_topology(const FaceModel& face, Topology& scratch);

// Fills FaceModel::feature_points[i].position from the vertex of every present point that
// has one. Indices must be valid.
void update_feature_point_positions(FaceModel& face);

// The present feature points as the set fapu::compute_fapus reads.
fapu::FeaturePointSet feature_point_set(const FaceModel& face);

}  // namespace m4face::face
