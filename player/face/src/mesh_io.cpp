// Mesh and texture reading. OpenMesh for OBJ/PLY/OFF/STL, Assimp for the rest, libpng for
// PNG. OpenMesh's MeshIO.hh must come before any mesh header.
// GCC 12 reports a false maybe-uninitialized inside OpenMesh's VectorT copies (seen with
// -O2 and the sanitizers); it is OpenMesh's code, not this file's.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <png.h>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <assimp/Importer.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

#include "m4face/base/read_file.h"
#include "m4face/face/mesh_io.h"
#include "m4face/face/topology.h"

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
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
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

// OpenMesh's collected messages as one line in the project's words. Its readers write
// fragments without separators ("1The reader encountered invalid faces, that could not be
// added.": a count glued to the sentence), one line per bad face ("ImporterT: Face has equal
// vertices", repeated) and leading blanks. The faces it left out become "the mesh reader
// left out N faces ..." by kind; anything else is kept word for word after "OpenMesh: ",
// trimmed, a repeat counted; the parts are joined by "; " in the order first seen.
std::string openmesh_message(const std::string& log) {
  struct Part {
    std::string text;  // a kind of face left out ("" when `plain` is set), or OpenMesh's line
    bool plain = false;
    size_t times = 0;
  };
  std::vector<Part> parts;
  auto add = [&](const std::string& text, bool plain, size_t times) {
    for (Part& p : parts)
      if (p.text == text && p.plain == plain) {
        p.times += times;
        return;
      }
    parts.push_back({text, plain, times});
  };
  static constexpr std::string_view kInvalidFaces =
      "The reader encountered invalid faces, that could not be added.";
  std::istringstream lines(log);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    line = line.substr(first, line.find_last_not_of(" \t\r") - first + 1);
    const size_t digits = line.find_first_not_of("0123456789");
    if (digits != std::string::npos && std::string_view(line).substr(digits) == kInvalidFaces)
      add("it could not add (a face that names a vertex twice, or one its surface cannot take)",
          false, digits > 0 ? std::strtoull(line.c_str(), nullptr, 10) : 1);
    else if (line == "ImporterT: Face has equal vertices")
      add("that name a vertex twice", false, 1);
    else if (line == "ImporterT: Face contains invalid vertex index")
      add("with a vertex index past the vertices", false, 1);
    else
      add(line, true, 1);
  }
  std::string out;
  for (const Part& p : parts) {
    if (!out.empty()) out += "; ";
    if (p.plain) {
      out += "OpenMesh: " + p.text;
      if (p.times > 1) out += " (" + std::to_string(p.times) + " times)";
    } else {
      std::string kind = p.text;
      if (p.times == 1 && kind.rfind("that name ", 0) == 0) kind.replace(0, 9, "that names");
      out += "the mesh reader left out " + std::to_string(p.times) +
             (p.times == 1 ? " face " : " faces ") + kind;
    }
  }
  return out;
}

// Whether a PLY file's vertices have an alpha property (OpenMesh 9.0 reads it but does not
// report it: without this a clear vertex, a cornea's, came out opaque).
bool ply_vertex_alpha(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::string line;
  bool vertex = false;
  for (size_t bytes = 0; std::getline(f, line) && bytes < 65536; bytes += line.size() + 1) {
    std::istringstream words(line);
    std::string w0, w1, w2, w3;
    words >> w0 >> w1 >> w2 >> w3;
    if (w0 == "end_header") break;
    if (w0 == "element") vertex = w1 == "vertex";
    if (vertex && w0 == "property" && w1 != "list" && w2 == "alpha") return true;
  }
  return false;
}

Result<std::vector<MeshData>> read_with_openmesh(const std::string& path,
                                                 const MeshReadOptions& opt) {
  OmMesh mesh;
  mesh.request_vertex_colors();
  mesh.request_vertex_texcoords2D();
  OpenMesh::IO::Options io_opt =
      OpenMesh::IO::Options::VertexColor | OpenMesh::IO::Options::VertexTexCoord;
  bool ok = false;
  std::string om_message;
  {
    std::lock_guard lock(openmesh_mutex());
    std::ostringstream& log = openmesh_log();
    log.str("");
    ok = OpenMesh::IO::read_mesh(mesh, path, io_opt);
    omerr().flush();
    om_message = openmesh_message(log.str());
  }
  if (!ok)
    return file_error(
        ErrorKind::kSyntax, path,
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
    // OBJ, PLY and STL are checked with their places before (check_obj, check_ply_body,
    // check_stl); this catches whatever else OpenMesh reads as it is (binary OFF).
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return file_error(
          ErrorKind::kInvalid, path,
          "vertex " + std::to_string(vh.idx()) + " has a coordinate that is not finite");
    m.positions.insert(m.positions.end(), {p[0], p[1], p[2]});
  }
  if (io_opt.check(OpenMesh::IO::Options::VertexColor)) {
    m.colors.reserve(4 * nv);
    for (auto vh : mesh.vertices()) {
      const auto& c = mesh.color(vh);
      for (int k = 0; k < 4; ++k) m.colors.push_back(std::clamp(c[k], 0.0f, 1.0f));
    }
    if (!io_opt.check(OpenMesh::IO::Options::ColorAlpha) &&
        !(lower_extension(path) == ".ply" && ply_vertex_alpha(path)))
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
                         const WarnFn& warn, uint64_t max_texture_bytes) {
  aiString tex_path;
  if (mat.GetTexture(aiTextureType_DIFFUSE, 0, &tex_path) != AI_SUCCESS || tex_path.length == 0)
    return {};
  const std::string name = tex_path.C_Str();
  const aiTexture* embedded = scene.GetEmbeddedTexture(tex_path.C_Str());
  Result<Texture> t =
      embedded ? texture_from_embedded(*embedded, name)
               : read_png_file((fs::path(path).parent_path() / name).string(), max_texture_bytes);
  if (!t.ok()) {
    if (warn) warn(path + ": texture '" + name + "' not used: " + t.error().to_string());
    return {};
  }
  return std::move(t).value();
}

// The JSON of a .gltf file or of a .glb's first chunk; empty when it is neither.
std::string gltf_json(const std::string& path, const std::string& ext) {
  std::ifstream f(path, std::ios::binary);
  if (ext == ".gltf") return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  unsigned char h[20];
  if (ext != ".glb" || !f.read(reinterpret_cast<char*>(h), sizeof h) ||
      std::memcmp(h, "glTF", 4) != 0 || std::memcmp(h + 16, "JSON", 4) != 0)
    return {};
  const size_t length =
      size_t{h[12]} | size_t{h[13]} << 8 | size_t{h[14]} << 16 | size_t{h[15]} << 24;
  std::string json(length, '\0');  // within the file: check_glb ran first
  f.read(json.data(), static_cast<std::streamsize>(length));
  json.resize(static_cast<size_t>(f.gcount()));
  return json;
}

// Assimp's glTF 2 importer drops, without a word, every triangle with an index past its
// primitive's vertices. Each primitive becomes one mesh of an import without
// post-processing, in order, so its face count is compared with what the accessors say.
Status check_gltf_triangles(const std::string& path, const std::string& ext) {
  const nlohmann::json doc = nlohmann::json::parse(gltf_json(path, ext), nullptr, false);
  if (!doc.is_object() || !doc.contains("meshes") || !doc["meshes"].is_array()) return {};
  const nlohmann::json* accessors =
      doc.contains("accessors") && doc["accessors"].is_array() ? &doc["accessors"] : nullptr;
  auto count_of = [&](const nlohmann::json& index) -> int64_t {
    if (!accessors || !index.is_number_unsigned() || index.get<size_t>() >= accessors->size())
      return -1;
    const nlohmann::json& a = (*accessors)[index.get<size_t>()];
    return a.contains("count") && a["count"].is_number_unsigned() ? a["count"].get<int64_t>() : -1;
  };
  struct Expected {
    size_t mesh, primitive;
    int64_t triangles;  // -1: not a triangle primitive, or unknown
  };
  std::vector<Expected> expected;
  for (size_t m = 0; m < doc["meshes"].size(); ++m) {
    const nlohmann::json& mesh = doc["meshes"][m];
    if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array())
      return {};
    for (size_t p = 0; p < mesh["primitives"].size(); ++p) {
      const nlohmann::json& prim = mesh["primitives"][p];
      if (!prim.is_object()) return {};
      const int mode =
          prim.contains("mode") && prim["mode"].is_number_integer() ? prim["mode"].get<int>() : 4;
      int64_t n = -1;
      if (prim.contains("indices")) {
        n = count_of(prim["indices"]);
      } else if (prim.contains("attributes") && prim["attributes"].is_object() &&
                 prim["attributes"].contains("POSITION")) {
        n = count_of(prim["attributes"]["POSITION"]);
      }
      int64_t tris = -1;
      if (n >= 0 && mode == 4) tris = n / 3;
      if (n >= 0 && (mode == 5 || mode == 6)) tris = std::max<int64_t>(n - 2, 0);
      expected.push_back({m, p, tris});
    }
  }
  Assimp::Importer importer;
  const aiScene* raw = importer.ReadFile(path, 0);
  if (!raw || raw->mNumMeshes != expected.size())
    return {};  // not one mesh per primitive: no verdict
  for (size_t i = 0; i < expected.size(); ++i) {
    const Expected& e = expected[i];
    const int64_t got = raw->mMeshes[i]->mNumFaces;
    if (e.triangles > 0 && got < e.triangles)
      return make_error(ErrorKind::kOutOfRange,
                        std::to_string(e.triangles - got) + " of " + std::to_string(e.triangles) +
                            " triangles use a vertex index past the primitive's " +
                            std::to_string(raw->mMeshes[i]->mNumVertices) + " vertices",
                        Location{path, -1, -1, -1,
                                 "meshes[" + std::to_string(e.mesh) + "].primitives[" +
                                     std::to_string(e.primitive) + "].indices"});
  }
  return {};
}

Result<std::vector<MeshData>> read_with_assimp(const std::string& path,
                                               const MeshReadOptions& opt) {
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure);
  if (!scene || !scene->mRootNode)
    return file_error(
        ErrorKind::kSyntax, path,
        std::string("the mesh reader rejected the file: ") + importer.GetErrorString());
  const std::string ext = lower_extension(path);
  if (ext == ".gltf" || ext == ".glb")
    if (Status s = check_gltf_triangles(path, ext); !s.ok()) return s.error();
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
      m.positions.insert(m.positions.end(),
                         {am.mVertices[v].x, am.mVertices[v].y, am.mVertices[v].z});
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
      m.texture = material_texture(*scene, *scene->mMaterials[am.mMaterialIndex], path, opt.warn,
                                   opt.max_texture_bytes);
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

// A GLB's chunks must lie inside the file: Assimp allocates what a chunk header claims
// (a 160 KB file claiming a 2 GB JSON chunk would take 2 GB).
Status check_glb(const std::string& path, uint64_t file_size) {
  std::ifstream f(path, std::ios::binary);
  unsigned char h[12];
  // Without the magic Assimp would look for another importer by content and may find
  // one (its PLY reader crashed on a .glb holding PLY text; fuzz_mesh_loader).
  if (!f.read(reinterpret_cast<char*>(h), sizeof h) || std::memcmp(h, "glTF", 4) != 0)
    return make_error(ErrorKind::kSyntax,
                      "not a binary glTF file: expected the 12-byte header starting \"glTF\"",
                      Location{path, -1, -1, 0, {}});
  auto u32 = [](const unsigned char* b) {
    return uint64_t{b[0]} | uint64_t{b[1]} << 8 | uint64_t{b[2]} << 16 | uint64_t{b[3]} << 24;
  };
  const uint64_t declared = u32(h + 8);
  if (declared > file_size)
    return make_error(ErrorKind::kLimitExceeded,
                      "the GLB header declares " + std::to_string(declared) +
                          " bytes, the file has " + std::to_string(file_size),
                      Location{path, -1, -1, 8 * 8, {}});
  uint64_t at = 12;
  for (int chunk = 0; at + 8 <= declared; ++chunk) {
    unsigned char c[8];
    f.seekg(static_cast<std::streamoff>(at));
    if (!f.read(reinterpret_cast<char*>(c), sizeof c)) break;
    const uint64_t length = u32(c);
    if (length > declared - at - 8)
      return make_error(
          ErrorKind::kLimitExceeded,
          std::string(chunk == 0 ? "the JSON chunk" : "chunk " + std::to_string(chunk)) +
              " claims " + std::to_string(length) + " bytes, only " +
              std::to_string(declared - at - 8) + " follow in the file",
          Location{path, -1, -1, 8 * static_cast<int64_t>(at), {}});
    at += 8 + length;
  }
  return {};
}

// `s` without the blanks (space, tab, CR, LF) at either end.
std::string_view trim_blanks(std::string_view s) {
  const size_t first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

// A line's first word and the rest after it, both trimmed.
std::pair<std::string_view, std::string_view> keyword_and_rest(std::string_view line) {
  line = trim_blanks(line);
  const size_t end = line.find_first_of(" \t");
  if (end == std::string_view::npos) return {line, {}};
  return {line.substr(0, end), trim_blanks(line.substr(end))};
}

// The material library an OBJ's "mtllib <name>" line makes OpenMesh open: the rest of
// the line appended to the OBJ's folder (up to its last '/', else "./"), even when it
// starts with '/'.
std::string obj_material_library(const std::string& obj_path, std::string_view name) {
  const size_t slash = obj_path.rfind('/');
  return (slash == std::string::npos ? std::string("./") : obj_path.substr(0, slash + 1)) +
         std::string(name);
}

// OBJ, line by line, before OpenMesh reads it: every "v" coordinate is a finite number
// and every face index names a vertex (and texture coordinate, normal) of the file.
// A face that names a vertex twice is a warning with its place, not an error: it names
// only vertices that exist, so leaving it out shifts no numbering, and exporters write
// them (a quad collapsed to a triangle). OpenMesh's OBJ reader drops the repeats without
// a word, and the face with them when fewer than 3 vertices remain; the warning says
// which happened, at the first such face, with the count. A material library ("mtllib")
// that exists is a regular file within the mesh file limit: OpenMesh opens it by name and
// reads it to its end (a FIFO hung it; a device such as /dev/zero has no end). A
// missing one is OpenMesh's warning, as before.
Status check_obj(const std::string& path, const MeshReadOptions& options) {
  const WarnFn& warn = options.warn;
  std::ifstream f(path, std::ios::binary);
  if (!f) return file_error(ErrorKind::kIo, path, "cannot be opened for reading");
  std::string line;
  // Faces naming a vertex twice: [0] left out (fewer than 3 others), [1] read without the
  // repeat. The first one's place and vertex, and how many.
  struct Repeat {
    int64_t count = 0, line = 0, column = 0, vertex = 0, last_line = 0;
  } repeats[2];
  std::vector<std::pair<int64_t, int64_t>> face;  // a face's vertices (1-based) and columns
  std::vector<int64_t> sorted;
  int64_t counts[3] = {0, 0, 0};  // v, vt, vn so far
  struct Forward {
    int64_t index = 0, line = 0, column = 0;
  } forward[3];  // the largest positive index of each kind, checked at the end
  const char* kinds[3] = {"vertex", "texture coordinate", "normal"};
  for (int64_t line_no = 1; std::getline(f, line); ++line_no) {
    size_t i = 0;
    auto blank = [&](size_t k) {
      return k < line.size() && (line[k] == ' ' || line[k] == '\t' || line[k] == '\r');
    };
    while (blank(i)) ++i;
    size_t word_end = i;
    while (word_end < line.size() && !blank(word_end)) ++word_end;
    const std::string_view word(line.data() + i, word_end - i);
    auto at = [&](size_t col, ErrorKind kind, const std::string& what) {
      return make_error(kind, what, Location{path, line_no, static_cast<int64_t>(col) + 1, -1, {}});
    };
    if (word == "mtllib") {
      const std::string_view name = keyword_and_rest(line).second;
      const std::string library = obj_material_library(path, name);
      std::error_code ec;
      if (!name.empty() && fs::status(library, ec).type() != fs::file_type::not_found) {
        auto size = regular_file_size(library, options.max_file_bytes, "mesh file");
        if (!size.ok())
          return at(static_cast<size_t>(name.data() - line.data()), size.error().kind,
                    "material library '" + std::string(name) + "' (" + library +
                        "): " + size.error().message);
      }
    } else if (word == "v" || word == "vt" || word == "vn") {
      const int kind = word == "v" ? 0 : word == "vt" ? 1 : 2;
      ++counts[kind];
      size_t k = word_end;
      for (int c = 0; c < (kind == 1 ? 2 : 3); ++c) {
        while (blank(k)) ++k;
        if (k >= line.size()) {
          if (kind == 1 && c == 1) break;  // "vt u" alone is allowed
          return at(k, ErrorKind::kSyntax,
                    "expected " + std::string(kind == 1 ? "2" : "3") + " numbers after '" +
                        std::string(word) + "'");
        }
        const size_t start = k;
        while (k < line.size() && !blank(k)) ++k;
        const std::string token = line.substr(start, k - start);
        char* end = nullptr;
        const double x = std::strtod(token.c_str(), &end);
        if (end != token.c_str() + token.size())
          return at(start, ErrorKind::kSyntax,
                    "expected a number, found '" + token.substr(0, 24) + "'");
        if (!std::isfinite(x))
          return at(start, ErrorKind::kInvalid,
                    std::string(kind == 0 ? "vertex" : kinds[kind]) + " coordinate '" +
                        token.substr(0, 24) + "' is not finite");
      }
    } else if (word == "f" || word == "l" || word == "p") {
      face.clear();
      for (size_t k = word_end;;) {
        while (blank(k)) ++k;
        if (k >= line.size()) break;
        const size_t start = k;
        while (k < line.size() && !blank(k)) ++k;
        // i, i/t, i//n, i/t/n
        size_t p = start;
        for (int kind = 0; kind < 3 && p < k; ++kind) {
          const size_t slash = std::min(line.find('/', p), k);
          if (slash > p) {
            const std::string token = line.substr(p, slash - p);
            char* end = nullptr;
            errno = 0;
            const long long v = std::strtoll(token.c_str(), &end, 10);
            if (end != token.c_str() + token.size() || errno == ERANGE)
              return at(p, ErrorKind::kSyntax,
                        "expected a " + std::string(kinds[kind]) + " index, found '" +
                            token.substr(0, 24) + "'");
            if (v == 0)
              return at(p, ErrorKind::kOutOfRange,
                        std::string(kinds[kind]) + " index 0: OBJ indices start at 1");
            if (v < 0 && -v > counts[kind])
              return at(p, ErrorKind::kOutOfRange,
                        std::string(kinds[kind]) + " index " + token +
                            " reaches before the first " + kinds[kind] + " (" +
                            std::to_string(counts[kind]) + " so far)");
            if (v > forward[kind].index) forward[kind] = {v, line_no, static_cast<int64_t>(p) + 1};
            if (kind == 0)
              face.emplace_back(v > 0 ? v : counts[0] + v + 1, static_cast<int64_t>(p) + 1);
          }
          p = slash + 1;
        }
      }
      if (word == "f" && face.size() >= 2) {
        sorted.clear();
        for (const auto& [v, col] : face) sorted.push_back(v);
        std::sort(sorted.begin(), sorted.end());
        const auto twice = std::adjacent_find(sorted.begin(), sorted.end());
        if (twice != sorted.end()) {
          const int64_t distinct = std::unique(sorted.begin(), sorted.end()) - sorted.begin();
          Repeat& r = repeats[distinct < 3 ? 0 : 1];
          if (r.count++ == 0) {
            r.line = line_no;
            r.vertex = *twice;
            bool seen = false;  // the column of its second mention
            for (const auto& [v, col] : face)
              if (v == r.vertex && std::exchange(seen, true)) {
                r.column = col;
                break;
              }
          }
          r.last_line = line_no;
        }
      }
    }
  }
  if (f.bad()) return file_error(ErrorKind::kIo, path, "read error");
  for (int kind = 0; kind < 3; ++kind)
    if (forward[kind].index > counts[kind])
      return make_error(ErrorKind::kOutOfRange,
                        std::string(kinds[kind]) + " index " + std::to_string(forward[kind].index) +
                            " is past the last " + kinds[kind] + " (the file has " +
                            std::to_string(counts[kind]) + ")",
                        Location{path, forward[kind].line, forward[kind].column, -1, {}});
  for (int i = 0; i < 2; ++i) {
    const Repeat& r = repeats[i];
    if (r.count == 0 || !warn) continue;
    std::string w = path + ":" + std::to_string(r.line) + ":" + std::to_string(r.column) +
                    ": a face names vertex " + std::to_string(r.vertex) + " twice: " +
                    (i == 0 ? "fewer than 3 vertices remain, the face is left out"
                            : "the face is read without the repeat");
    if (r.count > 1)
      w += " (" + std::to_string(r.count) + " such faces, the last at line " +
           std::to_string(r.last_line) + ")";
    warn(w);
  }
  return {};
}

// A PLY header, before OpenMesh reads it: OpenMesh 9.0 crashes on a "property" line
// before any "element" line (found by fuzz_mesh_loader), so the header's structure is
// checked first: "ply", a format line, elements with counts, properties after an element,
// "end_header" within the first 64 KiB.
Status check_ply(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return file_error(ErrorKind::kIo, path, "cannot be opened for reading");
  std::string line;
  size_t bytes = 0;
  bool element = false, format = false;
  for (int64_t line_no = 1; std::getline(f, line); ++line_no) {
    bytes += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    auto at = [&](const std::string& what) {
      return make_error(ErrorKind::kSyntax, "PLY header: " + what,
                        Location{path, line_no, 1, -1, {}});
    };
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (line_no == 1) {
      if (word != "ply") return at("expected \"ply\" on the first line");
      continue;
    }
    if (word == "end_header") {
      if (!format) return at("end_header before the format line");
      return {};
    }
    // OpenMesh 9.0 also loops forever on a format or property line it cannot parse
    // ("Unsupported entry type" without end), so both are checked word by word.
    static const std::set<std::string> kTypes = {
        "char", "uchar", "short", "ushort", "int",   "uint",   "float",   "double",
        "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
    std::string extra;
    if (word == "format") {
      std::string kind, version;
      if (!(words >> kind >> version) || (words >> extra) ||
          (kind != "ascii" && kind != "binary_little_endian" && kind != "binary_big_endian") ||
          version != "1.0")
        return at("expected \"format ascii|binary_little_endian|binary_big_endian 1.0\"");
      format = true;
    } else if (word == "element") {
      std::string name;
      long long count = -1;
      if (!(words >> name >> count) || count < 0) return at("expected \"element <name> <count>\"");
      element = true;
    } else if (word == "property") {
      if (!element) return at("a property before any element");
      std::string type, name;
      if (!(words >> type)) return at("expected \"property <type> <name>\"");
      if (type == "list") {
        std::string count_type, item_type;
        if (!(words >> count_type >> item_type >> name) || (words >> extra) ||
            !kTypes.count(count_type) || !kTypes.count(item_type))
          return at(
              "expected \"property list <count type> <item type> <name>\" with types "
              "char, uchar, short, ushort, int, uint, float, double or their sized names");
      } else if (!(words >> name) || (words >> extra) || !kTypes.count(type)) {
        return at(
            "expected \"property <type> <name>\" with a type char, uchar, short, "
            "ushort, int, uint, float, double or their sized names");
      }
    } else if (word != "comment" && word != "obj_info" && !word.empty()) {
      return at("unknown header line '" + word.substr(0, 24) + "'");
    }
    if (bytes > 64 * 1024) break;
  }
  return make_error(ErrorKind::kSyntax, "PLY header: no end_header within the first 64 KiB",
                    Location{path, -1, -1, -1, {}});
}

// A body value of an ASCII PLY or STL file as a double, or nullopt when the whole token
// is not a number ("nan" and "inf" are numbers here: finiteness is checked by the caller).
std::optional<double> number_token(const std::string& token) {
  char* end = nullptr;
  const double x = std::strtod(token.c_str(), &end);
  if (token.empty() || end != token.c_str() + token.size()) return std::nullopt;
  return x;
}

// The body of a PLY file, after check_ply passed its header: OpenMesh reads a
// vertex coordinate "nan" or "inf" as it is, and drops a face whose index names no vertex
// with only a warning ("The reader encountered invalid faces"), which shifts nothing but
// loses the face. Both are errors with the file, line and column here, as in OBJ. Values
// are read as a stream of blank-separated tokens (an element may span lines); binary
// values by the header's types, their place given as a byte offset.
Status check_ply_body(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return file_error(ErrorKind::kIo, path, "cannot be opened for reading");
  struct Property {
    std::string name, type, count_type;  // type: the list's item type for a list
    bool list = false;
  };
  struct Element {
    std::string name;
    long long count = 0;
    std::vector<Property> properties;
  };
  std::vector<Element> elements;
  std::string line;
  int64_t line_no = 0;
  std::string format;
  while (std::getline(f, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "end_header") break;
    if (word == "format") {
      words >> format;
    } else if (word == "element") {
      Element e;
      words >> e.name >> e.count;
      elements.push_back(e);
    } else if (word == "property" && !elements.empty()) {
      Property prop;
      words >> prop.type;
      prop.list = prop.type == "list";
      if (prop.list) words >> prop.count_type >> prop.type;
      words >> prop.name;
      elements.back().properties.push_back(prop);
    }
  }
  const bool ascii = format == "ascii", big = format == "binary_big_endian";
  if (!ascii && !big && format != "binary_little_endian") return {};
  long long vertex_count = 0;
  for (const Element& e : elements)
    if (e.name == "vertex") vertex_count = e.count;

  // Each property's value types and what is checked of it, resolved once: the loop below
  // runs once per value (about 60k values for the default head's meshes, where naming the
  // types and formatting each binary value as text took about 45 ms of every start).
  enum class Type : uint8_t { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };
  auto type_of = [](const std::string& t) {
    if (t == "char" || t == "int8") return Type::kI8;
    if (t == "uchar" || t == "uint8") return Type::kU8;
    if (t == "short" || t == "int16") return Type::kI16;
    if (t == "ushort" || t == "uint16") return Type::kU16;
    if (t == "int" || t == "int32") return Type::kI32;
    if (t == "uint" || t == "uint32") return Type::kU32;
    if (t == "double" || t == "float64") return Type::kF64;
    return Type::kF32;  // float, float32 (check_ply allowed no others)
  };
  struct Checked {
    Type type, count_type;
    bool coordinate = false;  // a vertex's x, y or z: must be finite
    bool indices = false;     // a face's vertex indices: must name a vertex
  };
  std::vector<std::vector<Checked>> checked(elements.size());
  for (size_t k = 0; k < elements.size(); ++k) {
    const Element& e = elements[k];
    for (const Property& prop : e.properties) {
      Checked c{type_of(prop.type), type_of(prop.list ? prop.count_type : prop.type)};
      c.coordinate = e.name == "vertex" && !prop.list &&
                     (prop.name == "x" || prop.name == "y" || prop.name == "z");
      c.indices = e.name == "face" && prop.list &&
                  (prop.name == "vertex_indices" || prop.name == "vertex_index");
      checked[k].push_back(c);
    }
  }

  // The body's values: ASCII tokens with their line and column, or binary values of the
  // header's types with their byte offset (the body read at once: the file's size was
  // checked before).
  enum class Got { kValue, kEnd, kNotANumber };
  double value = 0;
  std::string token;
  int64_t column = 0, offset = ascii ? 0 : static_cast<int64_t>(f.tellg()), at_offset = 0;
  size_t pos = 0;
  line.clear();
  std::string body;
  if (!ascii) {
    if (offset < 0) return file_error(ErrorKind::kIo, path, "read error");
    f.seekg(0, std::ios::end);
    const auto size = static_cast<int64_t>(f.tellg());
    f.seekg(offset);
    if (size < offset || !f) return file_error(ErrorKind::kIo, path, "read error");
    body.resize(static_cast<size_t>(size - offset));
    if (!f.read(body.data(), static_cast<std::streamsize>(body.size())))
      return file_error(ErrorKind::kIo, path, "read error");
  }
  const int64_t body_start = offset;
  auto next = [&](Type type) -> Got {
    if (!ascii) {
      static constexpr int kSize[] = {1, 1, 2, 2, 4, 4, 4, 8};
      const int size = kSize[static_cast<int>(type)];
      const auto at_body = static_cast<size_t>(offset - body_start);
      if (body.size() - at_body < static_cast<size_t>(size)) return Got::kEnd;
      unsigned char b[8] = {};
      std::memcpy(b, body.data() + at_body, static_cast<size_t>(size));
      at_offset = offset;
      offset += size;
      if (big) std::reverse(b, b + size);
      auto get = [&](auto v) {
        std::memcpy(&v, b, sizeof v);
        return static_cast<double>(v);
      };
      switch (type) {
        case Type::kI8:
          value = get(int8_t{});
          break;
        case Type::kU8:
          value = get(uint8_t{});
          break;
        case Type::kI16:
          value = get(int16_t{});
          break;
        case Type::kU16:
          value = get(uint16_t{});
          break;
        case Type::kI32:
          value = get(int32_t{});
          break;
        case Type::kU32:
          value = get(uint32_t{});
          break;
        case Type::kF64:
          value = get(double{});
          break;
        case Type::kF32:
          value = get(float{});
          break;
      }
      return Got::kValue;
    }
    for (;;) {
      while (pos < line.size() && (line[pos] == ' ' || line[pos] == '\t' || line[pos] == '\r'))
        ++pos;
      if (pos < line.size()) {
        const size_t start = pos;
        while (pos < line.size() && line[pos] != ' ' && line[pos] != '\t' && line[pos] != '\r')
          ++pos;
        token = line.substr(start, pos - start);
        column = static_cast<int64_t>(start) + 1;
        const auto v = number_token(token);
        if (!v) return Got::kNotANumber;
        value = *v;
        return Got::kValue;
      }
      if (!std::getline(f, line)) return Got::kEnd;
      ++line_no;
      pos = 0;
    }
  };
  // The value as an error message shows it: its ASCII token, or a binary value as text.
  auto shown = [&]() {
    if (ascii) return token.substr(0, 24);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", value);
    return std::string(buf).substr(0, 24);
  };
  auto at = [&](ErrorKind kind, const std::string& what) {
    return make_error(kind, what,
                      ascii ? Location{path, line_no, column, -1, {}}
                            : Location{path, -1, -1, 8 * at_offset, {}});
  };
  for (size_t k = 0; k < elements.size(); ++k) {
    const Element& e = elements[k];
    for (long long i = 0; i < e.count; ++i) {
      const auto which = [&] { return e.name + " " + std::to_string(i); };
      auto value_of = [&](Type type, const std::string& what) -> Status {
        const Got got = next(type);
        if (got == Got::kValue) return {};
        if (got == Got::kEnd)
          return make_error(
              ErrorKind::kTruncated,
              "the file ends inside " + which() + " of " + std::to_string(e.count),
              ascii ? Location{path, line_no, -1, -1, {}} : Location{path, -1, -1, 8 * offset, {}});
        return at(ErrorKind::kSyntax,
                  "expected a number for " + which() + " " + what + ", found '" + shown() + "'");
      };
      for (size_t q = 0; q < e.properties.size(); ++q) {
        const Property& prop = e.properties[q];
        const Checked& c = checked[k][q];
        if (Status st = value_of(c.count_type, prop.name); !st.ok()) return st;
        if (c.coordinate && !std::isfinite(value))
          return at(ErrorKind::kInvalid, "vertex " + std::to_string(i) + " coordinate " +
                                             prop.name + " '" + shown() + "' is not finite");
        if (!prop.list) continue;
        if (value < 0 || value != std::floor(value) || value > 1e6)
          return at(ErrorKind::kSyntax,
                    "expected a list length for " + which() + ", found '" + shown() + "'");
        const auto n = static_cast<long long>(value);
        for (long long j = 0; j < n; ++j) {
          if (Status st = value_of(c.type, prop.name); !st.ok()) return st;
          if (c.indices && (value < 0 || value != std::floor(value) ||
                            value >= static_cast<double>(vertex_count)))
            return at(ErrorKind::kOutOfRange,
                      "face " + std::to_string(i) + " uses vertex index " + shown() +
                          "; the file has " + std::to_string(vertex_count) +
                          " vertices (indices 0 to " + std::to_string(vertex_count - 1) + ")");
        }
      }
    }
  }
  if (f.bad()) return file_error(ErrorKind::kIo, path, "read error");
  return {};
}

// An STL file's vertex coordinates, before OpenMesh reads them: it takes "nan" and "inf"
// (and their binary floats) as they are, without a word. ASCII STL: each "vertex x y z"
// with its line and column. Binary STL (84 + 50 n bytes, as OpenMesh decides): each
// facet's vertices, with the facet index and byte offset.
Status check_stl(const std::string& path, uint64_t file_size) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return file_error(ErrorKind::kIo, path, "cannot be opened for reading");
  if (file_size >= 84) {
    char head[84];
    f.read(head, 84);
    uint32_t count = 0;
    std::memcpy(&count, head + 80, 4);  // little-endian, as the format (and this machine)
    if (f && 84 + 50 * static_cast<uint64_t>(count) == file_size) {
      char facet[50];
      for (uint32_t i = 0; i < count && f.read(facet, 50); ++i)
        for (int k = 3; k < 12; ++k) {  // after the normal: 3 vertices of 3 floats
          float x = 0;
          std::memcpy(&x, facet + 4 * k, 4);
          if (!std::isfinite(x)) {
            const int64_t byte = 84 + 50 * static_cast<int64_t>(i) + 4 * k;
            return make_error(ErrorKind::kInvalid,
                              "binary STL facet " + std::to_string(i) + " vertex " +
                                  std::to_string(k / 3 - 1) + " coordinate " + "xyz"[k % 3] +
                                  " is not finite (" + std::to_string(x) + ")",
                              Location{path, -1, -1, 8 * byte, {}});
          }
        }
      if (f.bad()) return file_error(ErrorKind::kIo, path, "read error");
      return {};
    }
    f.clear();
    f.seekg(0);
  }
  std::string line;
  for (int64_t line_no = 1; std::getline(f, line); ++line_no) {
    size_t i = 0;
    auto blank = [&](size_t k) {
      return k < line.size() && (line[k] == ' ' || line[k] == '\t' || line[k] == '\r');
    };
    while (blank(i)) ++i;
    if (line.compare(i, 6, "vertex") != 0 || !(i + 6 == line.size() || blank(i + 6))) continue;
    size_t k = i + 6;
    for (int c = 0; c < 3; ++c) {
      while (blank(k)) ++k;
      const size_t start = k;
      while (k < line.size() && !blank(k)) ++k;
      const std::string token = line.substr(start, k - start);
      auto at = [&](ErrorKind kind, const std::string& what) {
        return make_error(kind, what,
                          Location{path, line_no, static_cast<int64_t>(start) + 1, -1, {}});
      };
      const auto v = number_token(token);
      if (!v) return at(ErrorKind::kSyntax, "expected 3 numbers after 'vertex'");
      if (!std::isfinite(*v))
        return at(ErrorKind::kInvalid,
                  "vertex coordinate '" + token.substr(0, 24) + "' is not finite");
    }
  }
  if (f.bad()) return file_error(ErrorKind::kIo, path, "read error");
  return {};
}

// An OFF header, before OpenMesh reads it: OpenMesh 9.0's ASCII reader loops forever on a
// file that ends after its "OFF" line (found by fuzz_mesh_loader) and loops over whatever
// counts the file claims, so the header is checked first: "[ST][C][N][4][n]OFF" (binary
// OFF is left to OpenMesh), then, past comments and blank lines, "<vertices> <faces>
// [<edges>]" within the limits.
Status check_off(const std::string& path, const MeshReadOptions& options) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return file_error(ErrorKind::kIo, path, "cannot be opened for reading");
  std::string line;
  int64_t line_no = 0;
  auto at = [&](const std::string& what) {
    return make_error(ErrorKind::kSyntax, "OFF header: " + what,
                      Location{path, line_no, 1, -1, {}});
  };
  auto next = [&]() -> bool {  // the next line that is neither blank nor a comment
    while (std::getline(f, line)) {
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const size_t first = line.find_first_not_of(" \t");
      if (first != std::string::npos && line[first] != '#') return true;
      if (line_no > 4096) return false;
    }
    return false;
  };
  if (!next()) return at("the file ends before its header");
  std::istringstream words(line);
  std::string magic;
  words >> magic;
  const size_t off = magic.size() >= 3 ? magic.size() - 3 : std::string::npos;
  if (off == std::string::npos || magic.compare(off, 3, "OFF") != 0 ||
      magic.substr(0, off).find_first_not_of("STCN4n") != std::string::npos)
    return at("expected \"OFF\" (or COFF, NOFF, STOFF, 4OFF, ...) on the first line");
  std::string rest;
  if (words >> rest && rest == "BINARY") return {};
  // The counts may follow the keyword on its line.
  long long v = -1, fc = -1;
  if (!rest.empty()) {
    std::istringstream counts(line.substr(line.find(rest)));
    if (!(counts >> v >> fc)) return at("expected \"<vertices> <faces> <edges>\" after OFF");
  } else {
    if (!next()) return at("the file ends before the vertex and face counts");
    std::istringstream counts(line);
    if (!(counts >> v >> fc)) return at("expected \"<vertices> <faces> <edges>\"");
  }
  if (v < 0 || fc < 0) return at("negative vertex or face count");
  const auto limit = static_cast<unsigned long long>(options.max_vertices);
  if (static_cast<unsigned long long>(v) > limit ||
      static_cast<unsigned long long>(fc) > 4 * limit + 16)
    return make_error(ErrorKind::kLimitExceeded,
                      "OFF header: " + std::to_string(v) + " vertices and " + std::to_string(fc) +
                          " faces, more than the limit of " + std::to_string(options.max_vertices) +
                          " vertices",
                      Location{path, line_no, 1, -1, {}});
  // The body, line by line, as OpenMesh reads it: it trusts each face's vertex count (a
  // face of 999999999993 vertices loops for ever), so every vertex line holds three
  // numbers and every face line a count of 3 to 1024 followed by that many indices below
  // the vertex count.
  auto body_at = [&](const std::string& what) {
    return make_error(ErrorKind::kSyntax, "OFF: " + what, Location{path, line_no, 1, -1, {}});
  };
  for (long long i = 0; i < v; ++i) {
    if (!next())
      return body_at("the file ends after " + std::to_string(i) + " of " + std::to_string(v) +
                     " vertices");
    std::istringstream xyz(line);
    double x, y, z;
    if (!(xyz >> x >> y >> z)) return body_at("expected a vertex \"<x> <y> <z>\"");
  }
  for (long long i = 0; i < fc; ++i) {
    if (!next())
      return body_at("the file ends after " + std::to_string(i) + " of " + std::to_string(fc) +
                     " faces");
    std::istringstream face(line);
    long long n = 0;
    if (!(face >> n) || n < 3 || n > 1024)
      return body_at("expected a face \"<n> <index> ...\" with n from 3 to 1024");
    for (long long k = 0; k < n; ++k) {
      long long index = -1;
      if (!(face >> index) || index < 0 || index >= v)
        return body_at("face index " + std::to_string(k + 1) + " of " + std::to_string(n) +
                       " missing or not below the vertex count " + std::to_string(v));
    }
  }
  return {};
}

// Text formats read by Assimp start as their format says, so that Assimp never picks
// another importer by content (see check_glb).
Status check_text_start(const std::string& path, const std::string& ext) {
  if (ext == ".gltf" || ext == ".dae") {
    std::ifstream f(path, std::ios::binary);
    char c = 0;
    while (f.get(c) && (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\xef' ||
                        c == '\xbb' || c == '\xbf')) {
    }
    const char want = ext == ".gltf" ? '{' : '<';
    if (!f || c != want)
      return make_error(ErrorKind::kSyntax,
                        std::string(ext == ".gltf" ? "not a glTF file: expected a JSON object ('{')"
                                                   : "not a COLLADA file: expected XML ('<')"),
                        Location{path, 1, 1, -1, {}});
  }
  return {};
}

bool read_by_assimp(const std::string& ext) {
  return ext == ".gltf" || ext == ".glb" || ext == ".dae" || ext == ".zae" || ext == ".fbx" ||
         ext == ".3ds" || ext == ".x3d" || ext == ".blend";
}

}  // namespace

Result<std::vector<MeshData>> read_mesh_file(const std::string& path,
                                             const MeshReadOptions& options) {
  // A regular file: OpenMesh and Assimp open it by name, and the checks here read it first.
  auto size = regular_file_size(path, options.max_file_bytes, "mesh file");
  if (!size.ok()) return size.error();
  const uint64_t file_size = *size;
  if (!std::ifstream(path, std::ios::binary))
    return file_error(ErrorKind::kIo, path, "cannot be opened for reading");
  const std::string ext = lower_extension(path);
  if (ext == ".glb")
    if (Status s = check_glb(path, file_size); !s.ok()) return s.error();
  if (ext == ".obj")
    if (Status s = check_obj(path, options); !s.ok()) return s.error();
  if (Status s = check_text_start(path, ext); !s.ok()) return s.error();
  if (ext == ".ply") {
    if (Status s = check_ply(path); !s.ok()) return s.error();
    if (Status s = check_ply_body(path); !s.ok()) return s.error();
  }
  if (ext == ".stl")
    if (Status s = check_stl(path, file_size); !s.ok()) return s.error();
  if (ext == ".off")
    if (Status s = check_off(path, options); !s.ok()) return s.error();
  Result<std::vector<MeshData>> meshes = std::vector<MeshData>{};
  try {
    if (ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl") {
      meshes = read_with_openmesh(path, options);
    } else if (read_by_assimp(ext)) {
      meshes = read_with_assimp(path, options);
    } else {
      return file_error(
          ErrorKind::kUnsupported, path,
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
    if (!all_finite(m.positions))
      return file_error(ErrorKind::kInvalid, path, "a vertex coordinate is not finite");
    if (!all_finite(m.uvs)) m.uvs.clear();
    triangles += m.triangles.size() / 3;
  }
  if (triangles == 0)
    return file_error(ErrorKind::kInvalid, path, "the file holds no triangles (empty mesh)");
  return meshes;
}

Result<Texture> decode_png(std::span<const uint8_t> bytes, const std::string& name, int max_side) {
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0)
    return make_error(ErrorKind::kBadHeader, "not a PNG file", Location{name, -1, -1, 0, {}});
  std::string err;
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, png_error_fn, png_warning_fn);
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
  const auto side = static_cast<png_uint_32>(std::clamp(max_side, 1, 16384));
  png_set_user_limits(png, 16384, 16384);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  if (w > side || h > side) {
    png_destroy_read_struct(&png, &info, nullptr);
    return make_error(ErrorKind::kLimitExceeded,
                      "PNG is " + std::to_string(w) + "x" + std::to_string(h) +
                          ", expected sides of 1 to " + std::to_string(side),
                      Location{name, -1, -1, -1, {}});
  }
  const int color_type = png_get_color_type(png, info);
  png_set_expand(png);
  png_set_strip_16(png);
  if (color_type == PNG_COLOR_TYPE_GRAY || color_type == PNG_COLOR_TYPE_GRAY_ALPHA)
    png_set_gray_to_rgb(png);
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

Result<Texture> read_png_file(const std::string& path, uint64_t max_bytes) {
  auto bytes = read_regular_file(path, max_bytes, "texture");
  if (!bytes.ok()) return bytes.error();
  return decode_png({reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size()}, path);
}

Status check_manifold(std::span<const uint32_t> triangles, size_t vertex_count,
                      const std::string& what, const WarnFn& warn) {
  for (uint32_t i : triangles)
    if (i >= vertex_count)
      return make_error(
          ErrorKind::kOutOfRange,
          "a triangle uses vertex " + std::to_string(i) + " of " + std::to_string(vertex_count),
          Location{what, -1, -1, -1, {}});
  // The edges and their directions (Topology's, sorted by vertex pair): the first edge of
  // 3+ triangles is the error, the first edge crossed twice the same way the warning.
  const Topology topo = build_topology(triangles, vertex_count);
  bool warned = false;
  for (size_t e = 0; e < topo.edge_count(); ++e) {
    const uint32_t uses = topo.edge_uses[e], lo = topo.edges[2 * e], hi = topo.edges[2 * e + 1];
    if (uses > 2)
      return make_error(ErrorKind::kInvalid,
                        "the mesh is not manifold: edge " + std::to_string(lo) + "-" +
                            std::to_string(hi) + " is used by " + std::to_string(uses) +
                            " triangles",
                        Location{what, -1, -1, -1, {}});
    if (uses == 2 && !topo.is_wound_once(e) && !warned && warn) {
      warn(what + ": triangles around edge " + std::to_string(lo) + "-" + std::to_string(hi) +
           " are wound inconsistently (some faces point inward)");
      warned = true;
    }
  }
  return {};
}

std::vector<std::string> obj_named_files(const std::string& path, uint64_t max_bytes) {
  std::vector<std::string> files;
  if (!regular_file_size(path, max_bytes, "mesh file").ok()) return files;
  std::ifstream obj(path, std::ios::binary);
  std::string line;
  while (std::getline(obj, line)) {
    const auto [word, name] = keyword_and_rest(line);
    if (word != "mtllib" || name.empty()) continue;
    const std::string library = obj_material_library(path, name);
    files.push_back(library);
    if (!regular_file_size(library, max_bytes, "mesh file").ok()) continue;
    std::ifstream mtl(library, std::ios::binary);
    const fs::path folder = fs::path(library).parent_path();
    std::string entry;
    while (std::getline(mtl, entry)) {
      const auto [statement, rest] = keyword_and_rest(entry);
      if (rest.empty() ||
          !(statement.starts_with("map_") || statement == "bump" || statement == "disp" ||
            statement == "decal" || statement == "refl" || statement == "norm"))
        continue;
      // Options ("-s 1 1 1", "-bm 0.5") come before the file name: then it is the last word.
      std::string_view image = rest;
      if (image.front() == '-') image = image.substr(image.find_last_of(" \t") + 1);
      if (!image.empty() && image.front() != '-') files.push_back((folder / image).string());
    }
  }
  return files;
}

std::vector<std::string> gltf_named_files(const std::string& path, uint64_t max_bytes) {
  std::vector<std::string> files;
  const std::string ext = lower_extension(path);
  auto size = regular_file_size(path, max_bytes, "mesh file");
  if (!size.ok() || (ext != ".gltf" && ext != ".glb")) return files;
  if (ext == ".glb") {
    // gltf_json trusts the JSON chunk's length (the loader's check_glb runs first there).
    unsigned char h[20];
    std::ifstream f(path, std::ios::binary);
    if (!f.read(reinterpret_cast<char*>(h), sizeof h)) return files;
    const uint64_t length =
        uint64_t{h[12]} | uint64_t{h[13]} << 8 | uint64_t{h[14]} << 16 | uint64_t{h[15]} << 24;
    if (length > *size) return files;
  }
  const nlohmann::json doc = nlohmann::json::parse(gltf_json(path, ext), nullptr, false);
  if (!doc.is_object()) return files;
  const fs::path folder = fs::path(path).parent_path();
  const auto hex = [](char c) {
    return c >= '0' && c <= '9'   ? c - '0'
           : c >= 'a' && c <= 'f' ? c - 'a' + 10
           : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                  : -1;
  };
  for (const char* key : {"buffers", "images"}) {
    if (!doc.contains(key) || !doc[key].is_array()) continue;
    for (const nlohmann::json& entry : doc[key]) {
      if (!entry.is_object() || !entry.contains("uri") || !entry["uri"].is_string()) continue;
      const std::string uri = entry["uri"].get<std::string>();
      if (uri.empty() || uri.starts_with("data:")) continue;
      // A relative URI reference (glTF 2.0 §3.4): percent-escapes decoded.
      std::string name;
      for (size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
          name += static_cast<char>(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
          i += 2;
        } else {
          name += uri[i];
        }
      }
      files.push_back((folder / name).string());
    }
  }
  return files;
}

std::vector<std::string> assimp_named_files(const std::string& path, uint64_t max_bytes) {
  std::vector<std::string> files;
  const std::string ext = lower_extension(path);
  if (!read_by_assimp(ext) || ext == ".gltf" || ext == ".glb" ||
      !regular_file_size(path, max_bytes, "mesh file").ok() || !check_text_start(path, ext).ok())
    return files;
  Assimp::Importer importer;
  const aiScene* scene = nullptr;
  try {
    scene = importer.ReadFile(path, 0);  // no post-processing: only the materials
  } catch (const std::exception&) {
    return files;
  }
  if (!scene) return files;
  const fs::path folder = fs::path(path).parent_path();
  std::set<std::string> seen;
  for (unsigned m = 0; m < scene->mNumMaterials; ++m) {
    const aiMaterial& mat = *scene->mMaterials[m];
    for (int type = aiTextureType_NONE + 1; type <= aiTextureType_UNKNOWN; ++type) {
      const auto kind = static_cast<aiTextureType>(type);
      for (unsigned k = 0; k < mat.GetTextureCount(kind); ++k) {
        aiString name;
        if (mat.GetTexture(kind, k, &name) != AI_SUCCESS || name.length == 0) continue;
        if (name.data[0] == '*' || scene->GetEmbeddedTexture(name.C_Str())) continue;
        // As material_texture resolves it when the face loads.
        const std::string file = (folder / name.C_Str()).string();
        if (seen.insert(file).second) files.push_back(file);
      }
    }
  }
  return files;
}

}  // namespace m4face::face
