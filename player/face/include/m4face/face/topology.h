// The connectivity of a triangle mesh as flat arrays (compressed sparse rows), built once
// when a face is loaded (FaceModel::topology) and read by everything that walks the mesh:
// the functional regions, the control-point design, the deformer's normals, the
// conformance probes. Nothing here allocates after build_topology.
//
// Layout, for #V vertices and #T triangles given as #T by 3 vertex indices:
//   one-rings    ring[ring_offsets[v] .. ring_offsets[v + 1]): the vertices that share a
//                triangle with v (for a triangle every two corners share an edge), each
//                once, ascending, never v itself. ring_offsets has #V + 1 entries.
//   corners      corners[corner_offsets[v] .. corner_offsets[v + 1]): the corners
//                c = 3 t + k whose vertex triangles[c] is v, ascending (so in triangle
//                order); the triangle is c / 3 and the corner's place in it c % 3. A
//                degenerate triangle that names v twice gives v two corners.
//   edges        edges[2 e], edges[2 e + 1]: the undirected edges, lower index first,
//                sorted; edge_uses[e] is the number of triangle sides on edge e (1: a
//                boundary edge, 2: an interior edge, more: a non-manifold edge). A side
//                from a vertex to itself (degenerate triangles) is no edge.
//   directions   edge_forward[e]: how many of edge e's sides run from edges[2 e] to
//                edges[2 e + 1] (side k of triangle t runs from corner k to corner k + 1
//                mod 3); the other edge_uses[e] - edge_forward[e] run back. Two triangles
//                wound alike cross their shared edge once each way (forward 1 of 2 uses);
//                a flipped neighbour makes it 0 or 2. is_wound_once(e) says that no
//                direction is used twice (a consistently wound, edge-manifold surface has
//                that on every edge).
//   vertex_flags per vertex, kIsolated | kBoundary | kNonManifold (below).
// A vertex on no triangle has an empty ring and no corners. Parts that share no vertex
// share no ring entry, corner or edge.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace m4face::face {

struct Topology {
  // vertex_flags bits.
  static constexpr uint8_t kIsolated = 1;     // on no triangle
  static constexpr uint8_t kBoundary = 2;     // on an edge that has one triangle only
  static constexpr uint8_t kNonManifold = 4;  // on an edge of 3+ triangles, or where several
                                              // fans of triangles meet (a bow tie)

  uint32_t vertex_count = 0;
  uint32_t triangle_count = 0;
  uint64_t triangles_hash = 0;  // of the vertex count and triangle list built from

  std::vector<uint32_t> ring_offsets;  // #V + 1
  std::vector<uint32_t> ring;
  std::vector<uint32_t> corner_offsets;  // #V + 1
  std::vector<uint32_t> corners;         // 3 #T in all (valid triangles)
  std::vector<uint32_t> edges;           // #E by 2
  std::vector<uint32_t> edge_uses;       // #E
  std::vector<uint32_t> edge_forward;    // #E, sides from edges[2 e] to edges[2 e + 1]
  std::vector<uint8_t> vertex_flags;     // #V

  std::span<const uint32_t> one_ring(uint32_t v) const {
    return {ring.data() + ring_offsets[v], ring.data() + ring_offsets[v + 1]};
  }
  std::span<const uint32_t> vertex_corners(uint32_t v) const {
    return {corners.data() + corner_offsets[v], corners.data() + corner_offsets[v + 1]};
  }
  size_t edge_count() const { return edge_uses.size(); }
  bool is_boundary(uint32_t v) const { return (vertex_flags[v] & kBoundary) != 0; }
  // No side of edge e runs in the same direction as another (at most one each way).
  bool is_wound_once(size_t e) const {
    return edge_forward[e] <= 1 && edge_uses[e] - edge_forward[e] <= 1;
  }

  // True when this was built from exactly these triangles over vertex_count vertices
  // (compares the counts and a hash of the indices: one pass, no allocation).
  bool describes(std::span<const uint32_t> triangles, size_t vertex_count) const;
};

// The topology of `triangles` (#T by 3 indices over vertex_count vertices). Linear in the
// mesh size apart from sorting each vertex's few edges. A triangle with an index >= vertex_count is
// left out (the face loader refuses such meshes; a caller that did not check gets a
// topology without them, never a write out of bounds), as is a last incomplete triple.
Topology build_topology(std::span<const uint32_t> triangles, size_t vertex_count);

// The hash Topology::triangles_hash holds (FNV-1a over the count and the indices).
uint64_t hash_triangles(std::span<const uint32_t> triangles, size_t vertex_count);

}  // namespace m4face::face
