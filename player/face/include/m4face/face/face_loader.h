// Loading a face from files, and finding the default head.
#pragma once

#include <string>

#include "m4face/face/face_description.h"
#include "m4face/face/face_model.h"
#include "m4face/face/mesh_io.h"
#include "m4face/fapu/result.h"

namespace m4face::face {

struct LoadOptions {
  bool require_feature_points = true;  // see AssembleOptions
  size_t max_vertices = 4'000'000;     // per mesh file
  WarnFn warn;                         // tolerated problems; may be empty
  // Checked before reading each file (see MeshReadOptions).
  uint64_t max_file_bytes = MeshReadOptions{}.max_file_bytes;
  uint64_t max_texture_bytes = MeshReadOptions{}.max_texture_bytes;
};

// Loads a face: a face description (.json) with the meshes it names, or a bare mesh file
// (.obj .ply .off .stl .gltf .glb .dae .zae .fbx) taken as one skin part in MPEG-4's frame,
// millimetres, with no feature points (so only with require_feature_points = false).
// Errors name the file and the item; nothing throws. Safe on untrusted files.
Result<FaceModel> load_face(const std::string& path, const LoadOptions& options = {});

// The default head's description file: the build tree's copy (compiled-in path) when it
// exists, else ../share/m4face/default_head/face.json next to the running executable (an
// installed program), else <prefix>/share/m4face/default_head/face.json under the
// configured install prefix (a program linking the installed library; a tree installed
// elsewhere with --prefix is found through find_package's m4face_DEFAULT_HEAD_DIR), else
// the build path (so that errors name where it was looked for).
std::string default_face_path();

// load_face(default_face_path()); when the file is missing the error says how to build it
// (the build converts /usr/share/assimp/models/Collada/human.zae from the Debian package
// assimp-testmodels).
Result<FaceModel> load_default_face(const LoadOptions& options = {});

}  // namespace m4face::face
