// Mesh and texture reading. OpenMesh for OBJ/PLY/OFF/STL, Assimp for the rest, libpng for
// PNG. OpenMesh's MeshIO.hh must come before any mesh header.
// GCC 12 reports a false maybe-uninitialized inside OpenMesh's VectorT copies (seen with
// -O2 and the sanitizers); it is OpenMesh's code, not this file's.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <png.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "m4face/face/mesh_io.h"

namespace m4face::face {
namespace {

namespace fs = std::filesystem;

struct OmTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3f;
  using Color = OpenMesh::Vec4f;
  VertexAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<OmTraits>;

Error file_error(ErrorKind kind, const std::string& path, std::string message) {
  return make_error(kind, std::move(message), Location{path, -1, -1, -1, {}});
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool all_finite(const std::vector<float>& v) {
  return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
}

// OpenMesh reports through its global omerr() stream. It is redirected once, for the
// program's life, into a buffer that each read (under the mutex) clears and collects, so
// that its messages become part of the error and never reach the terminal unasked.
// (Connecting per read would leak: OpenMesh's disconnect does not free the target.)
std::mutex& openmesh_mutex() {
  static std::mutex m;
  return m;
}
std::ostringstream& openmesh_log() {
  static std::ostringstream* log = [] {
    auto* s = new std::ostringstream;  // immortal: omerr() keeps a pointer to it
    omerr().connect(*s);
    omerr().disconnect(std::cerr);
    omlog().disable();
    return s;
  }();
  return *log;
}

Result<std::vector<MeshData>> read_with_openmesh(const std::string& path, const MeshReadOptions& opt) {
  OmMesh mesh;
  mesh.request_vertex_colors();
  mesh.request_vertex_texcoords2D();
  OpenMesh::IO::Options io_opt = OpenMesh::IO::Options::VertexColor | OpenMesh::IO::Options::VertexTexCoord;
  bool ok = false;
  std::string om_message;
  {
    std::lock_guard lock(openmesh_mutex());
    std::ostringstream& log = openmesh_log();
    log.str("");
    ok = OpenMesh::IO::read_mesh(mesh, path, io_opt);
    omerr().flush();
    om_message = log.str();
  }
  while (!om_message.empty() && std::isspace(static_cast<unsigned char>(om_message.back()))) om_message.pop_back();
  if (!ok)
    return file_error(ErrorKind::kSyntax, path,
                      "the mesh reader rejected the file" + (om_message.empty() ? "" : ": " + om_message));
  if (mesh.n_vertices() > opt.max_vertices)
    return file_error(ErrorKind::kLimitExceeded, path,
                      std::to_string(mesh.n_vertices()) + " vertices, more than the limit of " +
                          std::to_string(opt.max_vertices));
  size_t split = 0;
  for (auto fh : mesh.faces())
    if (mesh.status(fh).fixed_nonmanifold()) ++split;
  if (split > 0)
    return file_error(ErrorKind::kInvalid, path,
                      "the mesh is not manifold: " + std::to_string(split) +
                          " faces share an edge with two others or are oriented against their "
                          "neighbours");
  if (!om_message.empty() && opt.warn) opt.warn(path + ": " + om_message);

  MeshData m;
  const size_t nv = mesh.n_vertices();
  m.positions.reserve(3 * nv);
  for (auto vh : mesh.vertices()) {
    const auto& p = mesh.point(vh);
    m.positions.insert(m.positions.end(), {p[0], p[1], p[2]});
  }
  if (io_opt.check(OpenMesh::IO::Options::VertexColor)) {
    m.colors.reserve(4 * nv);
    for (auto vh : mesh.vertices()) {
      const auto& c = mesh.color(vh);
      for (int k = 0; k < 4; ++k) m.colors.push_back(std::clamp(c[k], 0.0f, 1.0f));
    }
    if (!io_opt.check(OpenMesh::IO::Options::ColorAlpha))
      for (size_t v = 0; v < nv; ++v) m.colors[4 * v + 3] = 1.0f;
  }
  if (io_opt.check(OpenMesh::IO::Options::VertexTexCoord)) {
    m.uvs.reserve(2 * nv);
    for (auto vh : mesh.vertices()) {
      const auto& t = mesh.texcoord2D(vh);
      m.uvs.insert(m.uvs.end(), {t[0], t[1]});
    }
  }
  m.triangles.reserve(3 * mesh.n_faces());
  for (auto fh : mesh.faces())
    for (auto vh : mesh.fv_range(fh)) m.triangles.push_back(static_cast<uint32_t>(vh.idx()));
  std::vector<MeshData> out;
  out.push_back(std::move(m));
  return out;
}

Result<Texture> texture_from_embedded(const aiTexture& t, const std::string& name) {
  if (t.mHeight == 0) {
    const auto* bytes = reinterpret_cast<const uint8_t*>(t.pcData);
    std::string hint(t.achFormatHint, strnlen(t.achFormatHint, sizeof t.achFormatHint));
    if (hint != "png" && !(t.mWidth >= 8 && std::memcmp(bytes, "\x89PNG", 4) == 0))
      return make_error(ErrorKind::kUnsupported, "embedded texture '" + name + "' is " +
                                                     (hint.empty() ? "not PNG" : hint) +
                                                     "; only PNG textures are supported");
    return decode_png({bytes, t.mWidth}, name);
  }
  if (t.mWidth > 16384 || t.mHeight > 16384)
    return make_error(ErrorKind::kLimitExceeded, "embedded texture '" + name + "' is too large");
  Texture out;
  out.width = static_cast<int>(t.mWidth);
  out.height = static_cast<int>(t.mHeight);
  out.rgba.resize(static_cast<size_t>(t.mWidth) * t.mHeight * 4);
  for (size_t i = 0; i < static_cast<size_t>(t.mWidth) * t.mHeight; ++i) {
    const aiTexel& x = t.pcData[i];
    out.rgba[4 * i] = x.r;
    out.rgba[4 * i + 1] = x.g;
    out.rgba[4 * i + 2] = x.b;
    out.rgba[4 * i + 3] = x.a;
  }
  return out;
}

// The diffuse texture of a material: embedded ("*N" or by file name) or a file next to the
// mesh. Problems are warnings: the part is then drawn with its colours only.
Texture material_texture(const aiScene& scene, const aiMaterial& mat, const std::string& path,
                         const WarnFn& warn) {
  aiString tex_path;
  if (mat.GetTexture(aiTextureType_DIFFUSE, 0, &tex_path) != AI_SUCCESS || tex_path.length == 0) return {};
  const std::string name = tex_path.C_Str();
  const aiTexture* embedded = scene.GetEmbeddedTexture(tex_path.C_Str());
  Result<Texture> t = embedded ? texture_from_embedded(*embedded, name)
                               : read_png_file((fs::path(path).parent_path() / name).string());
  if (!t.ok()) {
    if (warn) warn(path + ": texture '" + name + "' not used: " + t.error().to_string());
    return {};
  }
  return std::move(t).value();
}

Result<std::vector<MeshData>> read_with_assimp(const std::string& path, const MeshReadOptions& opt) {
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                                  aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure);
  if (!scene || !scene->mRootNode)
    return file_error(ErrorKind::kSyntax, path, std::string("the mesh reader rejected the file: ") +
                                                    importer.GetErrorString());
  std::vector<MeshData> out;
  size_t total = 0;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const aiMesh& am = *scene->mMeshes[i];
    if (!(am.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    total += am.mNumVertices;
    if (total > opt.max_vertices)
      return file_error(ErrorKind::kLimitExceeded, path,
                        "more than the limit of " + std::to_string(opt.max_vertices) + " vertices");
    MeshData m;
    m.name = am.mName.C_Str();
    for (unsigned v = 0; v < am.mNumVertices; ++v)
      m.positions.insert(m.positions.end(), {am.mVertices[v].x, am.mVertices[v].y, am.mVertices[v].z});
    if (am.HasVertexColors(0))
      for (unsigned v = 0; v < am.mNumVertices; ++v) {
        const aiColor4D& c = am.mColors[0][v];
        for (float x : {c.r, c.g, c.b, c.a}) m.colors.push_back(std::clamp(x, 0.0f, 1.0f));
      }
    if (am.HasTextureCoords(0))
      for (unsigned v = 0; v < am.mNumVertices; ++v)
        m.uvs.insert(m.uvs.end(), {am.mTextureCoords[0][v].x, am.mTextureCoords[0][v].y});
    for (unsigned f = 0; f < am.mNumFaces; ++f) {
      const aiFace& face = am.mFaces[f];
      if (face.mNumIndices != 3) continue;
      m.triangles.insert(m.triangles.end(), {face.mIndices[0], face.mIndices[1], face.mIndices[2]});
    }
    if (am.mMaterialIndex < scene->mNumMaterials)
      m.texture = material_texture(*scene, *scene->mMaterials[am.mMaterialIndex], path, opt.warn);
    out.push_back(std::move(m));
  }
  return out;
}

void png_error_fn(png_structp png, png_const_charp msg) {
  auto* err = static_cast<std::string*>(png_get_error_ptr(png));
  *err = msg;
  png_longjmp(png, 1);
}
void png_warning_fn(png_structp, png_const_charp) {}

struct PngSource {
  std::span<const uint8_t> bytes;
  size_t pos = 0;
};
void png_read_fn(png_structp png, png_bytep out, png_size_t n) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > src->bytes.size() - src->pos) png_error(png, "the PNG data ends early");
  std::memcpy(out, src->bytes.data() + src->pos, n);
  src->pos += n;
}

}  // namespace

Result<std::vector<MeshData>> read_mesh_file(const std::string& path, const MeshReadOptions& options) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    return file_error(ErrorKind::kIo, path, fs::exists(path, ec) ? "not a regular file" : "no such file");
  if (!std::ifstream(path, std::ios::binary)) return file_error(ErrorKind::kIo, path, "cannot be opened for reading");
  const std::string ext = lower_extension(path);
  Result<std::vector<MeshData>> meshes = std::vector<MeshData>{};
  try {
    if (ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl") {
      meshes = read_with_openmesh(path, options);
    } else if (ext == ".gltf" || ext == ".glb" || ext == ".dae" || ext == ".zae" || ext == ".fbx" ||
               ext == ".3ds" || ext == ".x3d" || ext == ".blend") {
      meshes = read_with_assimp(path, options);
    } else {
      return file_error(ErrorKind::kUnsupported, path,
                        "unknown mesh format '" + ext +
                            "'; expected .obj, .ply, .off, .stl (OpenMesh) or .gltf, .glb, .dae, .zae, .fbx "
                            "(Assimp)");
    }
  } catch (const std::exception& e) {
    return file_error(ErrorKind::kSyntax, path, std::string("the mesh reader failed: ") + e.what());
  }
  if (!meshes.ok()) return meshes;
  size_t triangles = 0;
  for (MeshData& m : meshes.value()) {
    if (!all_finite(m.positions)) return file_error(ErrorKind::kInvalid, path, "a vertex coordinate is not finite");
    if (!all_finite(m.uvs)) m.uvs.clear();
    triangles += m.triangles.size() / 3;
  }
  if (triangles == 0) return file_error(ErrorKind::kInvalid, path, "the file holds no triangles (empty mesh)");
  return meshes;
}

Result<Texture> decode_png(std::span<const uint8_t> bytes, const std::string& name) {
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0)
    return make_error(ErrorKind::kBadHeader, "not a PNG file", Location{name, -1, -1, 0, {}});
  std::string err;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, png_error_fn, png_warning_fn);
  if (!png) return make_error(ErrorKind::kIo, "out of memory", Location{name, -1, -1, -1, {}});
  png_infop info = png_create_info_struct(png);
  PngSource src{bytes, 0};
  Texture out;
  std::vector<png_bytep> rows;
  // libpng reports errors by longjmp; nothing with a destructor may be created after this
  // point and before the end of the reading.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return make_error(ErrorKind::kSyntax, "bad PNG data: " + err, Location{name, -1, -1, -1, {}});
  }
  png_set_read_fn(png, &src, png_read_fn);
  png_set_user_limits(png, 16384, 16384);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  const int color_type = png_get_color_type(png, info);
  png_set_expand(png);
  png_set_strip_16(png);
  if (color_type == PNG_COLOR_TYPE_GRAY || color_type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  out.width = static_cast<int>(w);
  out.height = static_cast<int>(h);
  out.rgba.resize(static_cast<size_t>(w) * h * 4);
  rows.resize(h);
  for (png_uint_32 y = 0; y < h; ++y) rows[y] = out.rgba.data() + static_cast<size_t>(y) * w * 4;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return out;
}

Result<Texture> read_png_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return file_error(ErrorKind::kIo, path, "cannot be opened for reading");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return decode_png(bytes, path);
}

Status check_manifold(std::span<const uint32_t> triangles, size_t vertex_count, const std::string& what,
                      const WarnFn& warn) {
  for (uint32_t i : triangles)
    if (i >= vertex_count)
      return make_error(ErrorKind::kOutOfRange,
                        "a triangle uses vertex " + std::to_string(i) + " of " + std::to_string(vertex_count),
                        Location{what, -1, -1, -1, {}});
  // Directed edges as (low << 32 | high) << 1 | (low -> high); sorted, equal undirected
  // edges are adjacent.
  std::vector<uint64_t> edges;
  edges.reserve(triangles.size());
  for (size_t t = 0; t + 2 < triangles.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = triangles[t + k], b = triangles[t + (k + 1) % 3];
      const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      edges.push_back(key << 1 | (a < b ? 1u : 0u));
    }
  std::sort(edges.begin(), edges.end());
  bool warned = false;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    int forward = 0;
    while (j < edges.size() && (edges[j] >> 1) == (edges[i] >> 1)) forward += static_cast<int>(edges[j++] & 1);
    const size_t uses = j - i;
    const auto lo = static_cast<uint32_t>(edges[i] >> 33), hi = static_cast<uint32_t>((edges[i] >> 1) & 0xffffffffu);
    if (uses > 2)
      return make_error(ErrorKind::kInvalid,
                        "the mesh is not manifold: edge " + std::to_string(lo) + "-" + std::to_string(hi) +
                            " is used by " + std::to_string(uses) + " triangles",
                        Location{what, -1, -1, -1, {}});
    if (uses == 2 && forward != 1 && !warned && warn) {
      warn(what + ": triangles around edge " + std::to_string(lo) + "-" + std::to_string(hi) +
           " are wound inconsistently (some faces point inward)");
      warned = true;
    }
    i = j;
  }
  return {};
}

}  // namespace m4face::face
