// Faces for the face-check tests, written as files a user could give `--face`: one OBJ
// per part and a face JSON, generated from the procedural head with changes (parts left
// out, skin split into several meshes, subdivided, decimated, or broken on purpose).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "m4face/face/face_model.h"
#include "m4face/face/procedural_head.h"
#include "m4face/fapu/tables.h"

namespace m4face::conformance::testing {

struct WriteOptions {
  bool skin_only = false;  // leave out every part that is not skin
  int skin_meshes = 1;     // split the skin into this many meshes (by height)
  double unit_scale = 1;   // unit_mm written = the face's x this
  bool mirror_x = false;   // the mesh mirrored (x -> -x), not declared as such
  std::vector<std::pair<std::string, std::string>> swap;  // feature points swapped
  std::map<std::string, std::array<double, 3>> offset;    // point moved (model units)
  std::string regions;                                    // raw JSON of "regions", empty for none
};

// A mesh: the face's parts as separate vertex/triangle lists.
struct PartMesh {
  std::string name;
  face::PartKind kind;
  std::vector<std::array<double, 3>> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<uint32_t> global;  // face vertex of each part vertex
};

inline const char* kind_name(face::PartKind k) {
  switch (k) {
    case face::PartKind::kSkin:
      return "skin";
    case face::PartKind::kEyeLeft:
      return "eye_left";
    case face::PartKind::kEyeRight:
      return "eye_right";
    case face::PartKind::kTeethUpper:
      return "teeth_upper";
    case face::PartKind::kTeethLower:
      return "teeth_lower";
    case face::PartKind::kTongue:
      return "tongue";
    case face::PartKind::kOther:
      return "other";
  }
  return "other";
}

inline std::vector<PartMesh> split_parts(const face::FaceModel& f, const WriteOptions& o) {
  std::vector<PartMesh> out;
  for (const face::Part& p : f.parts) {
    if (o.skin_only && p.kind != face::PartKind::kSkin) continue;
    const int pieces = p.kind == face::PartKind::kSkin ? std::max(1, o.skin_meshes) : 1;
    // Split by the height of the triangle's centre, at equal-count quantiles.
    std::vector<double> ys;
    for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
      double y = 0;
      for (int k = 0; k < 3; ++k) y += f.positions[f.triangles[t * 3 + k] * 3 + 1];
      ys.push_back(y / 3);
    }
    std::vector<double> sorted = ys;
    std::sort(sorted.begin(), sorted.end());
    for (int piece = 0; piece < pieces; ++piece) {
      const double lo = piece == 0 ? -1e300 : sorted[sorted.size() * piece / pieces];
      const double hi = piece + 1 == pieces ? 1e300 : sorted[sorted.size() * (piece + 1) / pieces];
      PartMesh m;
      m.name = pieces == 1 ? p.name : p.name + "_" + std::to_string(piece);
      m.kind = p.kind;
      std::map<uint32_t, uint32_t> local;
      for (uint32_t t = 0; t < p.triangle_count; ++t) {
        if (ys[t] < lo || ys[t] >= hi) continue;
        std::array<uint32_t, 3> tri{};
        for (int k = 0; k < 3; ++k) {
          const uint32_t g = f.triangles[(p.first_triangle + t) * 3 + k];
          auto [it, added] = local.emplace(g, static_cast<uint32_t>(m.vertices.size()));
          if (added) {
            m.vertices.push_back(
                {f.positions[g * 3], f.positions[g * 3 + 1], f.positions[g * 3 + 2]});
            m.global.push_back(g);
          }
          tri[k] = it->second;
        }
        m.triangles.push_back(tri);
      }
      out.push_back(std::move(m));
    }
  }
  return out;
}

// Writes the face into `dir` (created) and returns the face JSON's path.
inline std::string write_face(const face::FaceModel& f, const std::string& dir,
                              const WriteOptions& o = {}) {
  std::filesystem::create_directories(dir);
  std::vector<PartMesh> parts = split_parts(f, o);
  for (const PartMesh& m : parts) {
    std::ofstream obj(dir + "/" + m.name + ".obj");
    obj.precision(9);
    for (const auto& v : m.vertices)
      obj << "v " << (o.mirror_x ? -v[0] : v[0]) << " " << v[1] << " " << v[2] << "\n";
    for (const auto& t : m.triangles)
      obj << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  }
  // Feature point name -> where it is taken from.
  std::map<std::string, std::string> name_of;
  for (const auto& info : fapu::feature_points())
    name_of[std::string(info.name)] = std::string(info.name);
  for (const auto& [a, b] : o.swap) name_of[a] = b, name_of[b] = a;
  std::ofstream json(dir + "/face.json");
  json.precision(9);
  json << "{\"version\": 1, \"name\": \"test face\", \"unit_mm\": " << f.unit_mm * o.unit_scale
       << ", \"parts\": [";
  for (size_t i = 0; i < parts.size(); ++i)
    json << (i ? ", " : "") << "{\"name\": \"" << parts[i].name << "\", \"kind\": \""
         << kind_name(parts[i].kind) << "\", \"mesh\": \"" << parts[i].name << ".obj\"}";
  json << "], \"feature_points\": {";
  bool first = true;
  for (size_t i = 0; i < fapu::feature_points().size(); ++i) {
    const std::string name(fapu::feature_points()[i].name);
    const auto src = *fapu::feature_point_index(name_of[name]);
    const face::FeaturePoint& p = f.feature_points[static_cast<size_t>(src)];
    if (!p.present) continue;
    json << (first ? "" : ", ") << "\"" << name << "\": ";
    first = false;
    std::array<double, 3> pos{p.position.x, p.position.y, p.position.z};
    auto off = o.offset.find(name);
    if (off != o.offset.end())
      for (int k = 0; k < 3; ++k) pos[k] += off->second[k];
    if (o.mirror_x) pos[0] = -pos[0];
    // On a vertex of a part that was written: that part and vertex (or the position,
    // snapped, when the point is moved); otherwise a position only.
    std::string where;
    if (p.vertex >= 0) {
      for (const PartMesh& m : parts) {
        auto it = std::find(m.global.begin(), m.global.end(), static_cast<uint32_t>(p.vertex));
        if (it == m.global.end()) continue;
        if (off == o.offset.end())
          where = "{\"part\": \"" + m.name +
                  "\", \"vertex\": " + std::to_string(it - m.global.begin()) + "}";
        else
          where = "{\"part\": \"" + m.name + "\", \"position\": [" + std::to_string(pos[0]) + ", " +
                  std::to_string(pos[1]) + ", " + std::to_string(pos[2]) + "]}";
        break;
      }
    }
    if (where.empty())
      where = "{\"position\": [" + std::to_string(pos[0]) + ", " + std::to_string(pos[1]) + ", " +
              std::to_string(pos[2]) + "]}";
    json << where;
  }
  json << "}";
  if (!o.regions.empty()) json << ", \"regions\": " << o.regions;
  json << "}\n";
  return dir + "/face.json";
}

// The procedural head with its skin subdivided `levels` times (each triangle into four,
// new vertices at the edge midpoints, so the surface is the same); other parts as they are.
inline face::FaceModel subdivided_head(int levels) {
  face::FaceModel f = face::make_procedural_head();
  for (int level = 0; level < levels; ++level) {
    const int skin = f.find_part(face::PartKind::kSkin);
    face::Part& sp = f.parts[static_cast<size_t>(skin)];
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    std::vector<float> extra;
    uint32_t next = static_cast<uint32_t>(f.vertex_count());
    std::vector<uint32_t> tris;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      for (int k = 0; k < 3; ++k)
        extra.push_back(0.5f * (f.positions[a * 3 + k] + f.positions[b * 3 + k]));
      mid[key] = next;
      return next++;
    };
    for (uint32_t t = sp.first_triangle; t < sp.first_triangle + sp.triangle_count; ++t) {
      const uint32_t a = f.triangles[t * 3], b = f.triangles[t * 3 + 1], c = f.triangles[t * 3 + 2];
      const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      for (uint32_t v : {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca}) tris.push_back(v);
    }
    // Rebuild as one skin part holding the old skin vertices plus the new ones: the skin
    // is part 0 of the procedural head, so its new vertices go right after its old ones.
    const uint32_t old_end = sp.first_vertex + sp.vertex_count;
    const uint32_t added = static_cast<uint32_t>(extra.size() / 3);
    auto remap = [&](uint32_t v) {
      if (v < old_end) return v;
      if (v >= f.vertex_count()) return old_end + (v - static_cast<uint32_t>(f.vertex_count()));
      return v + added;
    };
    std::vector<float> pos(f.positions.begin(), f.positions.begin() + old_end * 3);
    pos.insert(pos.end(), extra.begin(), extra.end());
    pos.insert(pos.end(), f.positions.begin() + old_end * 3, f.positions.end());
    std::vector<uint32_t> all;
    for (uint32_t v : tris) all.push_back(remap(v));
    const uint32_t skin_tris = static_cast<uint32_t>(tris.size() / 3);
    for (size_t t = (sp.first_triangle + sp.triangle_count) * 3; t < f.triangles.size(); ++t)
      all.push_back(remap(f.triangles[t]));
    std::vector<uint32_t> head(f.triangles.begin(), f.triangles.begin() + sp.first_triangle * 3);
    for (uint32_t& v : head) v = remap(v);
    head.insert(head.end(), all.begin(), all.end());
    const int32_t delta_t =
        static_cast<int32_t>(skin_tris) - static_cast<int32_t>(sp.triangle_count);
    for (face::Part& p : f.parts) {
      if (&p == &sp) continue;
      if (p.first_vertex >= old_end) p.first_vertex += added;
      if (p.first_triangle > sp.first_triangle)
        p.first_triangle = static_cast<uint32_t>(static_cast<int32_t>(p.first_triangle) + delta_t);
    }
    sp.vertex_count += added;
    sp.triangle_count = skin_tris;
    for (face::FeaturePoint& p : f.feature_points)
      if (p.vertex >= 0) p.vertex = static_cast<int32_t>(remap(static_cast<uint32_t>(p.vertex)));
    f.positions = std::move(pos);
    f.triangles = std::move(head);
  }
  return f;
}

// The dev tools' `--faps A-B` (or one FAP, `--faps A`): true and the range when 3 <= A <= B <= 68.
inline bool parse_fap_range(const std::string& text, int& first, int& last) {
  char* end = nullptr;
  const long a = std::strtol(text.c_str(), &end, 10);
  long b = a;
  if (end == text.c_str()) return false;
  if (*end == '-') {
    const char* second = end + 1;
    b = std::strtol(second, &end, 10);
    if (end == second) return false;
  }
  if (*end != '\0' || a < 3 || b > 68 || a > b) return false;
  first = static_cast<int>(a);
  last = static_cast<int>(b);
  return true;
}

}  // namespace m4face::conformance::testing
