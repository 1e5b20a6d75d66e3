// m4face_headgen: builds the default head at build time.
//
//   m4face_headgen --source human.zae --table feature_points.json --out DIR
//
// Reads the MakeHuman base mesh (human.zae from Debian's assimp-testmodels, CC0) through
// Assimp, welds its vertices by position (file order), cuts out the head and neck above
// the collar (y > 1.42 m), keeps the two eyeballs (drops the corneas, which only map the
// texture's highlight), adds procedural eyebrows, lashes and a hair cap, colours the skin,
// lips and mouth interior, and writes DIR/face.json with binary PLY meshes and the eye
// texture. The teeth and the tongue are player/face's complete_face's (the head is written
// without them, loaded back and completed), so that the default head and every completed
// face share one generator. The feature points come from the project's hand-checked table
// (feature_points.json: vertex indices of the welded base mesh for the skin, of the
// parts for the rest). Exit code 0 on success, 1 with a message on any problem.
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

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <numeric>
#include <set>
#include <string>

#include "head_source.h"
#include "m4face/face/complete.h"
#include "m4face/face/face_loader.h"
#include "m4face/fapu/tables.h"

namespace m4face::headgen {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kCollarY = 1.42;  // metres; the cut leaves ~4.2k vertices of head and neck

struct Failure {
  std::string message;
};

struct OmTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3f;
  using Color = OpenMesh::Vec4f;
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<OmTraits>;

// Binary PLY with colours (and UVs when present), written to a temporary name and renamed.
void write_ply(const fs::path& path, const Mesh& m) {
  OmMesh om;
  om.request_vertex_colors();
  if (!m.uvs.empty()) om.request_vertex_texcoords2D();
  std::vector<OmMesh::VertexHandle> vh;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const Vec3 p = m.positions[i];
    vh.push_back(om.add_vertex(
        {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])}));
    const auto& c = m.colors[i];
    om.set_color(vh.back(), {c[0], c[1], c[2], c[3]});
    if (!m.uvs.empty()) om.set_texcoord2D(vh.back(), {m.uvs[i][0], m.uvs[i][1]});
  }
  for (const auto& t : m.triangles)
    if (!om.add_face(vh[t[0]], vh[t[1]], vh[t[2]]).is_valid())
      throw Failure{path.string() + ": a triangle could not be added (non-manifold)"};
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::Binary | OpenMesh::IO::Options::VertexColor |
                              OpenMesh::IO::Options::ColorAlpha;
  if (!m.uvs.empty()) opt += OpenMesh::IO::Options::VertexTexCoord;
  const fs::path tmp = path.string() + ".tmp.ply";
  if (!OpenMesh::IO::write_mesh(om, tmp.string(), opt))
    throw Failure{tmp.string() + ": cannot be written"};
  fs::rename(tmp, path);
}

void write_file(const fs::path& path, const void* data, size_t size) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!f) throw Failure{tmp.string() + ": cannot be written"};
  }
  fs::rename(tmp, path);
}

double smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Deterministic noise in [0, 1] for an integer.
double hash01(uint32_t i) {
  uint32_t h = i * 2654435761u + 0x9e3779b9u;
  h ^= h >> 15;
  h *= 2246822519u;
  h ^= h >> 13;
  h *= 3266489917u;
  h ^= h >> 16;
  return (h & 0xffffff) / 16777215.0;
}

// Smooth periodic noise over the angle: `bins` values around the circle, interpolated.
double angular_noise(double theta, int bins, uint32_t seed) {
  const double u = (theta / (2 * std::numbers::pi) + 1.0) * bins;
  const int i = static_cast<int>(std::floor(u));
  const double f = u - i, s = f * f * (3 - 2 * f);
  const auto at = [&](int k) {
    return hash01(seed * 7919u + static_cast<uint32_t>(((k % bins) + bins) % bins));
  };
  return at(i) + (at(i + 1) - at(i)) * s;
}

// Repaints the two irises of the MakeHuman eye texture (red-brown, which reads as red at
// video size): a grey-green iris with an amber collarette, radial fibres, a darker limbal
// ring and a black pupil, blended into the sclera at the rim. The pupils are found as the
// dark pixels on either side of the texture's diagonal (one eye's disc on each side).
void repaint_irises(std::vector<uint8_t>& rgba, uint32_t w, uint32_t h) {
  for (int side = 0; side < 2; ++side) {
    double sx = 0, sy = 0, n = 0, red = 0;
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x) {
        if ((x * h > y * w) != (side == 0)) continue;
        const uint8_t* p = &rgba[(static_cast<size_t>(y) * w + x) * 4];
        if (p[0] + p[1] + p[2] < 45) {
          sx += x, sy += y, n += 1;
        } else if (p[0] > 1.5 * p[1] && p[0] > p[2] + 30) {
          red += 1;  // the red-brown iris (and a few vein pixels)
        }
      }
    if (n < 20) throw Failure{"eye texture: no pupil found on side " + std::to_string(side)};
    const double cx = sx / n, cy = sy / n;
    // The iris: the red pixels and the pupil's, as a disc; the pupil a third of it across.
    const double ri = std::sqrt((n + red) / std::numbers::pi);
    const double rp = 0.33 * ri;
    if (ri < 8) throw Failure{"eye texture: no iris found on side " + std::to_string(side)};
    const uint32_t seed = 11u + static_cast<uint32_t>(side);
    const int x0 = std::max(0, static_cast<int>(cx - 1.2 * ri)),
              x1 = std::min(static_cast<int>(w) - 1, static_cast<int>(cx + 1.2 * ri));
    const int y0 = std::max(0, static_cast<int>(cy - 1.2 * ri)),
              y1 = std::min(static_cast<int>(h) - 1, static_cast<int>(cy + 1.2 * ri));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double dx = x + 0.5 - cx, dy = y + 0.5 - cy, r = std::hypot(dx, dy), rho = r / ri;
        if (rho > 1.08) continue;
        uint8_t* p = &rgba[(static_cast<size_t>(y) * w + static_cast<size_t>(x)) * 4];
        const double th = std::atan2(dy, dx);
        // Base colour: amber collarette around the pupil into grey-green.
        const double outer[3] = {0.30, 0.42, 0.40}, inner[3] = {0.55, 0.42, 0.20};
        const double t = smoothstep(0.36, 0.62, rho);
        // Radial fibres: fine streaks whose phase drifts with the radius, and patches.
        const double fibre =
            0.5 + 0.5 * std::sin(th * 96 + 3.0 * angular_noise(th, 24, seed) + 2.0 * rho);
        const double patch = angular_noise(th + 0.3 * rho, 40, seed + 5);
        const double bright = (0.72 + 0.28 * fibre) * (0.8 + 0.4 * patch) *
                              (0.85 + 0.3 * angular_noise(th, 160, seed + 9));
        double c[3];
        for (int k = 0; k < 3; ++k) c[k] = (inner[k] + (outer[k] - inner[k]) * t) * bright;
        // The limbal ring: darker toward the iris's rim.
        const double limb = 0.85 * smoothstep(0.74, 1.0, rho);
        const double ring[3] = {0.07, 0.08, 0.09};
        for (int k = 0; k < 3; ++k) c[k] += (ring[k] - c[k]) * limb;
        // The pupil, round and black with a one-pixel soft edge.
        const double pupil = std::clamp(rp - r + 0.5, 0.0, 1.0);
        for (int k = 0; k < 3; ++k) c[k] += (0.012 - c[k]) * pupil;
        // Into the sclera over the outer 8%.
        const double keep = smoothstep(1.0, 1.08, rho);
        for (int k = 0; k < 3; ++k) {
          const double v = std::clamp(c[k], 0.0, 1.0) * 255.0;
          p[k] = static_cast<uint8_t>(std::lround(v + (p[k] - v) * keep));
        }
      }
  }
}

// The eye texture at half size (512 x 512 is plenty for eyes ~30 pixels wide in a 640 x
// 480 frame, and decodes four times faster at load), box-filtered, as a PNG file.
void write_half_size_png(const std::vector<uint8_t>& png, const fs::path& path) {
  png_image in{};
  in.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&in, png.data(), png.size()))
    throw Failure{"eye texture: " + std::string(in.message)};
  in.format = PNG_FORMAT_RGBA;
  std::vector<uint8_t> full(PNG_IMAGE_SIZE(in));
  if (!png_image_finish_read(&in, nullptr, full.data(), 0, nullptr))
    throw Failure{"eye texture: " + std::string(in.message)};
  const uint32_t w = in.width / 2, h = in.height / 2;
  std::vector<uint8_t> half(static_cast<size_t>(w) * h * 4);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) {
        const auto at = [&](uint32_t xx, uint32_t yy) {
          return full[(static_cast<size_t>(yy) * in.width + xx) * 4 + c];
        };
        half[(static_cast<size_t>(y) * w + x) * 4 + c] =
            static_cast<uint8_t>((at(2 * x, 2 * y) + at(2 * x + 1, 2 * y) + at(2 * x, 2 * y + 1) +
                                  at(2 * x + 1, 2 * y + 1) + 2) /
                                 4);
      }
  repaint_irises(half, w, h);
  // Opaque: the MakeHuman texture's clear texels (its corneas' highlight disc, the corneas
  // being dropped) made the renderer draw the whole eyeball blended, without writing depth,
  // its hidden triangles over the iris (a grey streak across the pupil seen from the side).
  for (size_t i = 3; i < half.size(); i += 4) half[i] = 255;
  png_image out{};
  out.version = PNG_IMAGE_VERSION;
  out.width = w;
  out.height = h;
  out.format = PNG_FORMAT_RGBA;
  const fs::path tmp = path.string() + ".tmp.png";
  if (!png_image_write_to_file(&out, tmp.c_str(), 0, half.data(), 0, nullptr))
    throw Failure{tmp.string() + ": " + out.message};
  fs::rename(tmp, path);
}

// A procedural texture as a PNG file, written to a temporary name and renamed.
void write_rgba_png(const Image8& img, const fs::path& path) {
  png_image out{};
  out.version = PNG_IMAGE_VERSION;
  out.width = img.width;
  out.height = img.height;
  out.format = PNG_FORMAT_RGBA;
  const fs::path tmp = path.string() + ".tmp.png";
  if (!png_image_write_to_file(&out, tmp.c_str(), 0, img.rgba.data(), 0, nullptr))
    throw Failure{tmp.string() + ": " + out.message};
  fs::rename(tmp, path);
}

struct Source {
  Mesh body;                     // welded base mesh, all 13,380 vertices
  std::array<Mesh, 2> eyes;      // left (+x), right
  std::vector<uint8_t> eye_png;  // the embedded texture, as stored
};

Source read_source(const std::string& path) {
  if (!fs::exists(path))
    throw Failure{path +
                  " is missing. It is the MakeHuman head from Debian's assimp-testmodels: "
                  "apt-get install assimp-testmodels"};
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_PreTransformVertices);
  if (!scene) throw Failure{path + ": " + importer.GetErrorString()};
  Source s;
  const aiMesh* body = nullptr;
  const aiMesh* eyes = nullptr;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const std::string name = scene->mMeshes[i]->mName.C_Str();
    if (name == "human-baseMesh") body = scene->mMeshes[i];
    if (name == "human-highpolyeyesMesh") eyes = scene->mMeshes[i];
  }
  if (!body || !eyes)
    throw Failure{path + ": expected meshes human-baseMesh and human-highpolyeyesMesh"};

  // The body: weld by exact position, in order of first appearance.
  std::map<std::array<float, 3>, uint32_t> weld;
  std::vector<uint32_t> id(body->mNumVertices);
  for (unsigned v = 0; v < body->mNumVertices; ++v) {
    const aiVector3D& p = body->mVertices[v];
    auto [it, inserted] =
        weld.try_emplace({p.x, p.y, p.z}, static_cast<uint32_t>(s.body.positions.size()));
    if (inserted) s.body.add({p.x, p.y, p.z}, {1, 1, 1, 1});
    id[v] = it->second;
  }
  for (unsigned f = 0; f < body->mNumFaces; ++f) {
    const aiFace& face = body->mFaces[f];
    if (face.mNumIndices == 3)
      s.body.triangles.push_back(
          {id[face.mIndices[0]], id[face.mIndices[1]], id[face.mIndices[2]]});
  }

  // The eyes: connected components; the corneas map the small highlight disc at the
  // texture's lower right corner (u > 0.8, v < 0.2) and are dropped.
  std::vector<uint32_t> parent(eyes->mNumVertices);
  std::iota(parent.begin(), parent.end(), 0u);
  const std::function<uint32_t(uint32_t)> find = [&](uint32_t x) {
    return parent[x] == x ? x : parent[x] = find(parent[x]);
  };
  for (unsigned f = 0; f < eyes->mNumFaces; ++f) {
    const aiFace& face = eyes->mFaces[f];
    for (unsigned k = 1; k < face.mNumIndices; ++k)
      parent[find(face.mIndices[k])] = find(face.mIndices[0]);
  }
  std::map<uint32_t, std::pair<double, int>> comp_u;  // root -> (sum of u, count)
  std::map<uint32_t, double> comp_v;
  for (unsigned v = 0; v < eyes->mNumVertices; ++v) {
    auto& c = comp_u[find(v)];
    c.first += eyes->mTextureCoords[0][v].x;
    ++c.second;
    comp_v[find(v)] += eyes->mTextureCoords[0][v].y;
  }
  std::vector<int64_t> map(eyes->mNumVertices, -1);
  for (unsigned v = 0; v < eyes->mNumVertices; ++v) {
    const uint32_t r = find(v);
    const double u = comp_u[r].first / comp_u[r].second, vv = comp_v[r] / comp_u[r].second;
    if (u > 0.8 && vv < 0.2) continue;
    const aiVector3D& p = eyes->mVertices[v];
    Mesh& e = s.eyes[p.x > 0 ? 0 : 1];
    map[v] = e.add({p.x, p.y, p.z}, {1, 1, 1, 1});
    e.uvs.push_back({eyes->mTextureCoords[0][v].x, eyes->mTextureCoords[0][v].y});
  }
  for (unsigned f = 0; f < eyes->mNumFaces; ++f) {
    const aiFace& face = eyes->mFaces[f];
    if (face.mNumIndices != 3 || map[face.mIndices[0]] < 0) continue;
    Mesh& e = s.eyes[eyes->mVertices[face.mIndices[0]].x > 0 ? 0 : 1];
    e.triangles.push_back({static_cast<uint32_t>(map[face.mIndices[0]]),
                           static_cast<uint32_t>(map[face.mIndices[1]]),
                           static_cast<uint32_t>(map[face.mIndices[2]])});
  }
  if (s.eyes[0].triangles.empty() || s.eyes[1].triangles.empty())
    throw Failure{path + ": the eyeballs were not found"};

  aiString tex;
  if (eyes->mMaterialIndex < scene->mNumMaterials) {
    const aiMaterial* mat = scene->mMaterials[eyes->mMaterialIndex];
    if (mat->GetTexture(aiTextureType_DIFFUSE, 0, &tex) == AI_SUCCESS) {
      const aiTexture* t = scene->GetEmbeddedTexture(tex.C_Str());
      if (t && t->mHeight == 0) {
        const auto* b = reinterpret_cast<const uint8_t*>(t->pcData);
        s.eye_png.assign(b, b + t->mWidth);
      }
    }
  }
  if (s.eye_png.size() < 8 || std::memcmp(s.eye_png.data(), "\x89PNG", 4) != 0)
    throw Failure{path + ": the eye texture (embedded PNG) was not found"};
  return s;
}

// The head: body vertices above the collar and the triangles among them; old_to_new maps
// welded body indices to head indices (-1 when cut away).
// The cut is a plane, with the triangles across it clipped, so the neck ends cleanly.
Mesh cut_head(const Mesh& body, std::vector<int64_t>& old_to_new) {
  std::vector<double> field(body.positions.size());
  for (size_t v = 0; v < body.positions.size(); ++v) field[v] = body.positions[v][1] - kCollarY;
  return clip(body, field, &old_to_new);
}

struct TableEntry {
  std::string part;
  int64_t vertex = -1;
  std::optional<Vec3> position;
};

std::map<std::string, TableEntry> read_table(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Failure{path + ": cannot be read"};
  json j;
  try {
    j = json::parse(f);
  } catch (const std::exception& e) {
    throw Failure{path + ": " + e.what()};
  }
  std::map<std::string, TableEntry> out;
  if (!j.contains("points") || !j["points"].is_object())
    throw Failure{path + ": no \"points\" object"};
  for (auto it = j["points"].begin(); it != j["points"].end(); ++it) {
    if (!fapu::feature_point_index(it.key()))
      throw Failure{path + ": " + it.key() + " is not a feature point"};
    const json& e = it.value();
    TableEntry t;
    if (e.contains("position")) {
      const auto& p = e["position"];
      t.position = Vec3{p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>()};
    } else {
      t.part = e.at("part").get<std::string>();
      t.vertex = e.at("vertex").get<int64_t>();
    }
    out[it.key()] = t;
  }
  for (const auto& fp : fapu::feature_points())
    if (!out.count(std::string(fp.name)))
      throw Failure{path + ": feature point " + std::string(fp.name) + " is missing"};
  return out;
}

int run(int argc, char** argv) {
  std::string source, table_path, out_dir;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--source")
      source = argv[i + 1];
    else if (a == "--table")
      table_path = argv[i + 1];
    else if (a == "--out")
      out_dir = argv[i + 1];
  }
  if (source.empty() || table_path.empty() || out_dir.empty()) {
    std::cerr << "usage: m4face_headgen --source human.zae --table feature_points.json --out DIR\n";
    return 2;
  }
  Source src = read_source(source);
  std::vector<int64_t> old_to_new;
  Mesh skin = cut_head(src.body, old_to_new);
  const auto table = read_table(table_path);

  // Skin feature points first (the procedural parts are fitted to them).
  const auto skin_point = [&](const std::string& name) -> uint32_t {
    const TableEntry& t = table.at(name);
    if (t.part != "skin") throw Failure{table_path + ": " + name + " must be on the skin"};
    if (t.vertex < 0 || static_cast<size_t>(t.vertex) >= old_to_new.size() ||
        old_to_new[t.vertex] < 0)
      throw Failure{table_path + ": " + name + ": body vertex " + std::to_string(t.vertex) +
                    " is not in the head"};
    return static_cast<uint32_t>(old_to_new[static_cast<size_t>(t.vertex)]);
  };
  const auto P = [&](const char* name) { return skin.positions[skin_point(name)]; };
  Anchors a;
  a.lip_upper_inner = P("2.2");
  a.lip_lower_inner = P("2.3");
  a.lip_corner_left = P("2.4");
  a.lip_corner_right = P("2.5");
  a.brow_left = {P("4.1"), P("4.3"), P("4.5")};
  a.brow_right = {P("4.2"), P("4.4"), P("4.6")};
  a.hairline_mid = P("11.1");
  a.hairline_left = P("11.3");
  a.hairline_right = P("11.2");
  a.ear_top_left = P("10.1");
  a.ear_top_right = P("10.2");
  a.skull_back = P("11.6");

  const auto lip_contours = [&] {
    LipContours c;
    c.upper_outer = {P("8.4"), P("8.6"), P("8.9"), P("8.1"), P("8.10"), P("8.5"), P("8.3")};
    c.upper_inner = {P("2.5"), P("2.7"), P("2.2"), P("2.6"), P("2.4")};
    c.lower_inner = {P("2.5"), P("2.9"), P("2.3"), P("2.8"), P("2.4")};
    c.lower_outer = {P("8.4"), P("8.8"), P("8.2"), P("8.7"), P("8.3")};
    for (auto* l : {&c.upper_outer, &c.upper_inner, &c.lower_inner, &c.lower_outer})
      std::sort(l->begin(), l->end(), [](Vec3 p, Vec3 q) { return p[0] < q[0]; });
    return c;
  };
  slim_lower_lip(skin, lip_contours());
  const LipContours lips = lip_contours();  // 8.2, 8.7 and 8.8 moved with the lip
  // The mouth interior seed: the skin vertex deepest behind the lips on the midline.
  uint32_t mouth_seed = 0;
  double deepest = 1e9;
  for (uint32_t v = 0; v < skin.positions.size(); ++v) {
    const Vec3 p = skin.positions[v];
    if (std::abs(p[0]) < 1e-4 && std::abs(p[1] - a.lip_upper_inner[1]) < 0.02 && p[2] > 0.02 &&
        p[2] < deepest) {
      deepest = p[2];
      mouth_seed = v;
    }
  }
  color_skin(skin, lips, mouth_seed, {0, a.lip_upper_inner[1] + 0.06, 0.03}, {P("5.1"), P("5.2")});

  const Mesh brows = make_eyebrows(a, skin);
  const Vec3 eye_centre_left = iris_under_cornea(src.eyes[0]);
  const Vec3 eye_centre_right = iris_under_cornea(src.eyes[1]);
  const Mesh lashes =
      make_eyelashes(skin, {Lid{P("3.11"), P("3.7"), P("3.1"), eye_centre_left, &src.eyes[0]},
                            Lid{P("3.8"), P("3.12"), P("3.2"), eye_centre_right, &src.eyes[1]}});
  const Hair hair = make_hair(a, skin, P("11.4"));

  struct OutPart {
    const char* name;
    const char* kind;
    const Mesh* mesh;
    const char* texture;  // nullptr for none
  };
  fs::create_directories(out_dir);
  const auto describe = [&](const std::vector<OutPart>& list) {
    json desc;
    desc["version"] = 1;
    desc["name"] = "default head (MakeHuman base mesh, CC0)";
    desc["unit_mm"] = 1000;
    desc["up"] = "+y";
    desc["forward"] = "+z";
    json jparts = json::array();
    for (const OutPart& p : list) {
      const std::string file = std::string(p.name) + ".ply";
      json jp{{"name", p.name}, {"kind", p.kind}, {"mesh", file}};
      if (p.texture) jp["texture"] = p.texture;
      jparts.push_back(jp);
    }
    desc["parts"] = jparts;
    return desc;
  };
  // The teeth and the tongue are the ones every face lacking them gets (player/face's
  // complete_face, one generator for both): the head without them is written first and
  // loaded back, completed, and the parts it gained are written next to the others.
  std::vector<OutPart> base = {
      {"skin", "skin", &skin, nullptr},
      {"eye_left", "eye_left", &src.eyes[0], "eye.png"},
      {"eye_right", "eye_right", &src.eyes[1], "eye.png"},
      {"eyebrows", "other", &brows, "brow.png"},
      {"eyelashes", "other", &lashes, "lash.png"},
      {"hair", "other", &hair.mesh, "hair.png"},
      {"hair_fringe", "other", &hair.fringe, "hair_fringe.png"},
  };
  for (const OutPart& p : base)
    write_ply(fs::path(out_dir) / (std::string(p.name) + ".ply"), *p.mesh);
  write_half_size_png(src.eye_png, fs::path(out_dir) / "eye.png");
  write_rgba_png(make_brow_texture(), fs::path(out_dir) / "brow.png");
  write_rgba_png(make_lash_texture(), fs::path(out_dir) / "lash.png");
  write_rgba_png(make_hair_texture(), fs::path(out_dir) / "hair.png");
  write_rgba_png(make_fringe_texture(), fs::path(out_dir) / "hair_fringe.png");

  static const char* const kCompletedPoints[] = {"9.8", "9.10", "9.11", "9.9",
                                                 "6.1", "6.2",  "6.3",  "6.4"};
  const auto skin_fps = [&] {
    json fps = json::object();
    for (const auto& [name, t] : table) {
      if (t.position)
        fps[name] = {{"position", {(*t.position)[0], (*t.position)[1], (*t.position)[2]}}};
      else if (t.part == "skin")
        fps[name] = {{"part", "skin"}, {"vertex", skin_point(name)}};
      else if (t.part != "teeth_upper" && t.part != "teeth_lower" && t.part != "tongue")
        fps[name] = {{"part", t.part}, {"vertex", t.vertex}};
    }
    return fps;
  };
  Mesh teeth_upper, teeth_lower, tongue;
  std::map<std::string, std::pair<std::string, uint32_t>> constructed;
  {
    json incomplete = describe(base);
    incomplete["feature_points"] = skin_fps();
    const fs::path tmp = fs::path(out_dir) / "headgen_without_mouth_parts.json";
    const std::string text = incomplete.dump(1) + "\n";
    write_file(tmp, text.data(), text.size());
    face::LoadOptions lo;
    lo.warn = [](const std::string& w) { std::cerr << "m4face_headgen: " << w << "\n"; };
    auto f = face::load_face(tmp.string(), lo);
    fs::remove(tmp);
    if (!f.ok()) throw Failure{"the head without teeth: " + f.error().to_string()};
    face::CompleteOptions co;
    co.eyes = false;
    co.mouth = false;  // the skin has its own mouth interior (coloured by color_skin)
    co.warn = lo.warn;
    auto added = face::complete_face(*f, co);
    if (!added.ok()) throw Failure{"completing the head: " + added.error().to_string()};
    const auto take = [&](face::PartKind kind, Mesh& out) -> const face::Part& {
      const int i = f->find_part(kind);
      if (i < 0)
        throw Failure{"completing the head added no " + std::string(face::part_kind_name(kind))};
      const face::Part& p = f->parts[static_cast<size_t>(i)];
      for (uint32_t v = p.first_vertex; v < p.first_vertex + p.vertex_count; ++v) {
        out.add(
            {f->positions[3 * v], f->positions[3 * v + 1], f->positions[3 * v + 2]},
            {f->colors[4 * v], f->colors[4 * v + 1], f->colors[4 * v + 2], f->colors[4 * v + 3]});
      }
      for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t)
        out.triangles.push_back({f->triangles[3 * t] - p.first_vertex,
                                 f->triangles[3 * t + 1] - p.first_vertex,
                                 f->triangles[3 * t + 2] - p.first_vertex});
      return p;
    };
    const face::Part& pu = take(face::PartKind::kTeethUpper, teeth_upper);
    const face::Part& pl = take(face::PartKind::kTeethLower, teeth_lower);
    const face::Part& pt = take(face::PartKind::kTongue, tongue);
    for (const char* n : kCompletedPoints) {
      const face::FeaturePoint* fp = f->feature_point(n);
      const face::Part& p = n[0] == '6'                                             ? pt
                            : (std::string(n) == "9.8" || std::string(n) == "9.10") ? pu
                                                                                    : pl;
      if (!fp->present || fp->vertex < static_cast<int32_t>(p.first_vertex) ||
          fp->vertex >= static_cast<int32_t>(p.first_vertex + p.vertex_count))
        throw Failure{std::string("completing the head: feature point ") + n + " is not on " +
                      p.name};
      constructed[n] = {p.name, static_cast<uint32_t>(fp->vertex) - p.first_vertex};
    }
  }
  // The parts of the head: the ones written first, with the completed ones after the eyes.
  std::vector<OutPart> parts = base;
  parts.insert(parts.begin() + 3, {{"teeth_upper", "teeth_upper", &teeth_upper, nullptr},
                                   {"teeth_lower", "teeth_lower", &teeth_lower, nullptr},
                                   {"tongue", "tongue", &tongue, nullptr}});
  for (const char* n : {"teeth_upper", "teeth_lower", "tongue"})
    for (const OutPart& p : parts)
      if (std::string(p.name) == n)
        write_ply(fs::path(out_dir) / (std::string(n) + ".ply"), *p.mesh);
  constructed["11.5"] = {"hair", hair.top};
  json desc = describe(parts);

  json fps = json::object();
  for (const auto& [name, t] : table) {
    if (t.position) {
      fps[name] = {{"position", {(*t.position)[0], (*t.position)[1], (*t.position)[2]}}};
      continue;
    }
    if (t.part == "skin") {
      fps[name] = {{"part", "skin"}, {"vertex", skin_point(name)}};
      continue;
    }
    if (auto c = constructed.find(name); c != constructed.end()) {
      if (t.part != c->second.first || t.vertex != c->second.second)
        throw Failure{table_path + ": " + name + " must be " + c->second.first + " vertex " +
                      std::to_string(c->second.second) + " (built by headgen)"};
    }
    const Mesh* m = nullptr;
    for (const OutPart& p : parts)
      if (t.part == p.name) m = p.mesh;
    if (!m || t.vertex < 0 || static_cast<size_t>(t.vertex) >= m->positions.size())
      throw Failure{table_path + ": " + name + ": no vertex " + std::to_string(t.vertex) +
                    " in part " + t.part};
    fps[name] = {{"part", t.part}, {"vertex", t.vertex}};
  }
  desc["feature_points"] = fps;
  const std::string text = desc.dump(1) + "\n";
  write_file(fs::path(out_dir) / "face.json", text.data(), text.size());
  return 0;
}

}  // namespace
}  // namespace m4face::headgen

int main(int argc, char** argv) {
  try {
    return m4face::headgen::run(argc, argv);
  } catch (const m4face::headgen::Failure& f) {
    std::cerr << "m4face_headgen: " << f.message << "\n";
  } catch (const std::exception& e) {
    std::cerr << "m4face_headgen: " << e.what() << "\n";
  }
  return 1;
}
