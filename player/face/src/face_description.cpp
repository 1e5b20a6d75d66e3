// The face description file: JSON parsing (nlohmann-json) with item-precise errors, and
// the assembly of the parts' meshes into a validated FaceModel.
#include "m4face/face/face_description.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "m4face/base/json_error.h"
#include "m4face/face/geometry.h"
#include "m4face/face/vec3.h"

namespace m4face::face {
namespace {

using nlohmann::json;

Error item_error(ErrorKind kind, const std::string& file, const std::string& item,
                 std::string message) {
  return make_error(kind, std::move(message), Location{file, -1, -1, -1, item});
}

// 1-based line and column of a byte offset.
Location text_location(std::string_view text, size_t byte, const std::string& file) {
  byte = std::min(byte, text.size());
  int64_t line = 1, col = 1;
  for (size_t i = 0; i < byte; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return Location{file, line, col, -1, {}};
}

// The nesting depth of JSON text, ignoring strings: deep nesting is refused before parsing.
size_t nesting_depth(std::string_view text, size_t limit, size_t* where) {
  size_t depth = 0, max_depth = 0;
  bool in_string = false, escaped = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"')
      in_string = true;
    else if (c == '[' || c == '{') {
      max_depth = std::max(max_depth, ++depth);
      if (max_depth > limit) {
        *where = i;
        return max_depth;
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return max_depth;
}

std::optional<Axis> parse_axis(const std::string& s) {
  static const std::pair<const char*, Axis> kAxes[] = {{"+x", Axis::kPosX}, {"-x", Axis::kNegX},
                                                       {"+y", Axis::kPosY}, {"-y", Axis::kNegY},
                                                       {"+z", Axis::kPosZ}, {"-z", Axis::kNegZ}};
  for (const auto& [n, a] : kAxes)
    if (s == n) return a;
  return std::nullopt;
}

std::optional<PartKind> parse_kind(const std::string& s) {
  for (PartKind k :
       {PartKind::kSkin, PartKind::kEyeLeft, PartKind::kEyeRight, PartKind::kTeethUpper,
        PartKind::kTeethLower, PartKind::kTongue, PartKind::kOther})
    if (part_kind_name(k) == s) return k;
  return std::nullopt;
}

Vec3 axis_vector(Axis a) {
  switch (a) {
    case Axis::kPosX:
      return {1, 0, 0};
    case Axis::kNegX:
      return {-1, 0, 0};
    case Axis::kPosY:
      return {0, 1, 0};
    case Axis::kNegY:
      return {0, -1, 0};
    case Axis::kPosZ:
      return {0, 0, 1};
    case Axis::kNegZ:
      return {0, 0, -1};
  }
  return {0, 0, 0};
}

// Reads the members of one JSON object with type checks; every error names the item.
class Reader {
 public:
  Reader(const std::string& file, const DescriptionLimits& limits) : file_(file), limits_(limits) {}

  Result<FaceDescription> read(const json& root) {
    FaceDescription d;
    if (!root.is_object()) return err("", "the face description must be a JSON object");
    static const std::set<std::string> kKeys = {
        "version", "name",  "unit_mm",        "up",      "forward",
        "left",    "parts", "feature_points", "regions", "control_points"};
    if (auto e = unknown_keys(root, "", kKeys)) return *e;
    const json* version = root.contains("version") ? &root["version"] : nullptr;
    if (!version) return err("version", "\"version\" is missing (this program reads version 1)");
    if (!version->is_number_integer() || version->get<int64_t>() != 1)
      return make_error(ErrorKind::kUnsupported,
                        "version " + version->dump() + " is not supported (expected 1)",
                        Location{file_, -1, -1, -1, "version"});
    if (root.contains("name")) {
      if (!root["name"].is_string()) return err("name", "must be a string");
      d.name = root["name"].get<std::string>();
    }
    if (!root.contains("unit_mm"))
      return err("unit_mm",
                 "\"unit_mm\" is missing: declare the millimetres per model unit (1 for a mesh in "
                 "millimetres, 1000 for metres)",
                 ErrorKind::kMissing);
    if (!root["unit_mm"].is_number() || !(root["unit_mm"].get<double>() > 0) ||
        !std::isfinite(root["unit_mm"].get<double>()))
      return err("unit_mm", "must be a positive number (millimetres per model unit)");
    d.unit_mm = root["unit_mm"].get<double>();
    for (const char* key : {"up", "forward", "left"}) {
      if (!root.contains(key)) continue;
      std::optional<Axis> a;
      if (root[key].is_string()) a = parse_axis(root[key].get<std::string>());
      if (!a)
        return err(key,
                   std::string("must be one of \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\""));
      if (std::string_view(key) == "up")
        d.up = *a;
      else if (std::string_view(key) == "forward")
        d.forward = *a;
      else
        d.left = *a;
    }
    const Vec3 u = axis_vector(d.up), f = axis_vector(d.forward);
    if (dot(u, f) != 0) return err("forward", "\"up\" and \"forward\" must be different axes");
    if (d.left) {
      const Vec3 l = axis_vector(*d.left);
      if (dot(l, u) != 0 || dot(l, f) != 0)
        return err("left", "\"left\" must be perpendicular to \"up\" and \"forward\"");
    }
    if (auto e = read_parts(root, d)) return *e;
    if (root.contains("feature_points"))
      if (auto e = read_feature_points(root["feature_points"], d)) return *e;
    if (root.contains("regions"))
      if (auto e = read_regions(root["regions"], d)) return *e;
    if (root.contains("control_points")) d.control_points = root["control_points"].dump();
    return d;
  }

 private:
  Error err(const std::string& item, std::string message,
            ErrorKind kind = ErrorKind::kSyntax) const {
    return item_error(kind, file_, item, std::move(message));
  }

  std::optional<Error> unknown_keys(const json& obj, const std::string& where,
                                    const std::set<std::string>& keys) {
    for (auto it = obj.begin(); it != obj.end(); ++it)
      if (!keys.count(it.key()))
        return err(where.empty() ? it.key() : where + "." + it.key(),
                   "unknown key \"" + it.key() + "\"");
    return std::nullopt;
  }

  int part_index(const FaceDescription& d, const std::string& name) const {
    for (size_t i = 0; i < d.parts.size(); ++i)
      if (d.parts[i].name == name) return static_cast<int>(i);
    return -1;
  }

  std::optional<Error> read_parts(const json& root, FaceDescription& d) {
    if (!root.contains("parts"))
      return err("parts", "\"parts\" is missing: list the meshes of the face", ErrorKind::kMissing);
    const json& parts = root["parts"];
    if (!parts.is_array() || parts.empty())
      return err("parts", "must be a non-empty array of parts");
    if (parts.size() > limits_.max_parts)
      return err("parts", "more than " + std::to_string(limits_.max_parts) + " parts",
                 ErrorKind::kLimitExceeded);
    static const std::set<std::string> kKeys = {"name",      "kind",    "mesh",
                                                "mesh_name", "texture", "color"};
    for (size_t i = 0; i < parts.size(); ++i) {
      const std::string item = "parts[" + std::to_string(i) + "]";
      const json& p = parts[i];
      if (!p.is_object()) return err(item, "must be an object");
      if (auto e = unknown_keys(p, item, kKeys)) return e;
      PartDescription pd;
      for (const char* key : {"name", "mesh"}) {
        if (!p.contains(key))
          return err(item + "." + key, std::string("\"") + key + "\" is missing",
                     ErrorKind::kMissing);
        if (!p[key].is_string() || p[key].get<std::string>().empty())
          return err(item + "." + key, "must be a non-empty string");
      }
      pd.name = p["name"].get<std::string>();
      pd.mesh = p["mesh"].get<std::string>();
      if (part_index(d, pd.name) >= 0)
        return err(item + ".name", "part \"" + pd.name + "\" is named twice");
      if (p.contains("kind")) {
        std::optional<PartKind> k;
        if (p["kind"].is_string()) k = parse_kind(p["kind"].get<std::string>());
        if (!k)
          return err(item + ".kind",
                     "must be one of \"skin\", \"eye_left\", \"eye_right\", \"teeth_upper\", "
                     "\"teeth_lower\", \"tongue\", \"other\"");
        pd.kind = *k;
      }
      for (const char* key : {"mesh_name", "texture"}) {
        if (!p.contains(key)) continue;
        if (!p[key].is_string()) return err(item + "." + key, "must be a string");
        (std::string_view(key) == "texture" ? pd.texture : pd.mesh_name) =
            p[key].get<std::string>();
      }
      if (p.contains("color")) {
        const json& c = p["color"];
        if (!c.is_array() || (c.size() != 3 && c.size() != 4))
          return err(item + ".color", "must be [r, g, b] or [r, g, b, a] with values in 0..1");
        std::array<float, 4> rgba{1, 1, 1, 1};
        for (size_t k = 0; k < c.size(); ++k) {
          if (!c[k].is_number() || !(c[k].get<double>() >= 0 && c[k].get<double>() <= 1))
            return err(item + ".color", "must be [r, g, b] or [r, g, b, a] with values in 0..1");
          rgba[k] = c[k].get<float>();
        }
        pd.color = rgba;
      }
      d.parts.push_back(std::move(pd));
    }
    for (PartKind k : {PartKind::kEyeLeft, PartKind::kEyeRight, PartKind::kTeethUpper,
                       PartKind::kTeethLower, PartKind::kTongue})
      if (std::count_if(d.parts.begin(), d.parts.end(),
                        [&](const PartDescription& p) { return p.kind == k; }) > 1)
        return err("parts",
                   "more than one part of kind \"" + std::string(part_kind_name(k)) + "\"");
    return std::nullopt;
  }

  std::optional<Error> read_position(const json& v, const std::string& item,
                                     std::array<double, 3>& out) {
    if (!v.is_array() || v.size() != 3) return err(item, "must be [x, y, z]");
    for (size_t k = 0; k < 3; ++k) {
      if (!v[k].is_number() || !std::isfinite(v[k].get<double>()))
        return err(item, "must be [x, y, z] of finite numbers");
      out[k] = v[k].get<double>();
    }
    return std::nullopt;
  }

  std::optional<Error> read_feature_points(const json& fps, FaceDescription& d) {
    if (!fps.is_object()) return err("feature_points", "must be an object {\"2.1\": {...}, ...}");
    static const std::set<std::string> kKeys = {"part", "vertex", "position"};
    for (auto it = fps.begin(); it != fps.end(); ++it) {
      const std::string item = "feature_points." + it.key();
      const auto index = fapu::feature_point_index(it.key());
      if (!index)
        return err(item, "\"" + it.key() + "\" is not an MPEG-4 feature point (2.1 ... 11.6)");
      const json& v = it.value();
      if (!v.is_object())
        return err(item, "must be an object {\"part\", \"vertex\"} or {\"position\"}");
      if (auto e = unknown_keys(v, item, kKeys)) return e;
      FeaturePointDescription fp;
      if (v.contains("part")) {
        if (!v["part"].is_string()) return err(item + ".part", "must be a part name");
        fp.part = part_index(d, v["part"].get<std::string>());
        if (fp.part < 0)
          return err(item + ".part", "no part is named \"" + v["part"].get<std::string>() + "\"");
      }
      if (v.contains("vertex")) {
        if (!v["vertex"].is_number_integer() || v["vertex"].get<int64_t>() < 0)
          return err(item + ".vertex", "must be a vertex index (an integer >= 0)");
        fp.vertex = v["vertex"].get<int64_t>();
        if (fp.part < 0)
          return err(item + ".part", "a vertex index needs \"part\"", ErrorKind::kMissing);
      }
      if (v.contains("position")) {
        std::array<double, 3> p{};
        if (auto e = read_position(v["position"], item + ".position", p)) return e;
        fp.position = p;
      }
      if (fp.vertex >= 0 && fp.position)
        return err(item, "give \"vertex\" or \"position\", not both");
      if (fp.vertex < 0 && !fp.position)
        return err(item, "needs \"vertex\" (with \"part\") or \"position\"", ErrorKind::kMissing);
      d.feature_points[static_cast<size_t>(*index)] = fp;
    }
    return std::nullopt;
  }

  std::optional<Error> read_regions(const json& regions, FaceDescription& d) {
    if (!regions.is_array())
      return err("regions", "must be an array of {\"region\", \"part\", \"vertices\"}");
    static const std::set<std::string> kKeys = {"region", "part", "vertices"};
    size_t total = 0;
    for (size_t i = 0; i < regions.size(); ++i) {
      const std::string item = "regions[" + std::to_string(i) + "]";
      const json& r = regions[i];
      if (!r.is_object()) return err(item, "must be an object");
      if (auto e = unknown_keys(r, item, kKeys)) return e;
      RegionOverrideDescription o;
      std::optional<Region> region;
      if (r.contains("region") && r["region"].is_string())
        region = region_from_name(r["region"].get<std::string>());
      if (!region || *region == Region::kCount)
        return err(item + ".region", "must be a region name (forehead, nose, ...)");
      o.region = *region;
      if (!r.contains("part") || !r["part"].is_string())
        return err(item + ".part", "must be a part name");
      o.part = part_index(d, r["part"].get<std::string>());
      if (o.part < 0)
        return err(item + ".part", "no part is named \"" + r["part"].get<std::string>() + "\"");
      if (!r.contains("vertices") || !r["vertices"].is_array())
        return err(item + ".vertices", "must be an array of vertex indices");
      total += r["vertices"].size();
      if (total > limits_.max_override_vertices)
        return err(item + ".vertices", "too many override vertices", ErrorKind::kLimitExceeded);
      for (const json& v : r["vertices"]) {
        if (!v.is_number_integer() || v.get<int64_t>() < 0 ||
            v.get<int64_t>() > std::numeric_limits<uint32_t>::max())
          return err(item + ".vertices", "must be an array of vertex indices");
        o.vertices.push_back(static_cast<uint32_t>(v.get<int64_t>()));
      }
      d.regions.push_back(std::move(o));
    }
    return std::nullopt;
  }

  const std::string& file_;
  const DescriptionLimits& limits_;
};

std::array<float, 4> default_color(PartKind k) {
  switch (k) {
    case PartKind::kSkin:
      return {0.86f, 0.67f, 0.56f, 1};
    case PartKind::kEyeLeft:
    case PartKind::kEyeRight:
      return {0.93f, 0.91f, 0.88f, 1};
    case PartKind::kTeethUpper:
    case PartKind::kTeethLower:
      return {0.95f, 0.93f, 0.85f, 1};
    case PartKind::kTongue:
      return {0.78f, 0.40f, 0.42f, 1};
    case PartKind::kOther:
      return {0.8f, 0.8f, 0.8f, 1};
  }
  return {1, 1, 1, 1};
}

// Regions when feature points are missing (lenient loading): by part kind only.
void regions_by_part(FaceModel& f) {
  f.vertex_region.assign(f.vertex_count(), Region::kRemainder);
  for (size_t v = 0; v < f.vertex_count(); ++v) {
    switch (f.parts[f.vertex_part[v]].kind) {
      case PartKind::kEyeLeft:
        f.vertex_region[v] = Region::kEyeballLeft;
        break;
      case PartKind::kEyeRight:
        f.vertex_region[v] = Region::kEyeballRight;
        break;
      case PartKind::kTeethUpper:
        f.vertex_region[v] = Region::kTeethUpper;
        break;
      case PartKind::kTeethLower:
        f.vertex_region[v] = Region::kTeethLower;
        break;
      case PartKind::kTongue:
        f.vertex_region[v] = Region::kTongue;
        break;
      default:
        break;
    }
  }
}

}  // namespace

std::string_view axis_name(Axis a) {
  switch (a) {
    case Axis::kPosX:
      return "+x";
    case Axis::kNegX:
      return "-x";
    case Axis::kPosY:
      return "+y";
    case Axis::kNegY:
      return "-y";
    case Axis::kPosZ:
      return "+z";
    case Axis::kNegZ:
      return "-z";
  }
  return "?";
}

Result<FaceDescription> parse_face_description(std::string_view text, const std::string& file,
                                               const DescriptionLimits& limits) {
  if (text.size() > limits.max_bytes)
    return make_error(
        ErrorKind::kLimitExceeded,
        "the description is larger than " + std::to_string(limits.max_bytes) + " bytes",
        Location{file, -1, -1, -1, {}});
  size_t deep_at = 0;
  if (nesting_depth(text, 32, &deep_at) > 32) {
    Location loc = text_location(text, deep_at, file);
    return make_error(ErrorKind::kLimitExceeded, "JSON nested deeper than 32 levels", loc);
  }
  json root;
  try {
    root = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    Location loc = text_location(text, e.byte > 0 ? e.byte - 1 : 0, file);
    std::string what = e.what();
    // nlohmann's message: "[json.exception.parse_error.101] parse error at line 1, column 2: ..."
    const size_t colon = what.find(": ");
    return make_error(ErrorKind::kSyntax,
                      "JSON: " + (colon == std::string::npos ? what : what.substr(colon + 2)), loc);
  } catch (const json::out_of_range&) {
    // A number out of range (1e400): the DOM parser loses the position, the SAX one has it.
    return json_syntax_error<json>(text, file);
  } catch (const std::exception& e) {
    return make_error(ErrorKind::kSyntax, std::string("JSON: ") + e.what(),
                      Location{file, -1, -1, -1, {}});
  }
  try {
    return Reader(file, limits).read(root);
  } catch (const std::exception& e) {
    return make_error(ErrorKind::kSyntax, std::string("JSON: ") + e.what(),
                      Location{file, -1, -1, -1, {}});
  }
}

Result<FaceModel> assemble_face(const FaceDescription& desc, std::vector<MeshData> meshes,
                                const std::string& file, const AssembleOptions& options) {
  if (meshes.size() != desc.parts.size())
    return make_error(ErrorKind::kUsage, "assemble_face: one mesh per part is needed",
                      Location{file, -1, -1, -1, {}});
  FaceModel f;
  f.name = desc.name;
  f.source = file;
  f.unit_mm = desc.unit_mm;
  f.control_point_overrides = desc.control_points;

  // Rows of the frame change: new x = left, y = up, z = forward (all in file coordinates).
  const Vec3 up = axis_vector(desc.up), fw = axis_vector(desc.forward);
  const Vec3 left = desc.left ? axis_vector(*desc.left) : cross(up, fw);
  const bool mirrored = dot(left, cross(up, fw)) < 0;
  const auto to_mpeg = [&](double x, double y, double z) {
    const Vec3 p{x, y, z};
    return Vec3{dot(p, left), dot(p, up), dot(p, fw)};
  };

  for (size_t pi = 0; pi < desc.parts.size(); ++pi) {
    const PartDescription& pd = desc.parts[pi];
    MeshData& m = meshes[pi];
    const std::string what = file + ": part \"" + pd.name + "\" (" + pd.mesh + ")";
    const size_t nv = m.vertex_count();
    if (m.positions.size() != 3 * nv || (!m.colors.empty() && m.colors.size() != 4 * nv) ||
        (!m.uvs.empty() && m.uvs.size() != 2 * nv) || m.triangles.size() % 3 != 0)
      return item_error(ErrorKind::kInvalid, file, "parts[" + std::to_string(pi) + "]",
                        "mesh arrays have inconsistent sizes");
    if (f.vertex_count() + nv > std::numeric_limits<uint32_t>::max() / 2)
      return item_error(ErrorKind::kLimitExceeded, file, "parts[" + std::to_string(pi) + "]",
                        "too many vertices");
    Part part;
    part.name = pd.name;
    part.kind = pd.kind;
    part.first_vertex = static_cast<uint32_t>(f.vertex_count());
    part.first_triangle = static_cast<uint32_t>(f.triangle_count());
    part.vertex_count = static_cast<uint32_t>(nv);
    const bool has_look = !m.colors.empty() || m.texture.width > 0;
    part.color = pd.color ? *pd.color
                          : (has_look ? std::array<float, 4>{1, 1, 1, 1} : default_color(pd.kind));
    std::vector<uint32_t> tris;
    tris.reserve(m.triangles.size());
    size_t degenerate = 0;
    for (size_t t = 0; t < m.triangles.size(); t += 3) {
      uint32_t a = m.triangles[t], b = m.triangles[t + 1], c = m.triangles[t + 2];
      if (a >= nv || b >= nv || c >= nv)
        return item_error(ErrorKind::kOutOfRange, file, "parts[" + std::to_string(pi) + "]",
                          "triangle " + std::to_string(t / 3) + " has a vertex index out of range");
      if (a == b || b == c || a == c) {
        ++degenerate;
        continue;
      }
      if (mirrored) std::swap(b, c);
      tris.insert(tris.end(), {a, b, c});
    }
    if (tris.empty())
      return item_error(ErrorKind::kInvalid, file, "parts[" + std::to_string(pi) + "].mesh",
                        "the mesh of part \"" + pd.name + "\" has no triangles (empty mesh)");
    if (degenerate > 0 && options.warn)
      options.warn(what + ": dropped " + std::to_string(degenerate) + " degenerate triangles");
    if (Status st = check_manifold(tris, nv, what, options.warn); !st.ok()) return st.error();
    for (size_t v = 0; v < nv; ++v) {
      const Vec3 p = to_mpeg(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        return item_error(ErrorKind::kInvalid, file, "parts[" + std::to_string(pi) + "].mesh",
                          "vertex " + std::to_string(v) + " is not finite");
      f.positions.insert(f.positions.end(), {static_cast<float>(p[0]), static_cast<float>(p[1]),
                                             static_cast<float>(p[2])});
    }
    if (m.colors.empty())
      f.colors.insert(f.colors.end(), 4 * nv, 1.0f);
    else
      f.colors.insert(f.colors.end(), m.colors.begin(), m.colors.end());
    if (m.uvs.empty())
      f.uvs.insert(f.uvs.end(), 2 * nv, 0.0f);
    else
      f.uvs.insert(f.uvs.end(), m.uvs.begin(), m.uvs.end());
    for (uint32_t idx : tris) f.triangles.push_back(idx + part.first_vertex);
    part.triangle_count = static_cast<uint32_t>(tris.size() / 3);
    if (m.texture.width > 0 && m.texture.height > 0 && !m.uvs.empty()) {
      // Parts sharing one image (both eyes, usually) share one texture.
      for (size_t ti = 0; ti < f.textures.size() && part.texture < 0; ++ti)
        if (f.textures[ti].width == m.texture.width && f.textures[ti].height == m.texture.height &&
            f.textures[ti].rgba == m.texture.rgba)
          part.texture = static_cast<int>(ti);
      if (part.texture < 0) {
        part.texture = static_cast<int>(f.textures.size());
        f.textures.push_back(std::move(m.texture));
      }
    }
    f.vertex_part.insert(f.vertex_part.end(), nv, static_cast<uint16_t>(pi));
    f.parts.push_back(std::move(part));
  }

  for (size_t i = 0; i < desc.feature_points.size(); ++i) {
    const auto& fd = desc.feature_points[i];
    if (!fd) continue;
    const std::string name(fapu::feature_points()[i].name);
    const std::string item = "feature_points." + name;
    FeaturePoint& fp = f.feature_points[i];
    fp.present = true;
    if (fd->part >= static_cast<int>(f.parts.size()))
      return item_error(ErrorKind::kOutOfRange, file, item + ".part", "part index out of range");
    if (fd->vertex >= 0) {
      const Part& part = f.parts[static_cast<size_t>(fd->part)];
      if (fd->vertex >= static_cast<int64_t>(part.vertex_count))
        return item_error(ErrorKind::kOutOfRange, file, item + ".vertex",
                          "vertex " + std::to_string(fd->vertex) + " is out of range: part \"" +
                              part.name + "\" has " + std::to_string(part.vertex_count) +
                              " vertices");
      fp.vertex = static_cast<int32_t>(part.first_vertex + fd->vertex);
      continue;
    }
    const Vec3 p = to_mpeg((*fd->position)[0], (*fd->position)[1], (*fd->position)[2]);
    fp.position = {p[0], p[1], p[2]};
    if (fd->part < 0) continue;  // a position only, such as 7.1 inside the neck
    const Part& part = f.parts[static_cast<size_t>(fd->part)];
    double best = std::numeric_limits<double>::max();
    for (uint32_t v = part.first_vertex; v < part.first_vertex + part.vertex_count; ++v) {
      const double dx = f.positions[3 * v] - p[0], dy = f.positions[3 * v + 1] - p[1],
                   dz = f.positions[3 * v + 2] - p[2];
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < best) {
        best = d2;
        fp.vertex = static_cast<int32_t>(v);
      }
    }
    if (options.warn)
      options.warn(file + ": feature point " + name + ": position snapped to vertex " +
                   std::to_string(static_cast<uint32_t>(fp.vertex) - part.first_vertex) +
                   " of part \"" + part.name + "\", " + std::to_string(std::sqrt(best)) +
                   " model units away");
  }
  update_feature_point_positions(f);
  compute_normals(f);
  update_topology(f);

  std::vector<RegionOverride> overrides;
  for (size_t i = 0; i < desc.regions.size(); ++i) {
    const RegionOverrideDescription& o = desc.regions[i];
    if (o.part < 0 || o.part >= static_cast<int>(f.parts.size()))
      return item_error(ErrorKind::kOutOfRange, file, "regions[" + std::to_string(i) + "].part",
                        "part index out of range");
    const Part& part = f.parts[static_cast<size_t>(o.part)];
    for (uint32_t v : o.vertices) {
      if (v >= part.vertex_count)
        return item_error(ErrorKind::kOutOfRange, file,
                          "regions[" + std::to_string(i) + "].vertices",
                          "vertex " + std::to_string(v) + " is out of range: part \"" + part.name +
                              "\" has " + std::to_string(part.vertex_count) + " vertices");
      overrides.push_back({part.first_vertex + v, o.region});
    }
  }
  if (options.require_feature_points) {
    // Every missing point in one error: those the functional regions need, and an upper
    // and lower eyelid pair (3.1/3.3 or 3.2/3.4) for IRISD0.
    std::vector<std::string_view> missing;
    auto absent = [&](std::string_view n) { return !f.feature_point(n)->present; };
    const bool lids = (!absent("3.1") && !absent("3.3")) || (!absent("3.2") && !absent("3.4"));
    for (const fapu::FeaturePointInfo& info : fapu::feature_points()) {
      const std::string_view n = info.name;
      const bool lid = n == "3.1" || n == "3.2" || n == "3.3" || n == "3.4";
      const auto req = region_feature_points();
      const bool needed = (lid && !lids) || std::find(req.begin(), req.end(), n) != req.end();
      if (needed && absent(n)) missing.push_back(n);
    }
    if (!missing.empty()) {
      std::string list;
      for (std::string_view n : missing) list += (list.empty() ? "" : ", ") + std::string(n);
      return item_error(
          ErrorKind::kMissing, file, "feature_points",
          std::to_string(missing.size()) + " required feature point" +
              (missing.size() == 1 ? " is" : "s are") + " missing: " + list +
              " (the FAPUs and the functional regions need them; see README.md, \"Face files\")");
    }
  }
  auto fapus = fapu::compute_fapus(feature_point_set(f));
  if (fapus.ok()) {
    f.fapus = fapus.value();
    const double es_mm = f.fapus.es * 1024 * f.unit_mm;
    if ((es_mm < 20 || es_mm > 200) && options.warn)
      options.warn(file + ": the eye separation ES0 is " + std::to_string(es_mm) +
                   " mm, far from a human's 50-70 mm; is unit_mm right?");
  } else if (options.require_feature_points) {
    Error e = fapus.error();
    e.where.file = file;
    const size_t fp_at = e.message.find("feature point ");
    if (fp_at != std::string::npos)
      e.where.item = e.message.substr(fp_at + 14, e.message.find(' ', fp_at + 14) - fp_at - 14);
    return e;
  } else if (options.warn) {
    options.warn(file + ": no FAPUs: " + fapus.error().message);
  }

  if (Status st = compute_regions(f, overrides); !st.ok()) {
    if (options.require_feature_points) return st.error();
    if (options.warn) options.warn(file + ": regions by part only: " + st.error().message);
    regions_by_part(f);
    for (const RegionOverride& o : overrides) f.vertex_region[o.vertex] = o.region;
  }
  return f;
}

}  // namespace m4face::face
