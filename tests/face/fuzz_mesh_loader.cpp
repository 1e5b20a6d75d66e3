// Fuzz target: the mesh loader (read_mesh_file: OpenMesh for OBJ/PLY/OFF/STL, Assimp for
// glTF/GLB, behind m4face's own checks) on arbitrary bytes. The first byte picks the
// format (o obj, p ply, f off, s stl, g gltf, b glb; anything else: obj); the rest is
// written to a temporary file, since the readers take a path. Limits are set low so that a
// header cannot ask for a huge allocation within the limits.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "m4face/face/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const char* ext = ".obj";
  switch (data[0]) {
    case 'p':
      ext = ".ply";
      break;
    case 'f':
      ext = ".off";
      break;
    case 's':
      ext = ".stl";
      break;
    case 'g':
      ext = ".gltf";
      break;
    case 'b':
      ext = ".glb";
      break;
    default:
      break;
  }
  static const std::string base = [] {
    const char* tmp = std::getenv("TMPDIR");
    return std::string(tmp && *tmp ? tmp : "/tmp") + "/m4face_fuzz_mesh_" +
           std::to_string(getpid());
  }();
  const std::string path = base + ext;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data + 1, 1, size - 1, f);
  std::fclose(f);
  m4face::face::MeshReadOptions o;
  o.max_vertices = 1 << 16;
  o.max_file_bytes = 1 << 20;
  o.max_texture_bytes = 1 << 20;
  auto meshes = m4face::face::read_mesh_file(path, o);
  if (meshes.ok()) {
    for (const auto& m : meshes.value())
      for (uint32_t i : m.triangles)
        if (i >= m.vertex_count()) __builtin_trap();  // the loader promises indices < #V
  }
  std::remove(path.c_str());
  return 0;
}
