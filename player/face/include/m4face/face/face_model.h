// The face as the rest of the player sees it: flat arrays only. Produced once at load by
// the face loader (OpenMesh/Assimp structures are gone by then), read by deform/, drive/
// and render/. Coordinates are model units in MPEG-4's frame: y up, the face looks along
// +z, the face's own left is +x.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/face/topology.h"
#include "m4face/fapu/fapu.h"
#include "m4face/fapu/tables.h"

namespace m4face::face {

// What a part is, which decides how it moves.
enum class PartKind : uint8_t {
  kSkin,     // the deformable skin (one or more parts)
  kEyeLeft,  // the face's left eyeball (+x), rigid
  kEyeRight,
  kTeethUpper,  // rigid with the head
  kTeethLower,  // rigid with the jaw
  kTongue,
  kOther,  // hair cap, eyebrows, ...: follows the skin region it sits on
};
std::string_view part_kind_name(PartKind k);

// Functional regions (docs/method.md §2). Every vertex belongs to exactly one.
enum class Region : uint8_t {
  kForehead,
  kNose,
  kEyeballLeft,
  kEyeballRight,
  kEyelidLeft,
  kEyelidRight,
  kCheekLeft,
  kCheekRight,
  kUpperMouth,  // upper lip
  kLowerMouth,  // lower lip, chin, jaw
  kTeethUpper,
  kTeethLower,
  kTongue,
  kEars,
  kRemainder,
  kCount,
};
inline constexpr int kNumRegions = static_cast<int>(Region::kCount);
std::string_view region_name(Region r);  // "forehead", "nose", "eyeball_left", ...

// An RGBA8 image, rows top to bottom.
struct Texture {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4
};

struct Part {
  std::string name;  // "skin", "eye_left", "teeth_upper", ...
  PartKind kind = PartKind::kSkin;
  uint32_t first_vertex = 0;  // range in FaceModel's vertex arrays
  uint32_t vertex_count = 0;
  uint32_t first_triangle = 0;  // range in FaceModel::triangles (in triangles, not indices)
  uint32_t triangle_count = 0;
  int texture = -1;                        // index into FaceModel::textures, -1 for none
  std::array<float, 4> color{1, 1, 1, 1};  // base colour, multiplied with vertex colours
};

// A feature point: a vertex of the mesh (most), or a position only (7.1, the top of the
// spine, lies inside the neck).
struct FeaturePoint {
  bool present = false;
  int32_t vertex = -1;    // global vertex index, -1 when the point is a position only
  fapu::Point3 position;  // neutral position, model units
};

struct FaceModel {
  std::string name;
  std::string source;  // the file it was loaded from
  double unit_mm = 1;  // millimetres per model unit, declared by the face file

  // #V by 3 neutral positions and normals, #V by 4 RGBA colours in [0, 1], #V by 2 UVs
  // (0 where the file has none).
  std::vector<float> positions;
  std::vector<float> normals;
  std::vector<float> colors;
  std::vector<float> uvs;
  // #T by 3 global vertex indices, counter-clockwise seen from outside.
  std::vector<uint32_t> triangles;
  // #V: the part index and the Region of each vertex.
  std::vector<uint16_t> vertex_part;
  std::vector<Region> vertex_region;
  // The connectivity of `triangles` (topology.h): built once by whatever makes the face
  // (the loader, the procedural head, completion) with update_topology (geometry.h). A
  // plain value like the rest: code that edits `triangles` afterwards calls
  // update_topology again, and readers go through current_topology, which builds a fresh
  // one instead of using a stale one.
  Topology topology;

  std::vector<Part> parts;
  std::vector<Texture> textures;

  // Indexed as fapu::feature_points() (0..83).
  std::array<FeaturePoint, fapu::kNumFeaturePoints> feature_points{};
  fapu::Fapus fapus;

  // Raw JSON text of the face file's "control_points" member (overrides of the control-
  // point design, read by deform/), empty when absent.
  std::string control_point_overrides;

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
  // Index of the first part of this kind, or -1.
  int find_part(PartKind kind) const;
  // The feature point by name ("2.1"), or nullptr if the name is not a valid FP.
  const FeaturePoint* feature_point(std::string_view name) const;
};

}  // namespace m4face::face
