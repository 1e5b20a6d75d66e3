// The face description file (JSON): which mesh files make up the face, the coordinate
// convention, the units, the feature points and region overrides. The format is
// documented in README.md, section "Face files". parse_face_description reads only the
// JSON text (no files); assemble_face combines a parsed description with the meshes it
// names into a validated FaceModel. Both are safe on untrusted input: every problem is an
// Error naming the file and the JSON item ("parts[1].mesh", "feature_points.2.1", ...).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/face/face_model.h"
#include "m4face/face/mesh_io.h"
#include "m4face/face/regions.h"
#include "m4face/fapu/result.h"

namespace m4face::face {

// A signed axis of the file's frame.
enum class Axis : uint8_t { kPosX, kNegX, kPosY, kNegY, kPosZ, kNegZ };

struct PartDescription {
  std::string name;
  PartKind kind = PartKind::kSkin;
  std::string mesh;       // file name, relative to the description's folder
  std::string mesh_name;  // for files with several meshes: the one to take; empty = all, merged
  std::string texture;    // PNG file overriding the mesh's own texture; empty = the mesh's
  std::optional<std::array<float, 4>> color;  // RGBA base colour in [0, 1]
};

struct FeaturePointDescription {
  int part = -1;        // index into FaceDescription::parts, -1 for a position-only point
  int64_t vertex = -1;  // vertex index within the part, or -1
  std::optional<std::array<double, 3>> position;  // in the file's frame and units
};

struct RegionOverrideDescription {
  int part = 0;
  Region region = Region::kRemainder;
  std::vector<uint32_t> vertices;  // within the part
};

struct FaceDescription {
  std::string name;
  double unit_mm = 0;          // millimetres per model unit (required, > 0)
  Axis up = Axis::kPosY;       // the face's up in the file's frame
  Axis forward = Axis::kPosZ;  // the direction the face looks
  std::optional<Axis> left;    // only to declare a mirrored file (left = forward x up)
  std::vector<PartDescription> parts;
  std::array<std::optional<FeaturePointDescription>, fapu::kNumFeaturePoints> feature_points{};
  std::vector<RegionOverrideDescription> regions;
  std::string control_points;  // raw JSON of "control_points", empty when absent
};

struct DescriptionLimits {
  size_t max_bytes = 64u << 20;  // of the JSON text
  size_t max_parts = 64;
  size_t max_override_vertices = 10'000'000;
};

// Parses the JSON text. `file` names the description in errors (line and column of JSON
// syntax errors; the JSON item of semantic ones).
Result<FaceDescription> parse_face_description(std::string_view json, const std::string& file,
                                               const DescriptionLimits& limits = {});

struct AssembleOptions {
  // When true (the default), every feature point that a FAPU or the regions need must be
  // present (kMissing otherwise). When false, missing points are allowed: FAPUs stay 0 and
  // every vertex is in the remainder region (for inspection with `m4face face`).
  bool require_feature_points = true;
  WarnFn warn;
};

// Builds the FaceModel: meshes[i] is the mesh of parts[i] (already chosen by mesh_name and
// with the texture to use), in the file's frame. Converts to MPEG-4's frame (y up, looking
// along +z, left on +x; a mirrored file also has its triangles' winding reversed), drops
// degenerate triangles (warning), checks manifoldness per part, resolves feature points
// (positions are snapped to the nearest vertex of their part, with a warning), computes
// normals, FAPUs and regions. `file` names the description in errors.
Result<FaceModel> assemble_face(const FaceDescription& desc, std::vector<MeshData> meshes,
                                const std::string& file, const AssembleOptions& options = {});

std::string_view axis_name(Axis a);  // "+x", "-x", ...

}  // namespace m4face::face
