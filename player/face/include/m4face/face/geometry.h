// Small geometric helpers on a FaceModel's flat arrays.
#pragma once

#include "m4face/face/face_model.h"

namespace m4face::face {

// Recomputes FaceModel::normals (#V by 3, unit length) as the area-weighted mean of the
// normals of the triangles around each vertex, part by part (parts never share vertices).
// A vertex on no triangle, or whose triangles cancel out, gets (0, 0, 1). Safe on any
// model whose triangle indices are < vertex_count() (check with validate_face first).
void compute_normals(FaceModel& face);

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
