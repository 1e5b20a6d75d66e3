// load_face: a face description and its meshes, or a bare mesh; the default head's path.
#include "m4face/face/face_loader.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>

#include "m4face/base/read_file.h"

namespace m4face::face {
namespace {

namespace fs = std::filesystem;

constexpr uint64_t kMaxDescriptionBytes = uint64_t{64} << 20;

Result<std::string> read_text(const std::string& path) {
  return read_regular_file(path, kMaxDescriptionBytes, "face description");
}

// All meshes of a file merged into one (index offsets; the first texture found).
MeshData merge(std::vector<MeshData>& meshes) {
  if (meshes.size() == 1) return std::move(meshes.front());
  MeshData out;
  const bool colors = std::any_of(meshes.begin(), meshes.end(),
                                  [](const MeshData& m) { return !m.colors.empty(); });
  const bool uvs =
      std::any_of(meshes.begin(), meshes.end(), [](const MeshData& m) { return !m.uvs.empty(); });
  for (MeshData& m : meshes) {
    const auto base = static_cast<uint32_t>(out.vertex_count());
    out.positions.insert(out.positions.end(), m.positions.begin(), m.positions.end());
    if (colors) {
      if (m.colors.empty())
        out.colors.insert(out.colors.end(), 4 * m.vertex_count(), 1.0f);
      else
        out.colors.insert(out.colors.end(), m.colors.begin(), m.colors.end());
    }
    if (uvs) {
      if (m.uvs.empty())
        out.uvs.insert(out.uvs.end(), 2 * m.vertex_count(), 0.0f);
      else
        out.uvs.insert(out.uvs.end(), m.uvs.begin(), m.uvs.end());
    }
    for (uint32_t i : m.triangles) out.triangles.push_back(i + base);
    if (out.texture.width == 0 && m.texture.width > 0) out.texture = std::move(m.texture);
  }
  return out;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

}  // namespace

Result<FaceModel> load_face(const std::string& path, const LoadOptions& options) {
  MeshReadOptions mesh_opt{options.max_vertices, options.warn, options.max_file_bytes,
                           options.max_texture_bytes};
  AssembleOptions asm_opt{options.require_feature_points, options.warn};
  if (lower(fs::path(path).extension().string()) != ".json") {
    // A bare mesh: one skin part, MPEG-4 frame, millimetres, no feature points.
    auto meshes = read_mesh_file(path, mesh_opt);
    if (!meshes.ok()) return meshes.error();
    if (options.require_feature_points)
      return make_error(ErrorKind::kMissing,
                        "a bare mesh has no feature points; describe the face in a JSON face file "
                        "(see README.md, "
                        "\"Face files\")",
                        Location{path, -1, -1, -1, "feature_points"});
    FaceDescription d;
    d.name = fs::path(path).stem().string();
    d.unit_mm = 1;
    d.parts.push_back(
        {"skin", PartKind::kSkin, fs::path(path).filename().string(), {}, {}, std::nullopt});
    std::vector<MeshData> parts;
    parts.push_back(merge(meshes.value()));
    if (options.warn)
      options.warn(
          path +
          ": a bare mesh: taken as skin in millimetres, MPEG-4 frame (y up, looking along +z)");
    return assemble_face(d, std::move(parts), path, asm_opt);
  }

  auto text = read_text(path);
  if (!text.ok()) return text.error();
  auto desc = parse_face_description(text.value(), path);
  if (!desc.ok()) return desc.error();
  const fs::path dir = fs::path(path).parent_path();
  std::map<std::string, std::vector<MeshData>> files;  // each file read once
  std::map<std::string, Result<Texture>> textures;     // each texture decoded once
  std::map<std::string, size_t> texture_uses;          // parts still to take each one
  for (const PartDescription& pd : desc->parts)
    if (!pd.texture.empty()) ++texture_uses[(dir / pd.texture).string()];
  std::vector<MeshData> parts;
  for (size_t i = 0; i < desc->parts.size(); ++i) {
    const PartDescription& pd = desc->parts[i];
    const std::string item = "parts[" + std::to_string(i) + "]";
    const std::string mesh_path = (dir / pd.mesh).string();
    auto it = files.find(mesh_path);
    if (it == files.end()) {
      auto meshes = read_mesh_file(mesh_path, mesh_opt);
      if (!meshes.ok()) {
        // Named by the description and the item; the mesh file's own error follows.
        Error e = meshes.error();
        e.message = "part \"" + pd.name + "\": " + e.to_string();
        e.where = Location{path, -1, -1, -1, item + ".mesh"};
        return e;
      }
      it = files.emplace(mesh_path, std::move(meshes).value()).first;
    }
    std::vector<MeshData> chosen;
    for (const MeshData& m : it->second)
      if (pd.mesh_name.empty() || m.name == pd.mesh_name) chosen.push_back(m);
    if (chosen.empty())
      return make_error(
          ErrorKind::kMissing,
          "part \"" + pd.name + "\": " + mesh_path + " has no mesh named \"" + pd.mesh_name + "\"",
          Location{path, -1, -1, -1, item + ".mesh_name"});
    MeshData m = merge(chosen);
    if (!pd.texture.empty()) {
      const std::string tex_path = (dir / pd.texture).string();
      auto cached = textures.find(tex_path);
      if (cached == textures.end())
        cached =
            textures.emplace(tex_path, read_png_file(tex_path, options.max_texture_bytes)).first;
      const Result<Texture>& tex = cached->second;
      if (!tex.ok()) {
        Error e = tex.error();
        e.message = "part \"" + pd.name + "\" texture: " + e.to_string();
        e.where = Location{path, -1, -1, -1, item + ".texture"};
        return e;
      }
      // The last part to use a texture takes the decoded image, the others a copy (an
      // image of a few MB: copying each was a tenth of the load's page faults).
      if (--texture_uses[tex_path] == 0)
        m.texture = std::move(cached->second).value();
      else
        m.texture = tex.value();
      if (m.uvs.empty() && options.warn)
        options.warn(path + ": part \"" + pd.name + "\" has a texture but no UVs");
    }
    parts.push_back(std::move(m));
  }
  return assemble_face(desc.value(), std::move(parts), path, asm_opt);
}

std::string default_face_path() {
  const fs::path build = fs::path(M4FACE_BUILD_DEFAULT_HEAD_DIR) / "face.json";
  std::error_code ec;
  if (fs::exists(build, ec)) return build.string();
  const fs::path dir = executable_dir();
  if (!dir.empty()) {
    const fs::path installed = dir / ".." / "share" / "m4face" / "default_head" / "face.json";
    if (fs::exists(installed, ec)) return installed.lexically_normal().string();
  }
  const fs::path prefix = fs::path(M4FACE_INSTALL_DEFAULT_HEAD_DIR) / "face.json";
  if (fs::exists(prefix, ec)) return prefix.string();
  return build.string();
}

Result<FaceModel> load_default_face(const LoadOptions& options) {
  const std::string path = default_face_path();
  std::error_code ec;
  if (!fs::exists(path, ec))
    return make_error(
        ErrorKind::kMissing,
        "the default head is not built. It is made at build time from "
        "/usr/share/assimp/models/Collada/human.zae: install it with 'apt-get install "
        "assimp-testmodels' and rebuild (target m4face_default_head)",
        Location{path, -1, -1, -1, {}});
  return load_face(path, options);
}

}  // namespace m4face::face
