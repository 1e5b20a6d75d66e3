// Reading triangle meshes and textures into flat arrays: OBJ, PLY, OFF, STL through
// OpenMesh; glTF/GLB, DAE/ZAE, FBX (and the rest Assimp knows) through Assimp; PNG
// textures through libpng. Used at load time only; nothing here runs per frame.
//
// Every function here is safe on untrusted files in the sense of the project: a bad file
// is an Error naming the file (never an exception or abort from this code); the parsing
// itself is OpenMesh's, Assimp's and libpng's.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "m4face/base/log.h"
#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"

namespace m4face::face {

// Receives warnings about tolerated problems (dropped degenerate triangles, an unsupported
// embedded texture, ...). May be empty. The project's one logger type (m4face/base/log.h).
using WarnFn = m4face::WarnFn;

// One mesh as flat arrays, in the file's own coordinates and units.
struct MeshData {
  std::string name;                 // the mesh's name in the file (Assimp), else empty
  std::vector<float> positions;     // #V by 3
  std::vector<float> colors;        // #V by 4 RGBA in [0, 1], or empty
  std::vector<float> uvs;           // #V by 2, or empty
  std::vector<uint32_t> triangles;  // #T by 3, indices < #V
  Texture texture;                  // the material's diffuse texture, width 0 when none
  size_t vertex_count() const { return positions.size() / 3; }
};

struct MeshReadOptions {
  size_t max_vertices = 4'000'000;  // per file; more is kLimitExceeded
  WarnFn warn;
  // Checked before reading (kLimitExceeded): the mesh file's size, and each PNG texture
  // file's (a texture embedded in a mesh is bounded by the mesh's size).
  uint64_t max_file_bytes = uint64_t{1} << 30;
  uint64_t max_texture_bytes = uint64_t{256} << 20;
};

// Reads every triangle mesh of the file (one for OpenMesh formats; Assimp files may hold
// several, each with its node transform applied), choosing the reader by extension
// (case-insensitive). Polygons are triangulated. Errors: kIo (missing, unreadable or not
// a regular file), kUnsupported (unknown extension), kSyntax (the reader rejected the
// file), kInvalid (no triangles, non-finite coordinates, non-manifold faces that OpenMesh
// had to split off), kOutOfRange (a face index that names no vertex), kLimitExceeded (the
// file's size, checked first; a GLB chunk longer than the file; the vertex count). OBJ
// files are checked line by line first, so that a non-finite coordinate or a bad face
// index is an error naming the line and column (OpenMesh would skip the line and shift
// the vertex numbering, or drop the face), and a face that names a vertex twice is a
// warning naming the first one's line and column (OpenMesh drops the repeat, or the face
// when fewer than 3 vertices remain, without a word).
Result<std::vector<MeshData>> read_mesh_file(const std::string& path,
                                             const MeshReadOptions& options = {});

// Decodes a PNG image (any bit depth and colour type) to RGBA8. `name` is used in errors.
// The project's one PNG decoder for what users give (textures, embedded or not; the
// renderer's read_png too), fuzzed by fuzz_png. kLimitExceeded for a side over max_side.
Result<Texture> decode_png(std::span<const uint8_t> bytes, const std::string& name,
                           int max_side = 16384);
// A regular file of at most `max_bytes` (kIo / kLimitExceeded before anything is read).
Result<Texture> read_png_file(const std::string& path,
                              uint64_t max_bytes = MeshReadOptions{}.max_texture_bytes);

// The files an OBJ mesh names besides itself: the material library of each "mtllib" line,
// as OpenMesh opens it (the rest of the line after the OBJ's folder), and the images that
// each library which is a regular file names in its texture statements (map_Kd and the
// other map_*, bump, disp, decal, refl, norm: the file name, after any options, relative to
// the library's folder). Listed whether they exist or not; nothing when `path` is not a
// regular file of at most max_bytes, and only the name of a library that is not one. For
// the command's refusal of an output that would replace a file of the face (m4face reads
// the libraries through OpenMesh, and no image they name).
std::vector<std::string> obj_named_files(const std::string& path,
                                         uint64_t max_bytes = MeshReadOptions{}.max_file_bytes);

// The files a glTF mesh (.gltf, or a .glb) names besides itself: the "uri" of each buffer
// and image that is not a data: URI, percent-escapes decoded, relative to its folder.
// Listed whether they exist or not; nothing when `path` is not a regular file of at most
// max_bytes or its JSON does not parse. For the same refusal as obj_named_files (Assimp
// reads these files when it loads the mesh).
std::vector<std::string> gltf_named_files(const std::string& path,
                                          uint64_t max_bytes = MeshReadOptions{}.max_file_bytes);

// The image files a mesh that Assimp reads (COLLADA, FBX, 3DS, ...; not glTF, OBJ or the
// OpenMesh formats) names in its materials, of every texture kind, relative to its folder
// as the loader resolves them; embedded textures are not files. Nothing when `path` is not
// a regular file of at most max_bytes or Assimp cannot read it. For the same refusal as
// obj_named_files.
std::vector<std::string> assimp_named_files(const std::string& path,
                                            uint64_t max_bytes = MeshReadOptions{}.max_file_bytes);

// Checks that every index is < vertex_count (kOutOfRange otherwise) and every edge of the
// triangles is used by at most two triangles (kInvalid naming `what` and the edge's
// vertices otherwise); warns once when an edge is used twice in the same direction
// (inconsistent winding). Reads face::Topology's edges (edge_uses, edge_forward); a side
// from a vertex to itself (a degenerate triangle, which the face loader drops first) is no
// edge.
Status check_manifold(std::span<const uint32_t> triangles, size_t vertex_count,
                      const std::string& what, const WarnFn& warn);

}  // namespace m4face::face
