#include "m4face/render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "camera_math.h"
#include "font5x7.h"
#include "gl_api.h"
#include "m4face/face/geometry.h"
#include "m4face/face/topology.h"
#include "m4face/render/offscreen.h"
#include "mipmap.h"

namespace m4face::render {

std::string_view view_name(View v) {
  switch (v) {
    case View::kFront:
      return "front";
    case View::kSide:
      return "side";
    case View::kThreeQuarter:
      return "three-quarter";
    case View::kBust:
      return "bust";
  }
  return "front";
}

std::optional<View> parse_view(std::string_view name) {
  for (View v : {View::kFront, View::kSide, View::kThreeQuarter, View::kBust}) {
    if (view_name(v) == name) {
      return v;
    }
  }
  return std::nullopt;
}

std::optional<FaceFrame> face_frame(const face::FaceModel& face) {
  const face::FeaturePoint* chin = face.feature_point("2.1");
  const face::FeaturePoint* left = face.feature_point("3.5");
  const face::FeaturePoint* right = face.feature_point("3.6");
  const face::FeaturePoint* hair = face.feature_point("11.1");
  const size_t nv = face.positions.size() / 3;
  if (!chin || !left || !right || !chin->present || !left->present || !right->present || nv == 0) {
    return std::nullopt;
  }
  FaceFrame f;
  f.eyes = {static_cast<float>(0.5 * (left->position.x + right->position.x)),
            static_cast<float>(0.5 * (left->position.y + right->position.y)),
            static_cast<float>(0.5 * (left->position.z + right->position.z))};
  f.chin_y = static_cast<float>(chin->position.y);
  const float eyes_to_chin = f.eyes[1] - f.chin_y;
  if (!(eyes_to_chin > 0) || !std::isfinite(eyes_to_chin)) {
    return std::nullopt;
  }
  // Without 11.1: a face's thirds (hairline-brows, brows-nose, nose-chin) put the hairline
  // about 0.62 of the eyes-to-chin distance above the eyes.
  const bool has_hair = hair && hair->present && hair->position.y > f.eyes[1];
  f.hairline_y = has_hair ? static_cast<float>(hair->position.y) : f.eyes[1] + 0.62f * eyes_to_chin;
  float lo[3] = {face.positions[0], face.positions[1], face.positions[2]};
  float hi[3] = {lo[0], lo[1], lo[2]};
  for (size_t v = 0; v < nv; ++v) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], face.positions[3 * v + k]);
      hi[k] = std::max(hi[k], face.positions[3 * v + k]);
    }
  }
  // A head is about 1.3 eyes-to-chin distances wide: a wider box (a body, a hat) does not
  // widen the picture beyond that.
  f.half_width = std::min(0.5f * (hi[0] - lo[0]), 0.75f * eyes_to_chin);
  f.centre_z = 0.5f * (lo[2] + hi[2]);
  // A whole body's box would put the orbit far behind the head: keep it within the head,
  // about one eyes-to-chin distance behind the eyes at most.
  f.centre_z = std::clamp(f.centre_z, f.eyes[2] - 1.2f * eyes_to_chin, f.eyes[2]);
  return f;
}

std::array<uint8_t, 4> distinct_color(int index) {
  // Mostly Kelly's colours of maximum contrast, without black, white and near-duplicates.
  static constexpr uint8_t kPalette[16][3] = {
      {141, 182, 0},   {243, 195, 0},   {135, 86, 146},  {243, 132, 0},
      {161, 202, 241}, {190, 0, 50},    {194, 178, 128}, {132, 132, 130},
      {0, 136, 86},    {230, 143, 172}, {0, 103, 165},   {249, 147, 121},
      {96, 78, 151},   {136, 45, 23},   {179, 68, 108},  {0, 170, 170}};
  const uint8_t* c = kPalette[((index % 16) + 16) % 16];
  return {c[0], c[1], c[2], 255};
}

void compute_smooth_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                            std::span<float> normals, std::span<const uint32_t> weld) {
  face::smooth_normals(positions, triangles, normals, weld);
}

std::vector<uint32_t> weld_coincident_vertices(std::span<const float> positions,
                                               std::span<const uint16_t> vertex_part) {
  const size_t nv = positions.size() / 3;
  const bool parts = vertex_part.size() == nv;
  auto key = [&](uint32_t v) {
    return std::tuple(parts ? vertex_part[v] : uint16_t{0}, positions[3 * size_t{v}],
                      positions[3 * size_t{v} + 1], positions[3 * size_t{v} + 2]);
  };
  std::vector<uint32_t> order(nv);
  for (uint32_t v = 0; v < nv; ++v) {
    order[v] = v;
  }
  // Ties in the key are sorted by index, so each run starts with its lowest vertex.
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const auto ka = key(a), kb = key(b);
    return ka < kb || (ka == kb && a < b);
  });
  std::vector<uint32_t> weld(nv);
  for (size_t i = 0; i < nv; ++i) {
    const bool same = i > 0 && key(order[i]) == key(order[i - 1]);
    weld[order[i]] = same ? weld[order[i - 1]] : order[i];
  }
  return weld;
}

bool part_is_outward_shell(std::span<const float> positions, std::span<const uint32_t> triangles,
                           uint32_t first, uint32_t count) {
  const size_t nv = positions.size() / 3;
  if (count == 0 || (size_t{first} + count) * 3 > triangles.size()) {
    return false;
  }
  const std::span<const uint32_t> tris = triangles.subspan(size_t{first} * 3, size_t{count} * 3);
  // Consistent winding: every directed edge at most once (face::Topology's directions).
  if (std::any_of(tris.begin(), tris.end(), [nv](uint32_t v) { return v >= nv; })) {
    return false;
  }
  const face::Topology topo = face::build_topology(tris, nv);
  bool closed = true;  // every edge also used the other way
  for (size_t e = 0; e < topo.edge_count(); ++e) {
    if (!topo.is_wound_once(e)) {
      return false;
    }
    closed = closed && topo.edge_uses[e] == 2;
  }
  // Closed with a positive signed volume: a solid wound outward, whose back faces any
  // camera outside it sees only behind its front faces, whatever its shape (the teeth's
  // arches, whose inner sides face the centroid).
  if (closed) {
    double volume6 = 0;  // six times the signed volume
    for (size_t t = 0; t < tris.size(); t += 3) {
      const float* a = &positions[3 * size_t{tris[t]}];
      const float* b = &positions[3 * size_t{tris[t + 1]}];
      const float* c = &positions[3 * size_t{tris[t + 2]}];
      volume6 += double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) -
                 double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
                 double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0]);
    }
    if (volume6 > 0) {
      return true;
    }
  }
  // Outward: normals (twice the area) against the direction from the centroid.
  double centroid[3] = {0, 0, 0};
  for (uint32_t v : tris) {
    for (int k = 0; k < 3; ++k) {
      centroid[k] += positions[3 * size_t{v} + k];
    }
  }
  for (double& c : centroid) {
    c /= static_cast<double>(tris.size());
  }
  double outward = 0, inward = 0;
  for (size_t t = 0; t < tris.size(); t += 3) {
    const float* a = &positions[3 * size_t{tris[t]}];
    const float* b = &positions[3 * size_t{tris[t + 1]}];
    const float* c = &positions[3 * size_t{tris[t + 2]}];
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    const double area = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(area > 0)) {
      continue;
    }
    double d[3], dl = 0;
    for (int k = 0; k < 3; ++k) {
      d[k] = (a[k] + b[k] + c[k]) / 3.0 - centroid[k];
      dl += d[k] * d[k];
    }
    dl = std::sqrt(dl);
    const double cosine = dl > 0 ? (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / (area * dl) : 0;
    // A triangle nearly edge-on to the centroid direction (a flat sheet) counts for neither.
    if (cosine > 0.1) {
      outward += area;
    } else if (cosine < -0.1) {
      inward += area;
    } else {
      inward += 0.5 * area;
      outward += 0.5 * area;
    }
  }
  return outward > 0 && outward >= 0.75 * (outward + inward);
}

namespace {

using detail::GlApi;

constexpr size_t kMaxVertices = size_t{1} << 24;
constexpr size_t kMaxTriangles = size_t{1} << 25;
constexpr int kFontCells = detail::kLastGlyph - detail::kFirstGlyph + 2;  // + a solid cell
constexpr int kSolidCell = kFontCells - 1;

// Attribute locations shared by the shaders.
enum : GLuint { kAttrPosition = 0, kAttrNormal = 1, kAttrColor = 2, kAttrUv = 3 };

// Lighting in view space, in linear light: a warm soft key from the upper left of the
// camera, a cool fill from the right, a rim toward the silhouette, and a sky/ground
// ambient. Diffuse light wraps past the terminator by the material's wrap, warmed there
// as light scattered under skin is. The diffuse light is computed per vertex for both
// sides of the surface (the fragment picks the side it sees: both sides of a triangle are
// lit); the specular highlight of glossy parts per pixel, of matte ones (skin, hair: a
// broad sheen) per vertex. The albedo (stored as sRGB) is squared into
// linear light and the result square-rooted back (gamma 2, close to sRGB: multiplies and
// a square root rather than pow(), which llvmpipe evaluates as exp2(log2) polynomials per
// pixel). u_material: specular strength, gloss (0: exponent 40, 1: 160, for a cornea's
// highlight), wrap, rim strength.
// Compiled four times, after "#version 330 core" and the defines TEXTURED (the part has a
// texture) and GLOSSY (per-pixel highlight), into vertex and fragment shader alike. A
// matte untextured part (skin, hair) is lit wholly per vertex: two colours, one per side,
// are all the fragment shader reads.
constexpr const char* kMeshVs = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;
layout(location = 3) in vec2 a_uv;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec4 u_part_color;
uniform vec4 u_material;
#if defined(TEXTURED) || defined(GLOSSY)
out vec4 v_color;
out vec3 v_light_front;
out vec3 v_light_back;
#endif
#ifdef TEXTURED
out vec2 v_uv;
#endif
#ifdef GLOSSY
out vec3 v_position;
out vec3 v_normal;
#else
out vec2 v_spec;  // the broad per-vertex highlight of matte parts: front and back side
#endif
#if !defined(TEXTURED) && !defined(GLOSSY)
out vec3 v_front;  // the lit colour (linear light) of each side
out vec3 v_back;
#endif
const vec3 kKeyDir = vec3(-0.70, 0.45, 0.55);
const vec3 kKeyColor = vec3(1.10, 1.03, 0.94);
const vec3 kFillDir = vec3(0.75, 0.0, 0.65);
const vec3 kFillColor = vec3(0.10, 0.12, 0.15);
const vec3 kRimColor = vec3(0.35, 0.40, 0.50);
const vec3 kSky = vec3(0.055, 0.06, 0.07);
const vec3 kGround = vec3(0.02, 0.017, 0.016);
const vec3 kScatter = vec3(0.55, 0.16, 0.08);
vec3 diffuse(vec3 n, vec3 to_eye) {
  float w = u_material.z;
  float nk = dot(n, normalize(kKeyDir));
  float lambert = max(nk, 0.0);
  float kd = max((nk + w) / (1.0 + w), 0.0);
  float fd = max((dot(n, normalize(kFillDir)) + w) / (1.0 + w), 0.0);
  float f = 1.0 - max(dot(n, to_eye), 0.0);
  float rim = f * f * f * u_material.w * max(n.y * 0.5 + 0.5, 0.0);
  vec3 ambient = mix(kGround, kSky, n.y * 0.5 + 0.5);
  return ambient + kd * kKeyColor + (kd - lambert) * kScatter + fd * kFillColor + rim * kRimColor;
}
void main() {
  vec4 p = u_view * vec4(a_position, 1.0);
  vec3 n = normalize(mat3(u_view) * a_normal);  // the view is a rotation plus a translation
  vec3 to_eye = normalize(-p.xyz);
  vec3 light_front = diffuse(n, to_eye);
  vec3 light_back = diffuse(-n, to_eye);
#ifdef GLOSSY
  v_position = p.xyz;
  v_normal = n;
#else
  // s^16 per vertex: a broad sheen, smooth enough to interpolate.
  vec3 key = normalize(kKeyDir);
  float sh = dot(n, normalize(key + to_eye));
  vec2 s2 = max(vec2(sh, -sh), 0.0);
  s2 = s2 * s2;
  s2 = s2 * s2;
  s2 = s2 * s2;
  s2 = s2 * s2;
  float nk = dot(n, key);
  vec2 spec = vec2(nk > 0.0 ? s2.x : 0.0, nk < 0.0 ? s2.y : 0.0) * (0.5 * u_material.x);
#endif
#if defined(TEXTURED) || defined(GLOSSY)
  v_color = a_color;
  v_light_front = light_front;
  v_light_back = light_back;
#endif
#ifdef TEXTURED
  v_uv = a_uv;
#endif
#if !defined(GLOSSY)
  v_spec = spec;
#endif
#if !defined(TEXTURED) && !defined(GLOSSY)
  vec3 albedo = a_color.rgb * u_part_color.rgb;
  vec3 a = albedo * albedo;
  v_front = a * light_front + spec.x * kKeyColor;
  v_back = a * light_back + spec.y * kKeyColor;
#endif
  gl_Position = u_proj * p;
}
)";

constexpr const char* kMeshFs = R"(
#if defined(TEXTURED) || defined(GLOSSY)
in vec4 v_color;
in vec3 v_light_front;
in vec3 v_light_back;
#endif
#ifdef TEXTURED
in vec2 v_uv;
#endif
#ifdef GLOSSY
in vec3 v_position;
in vec3 v_normal;
#else
in vec2 v_spec;
#endif
#if !defined(TEXTURED) && !defined(GLOSSY)
in vec3 v_front;
in vec3 v_back;
#endif
uniform sampler2D u_texture;
uniform vec4 u_part_color;
uniform vec4 u_material;
out vec4 o_color;
const vec3 kKeyDir = vec3(-0.70, 0.45, 0.55);
const vec3 kKeyColor = vec3(1.10, 1.03, 0.94);
void main() {
  bool front = gl_FrontFacing;
#if !defined(TEXTURED) && !defined(GLOSSY)
  vec3 c = front ? v_front : v_back;
#else
  vec3 light = front ? v_light_front : v_light_back;
#ifdef TEXTURED
  vec4 albedo = v_color * u_part_color * texture(u_texture, vec2(v_uv.x, 1.0 - v_uv.y));
#else
  vec4 albedo = v_color * u_part_color;
#endif
#ifdef GLOSSY
  // The sharp highlight per pixel: s^40 as six products and s^160 as two more.
  vec3 n = normalize(v_normal);
  if (!front) n = -n;
  vec3 key = normalize(kKeyDir);
  float s = max(dot(n, normalize(key - normalize(v_position))), 0.0);
  float s5 = s * s;
  s5 = s5 * s5 * s;
  float s40 = s5 * s5;
  s40 = s40 * s40;
  s40 = s40 * s40;
  float s160 = s40 * s40;
  s160 = s160 * s160;
  float lobe = mix(s40, 8.0 * s160, u_material.y);
  // A clear cornea (alpha 0) is wet and smooth: a small crisp dot, 3 s^320 (one more
  // product), rather than the broad saturated 8 s^160 of the opaque parts around it.
  lobe = mix(3.0 * s160 * s160, lobe, albedo.a);
  float ks = dot(n, key) > 0.0 ? lobe * u_material.x : 0.0;
#else
  float ks = front ? v_spec.x : v_spec.y;
#endif
  vec3 c = albedo.rgb * albedo.rgb * light + ks * kKeyColor;
#endif
#ifdef GLOSSY
  // A clear glossy surface (a cornea: alpha 0) shows its highlight alone: the lit colour,
  // weighted by its alpha, plus the highlight, over the picture. Opaque: the same as c.
  float alpha = min(albedo.a + ks, 1.0);
  c = (albedo.rgb * albedo.rgb * light * albedo.a + ks * kKeyColor) / max(alpha, 1e-4);
  o_color = vec4(sqrt(min(c, vec3(1.0))), alpha);
#elif defined(TEXTURED)
  // The texture's alpha: 1 for opaque parts; a part whose texture has transparent texels
  // (eyebrows, lashes) is blended over the rest (PartDraw::blend).
  o_color = vec4(sqrt(min(c, vec3(1.0))), albedo.a);
#else
  o_color = vec4(sqrt(min(c, vec3(1.0))), 1.0);
#endif
}
)";

constexpr const char* kBackgroundVs = R"(#version 330 core
uniform vec4 u_uv;  // u = u_uv.x + s * u_uv.y, v = u_uv.z + t * u_uv.w, (s, t) in [0, 1]
uniform float u_flip;
out vec2 v_uv;
void main() {
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  vec2 st = vec2(p.x * 0.5 + 0.5, u_flip > 0.0 ? p.y * 0.5 + 0.5 : 0.5 - p.y * 0.5);
  v_uv = vec2(u_uv.x + st.x * u_uv.y, u_uv.z + st.y * u_uv.w);
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

constexpr const char* kBackgroundFs = R"(#version 330 core
in vec2 v_uv;
uniform sampler2D u_image;
out vec4 o_color;
void main() { o_color = vec4(texture(u_image, v_uv).rgb, 1.0); }
)";

constexpr const char* kMarkerVs = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 2) in vec4 a_color;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_size;
out vec4 v_color;
void main() {
  gl_Position = u_proj * (u_view * vec4(a_position, 1.0));
  gl_PointSize = u_size;
  v_color = a_color;
}
)";

constexpr const char* kMarkerFs = R"(#version 330 core
in vec4 v_color;
out vec4 o_color;
void main() {
  vec2 d = gl_PointCoord * 2.0 - 1.0;
  float r2 = dot(d, d);
  if (r2 > 1.0) discard;
  o_color = r2 > 0.5 ? vec4(0.05, 0.05, 0.05, 1.0) : vec4(v_color.rgb, 1.0);
}
)";

constexpr const char* kTextVs = R"(#version 330 core
layout(location = 0) in vec3 a_position;  // x, y in pixels from the top left; z in NDC
layout(location = 2) in vec4 a_color;
layout(location = 3) in vec2 a_uv;
uniform vec2 u_size;
uniform float u_flip;
out vec4 v_color;
out vec2 v_uv;
void main() {
  gl_Position = vec4(a_position.x / u_size.x * 2.0 - 1.0,
                     (1.0 - a_position.y / u_size.y * 2.0) * u_flip, a_position.z, 1.0);
  v_color = a_color;
  v_uv = a_uv;
}
)";

constexpr const char* kTextFs = R"(#version 330 core
in vec4 v_color;
in vec2 v_uv;
uniform sampler2D u_font;
out vec4 o_color;
void main() { o_color = vec4(v_color.rgb, v_color.a * texture(u_font, v_uv).r); }
)";

Error gl_failure(const std::string& what, GLenum code) {
  return make_error(ErrorKind::kInvalid, what + " failed (GL error " + std::to_string(code) + ")");
}

Result<GLuint> compile_program(const GlApi& gl, const char* name, const char* vs_src,
                               const char* fs_src) {
  auto compile = [&](GLenum kind, const char* src) -> Result<GLuint> {
    GLuint s = gl.CreateShader(kind);
    gl.ShaderSource(s, 1, &src, nullptr);
    gl.CompileShader(s);
    GLint ok = 0;
    gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      char log[2048] = {};
      gl.GetShaderInfoLog(s, sizeof log, nullptr, log);
      gl.DeleteShader(s);
      return make_error(ErrorKind::kUnsupported,
                        std::string("cannot compile the ") + name + " shader: " + log);
    }
    return s;
  };
  auto vs = compile(GL_VERTEX_SHADER, vs_src);
  if (!vs) {
    return vs.error();
  }
  auto fs = compile(GL_FRAGMENT_SHADER, fs_src);
  if (!fs) {
    gl.DeleteShader(*vs);
    return fs.error();
  }
  GLuint p = gl.CreateProgram();
  gl.AttachShader(p, *vs);
  gl.AttachShader(p, *fs);
  gl.LinkProgram(p);
  gl.DeleteShader(*vs);
  gl.DeleteShader(*fs);
  GLint ok = 0;
  gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    gl.GetProgramInfoLog(p, sizeof log, nullptr, log);
    gl.DeleteProgram(p);
    return make_error(ErrorKind::kUnsupported,
                      std::string("cannot link the ") + name + " shader: " + log);
  }
  return p;
}

struct MeshProgram {
  GLuint program = 0;
  GLint u_view = -1, u_proj = -1, u_part_color = -1, u_texture = -1, u_material = -1;
};

// Reorders triangles [first, first + count) of `order` (#T by 3 vertex indices) so that
// those facing +z (counter-clockwise seen from the front camera, in `positions`, #V by 3)
// come first, each group keeping its order.
void order_front_facing_first(const std::vector<float>& positions, uint32_t first, uint32_t count,
                              std::vector<uint32_t>& order) {
  using Triangle = std::array<uint32_t, 3>;
  std::vector<Triangle> tris(count);
  std::memcpy(tris.data(), order.data() + size_t{first} * 3, sizeof(Triangle) * count);
  std::stable_partition(tris.begin(), tris.end(), [&](const Triangle& t) {
    const float* a = &positions[3 * size_t{t[0]}];
    const float* b = &positions[3 * size_t{t[1]}];
    const float* c = &positions[3 * size_t{t[2]}];
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0;
  });
  std::memcpy(order.data() + size_t{first} * 3, tris.data(), sizeof(Triangle) * count);
}

struct PartDraw {
  uint32_t first_triangle = 0;
  uint32_t triangle_count = 0;
  bool cull = false;  // back faces culled (RendererSettings::cull_back_faces, an outward shell)
  GLuint texture = 0;
  std::array<float, 4> color{1, 1, 1, 1};
  std::array<float, 4> material{0.12f, 0, 0.3f, 0.3f};  // see kMeshFs: u_material
  // The texture has transparent texels: drawn after the opaque parts, alpha-blended, without
  // writing depth (hair strands of eyebrows and lashes with soft edges).
  bool blend = false;
};

// The shading of each kind of part (kMeshFs's u_material): skin wraps the light and
// catches a rim, eyes have the cornea's sharp highlight, teeth and tongue are wet.
std::array<float, 4> part_material(face::PartKind kind) {
  switch (kind) {
    case face::PartKind::kSkin:
      return {0.10f, 0.0f, 0.30f, 0.30f};
    case face::PartKind::kEyeLeft:
    case face::PartKind::kEyeRight:
      return {1.0f, 1.0f, 0.0f, 0.0f};
    case face::PartKind::kTeethUpper:
    case face::PartKind::kTeethLower:
      return {0.25f, 0.5f, 0.15f, 0.0f};
    case face::PartKind::kTongue:
      return {0.35f, 0.3f, 0.30f, 0.0f};
    case face::PartKind::kOther:
      return {0.04f, 0.0f, 0.25f, 0.20f};
  }
  return {0.10f, 0.0f, 0.30f, 0.30f};
}

Location in_file(const std::string& file, std::string item = {}) {
  Location where;
  where.file = file;
  where.item = std::move(item);
  return where;
}

Error invalid_face(const face::FaceModel& face, std::string message, std::string item = {}) {
  return make_error(ErrorKind::kInvalid, std::move(message), in_file(face.source, std::move(item)));
}

}  // namespace

struct Renderer::Impl {
  GlApi gl;
  // The mesh shader with and without the texture lookup, matte and glossy (kMeshVs).
  MeshProgram textured, plain, textured_glossy, plain_glossy;
  GLuint marker_program = 0, text_program = 0;
  GLint u_marker_view = -1, u_marker_proj = -1, u_marker_size = -1;
  GLint u_text_size = -1, u_text_flip = -1, u_text_font = -1;

  GLuint mesh_vao = 0, vbo_position = 0, vbo_normal = 0, vbo_color = 0, vbo_override = 0,
         vbo_uv = 0, ebo = 0;
  GLuint marker_vao = 0, vbo_marker = 0, text_vao = 0, vbo_text = 0;
  GLuint white_texture = 0, font_texture = 0;
  std::vector<GLuint> face_textures;
  size_t marker_capacity = 0, text_capacity = 0;  // floats allocated in vbo_marker / vbo_text

  GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0;
  int msaa_width = 0, msaa_height = 0, samples = 1;
  bool front_faces_first = true;
  bool cull_back_faces = false;

  bool has_face = false;
  size_t vertex_count = 0;
  std::vector<float> neutral_positions;
  std::vector<float> neutral_normals;
  std::vector<uint32_t> triangles;
  std::vector<uint32_t> weld;
  std::vector<float> normals_scratch;
  std::vector<PartDraw> parts;
  Box box;
  std::optional<FaceFrame> frame_info;  // the face's, for the talking-head framing
  // The background picture's program, empty VAO and texture, and what was uploaded.
  GLuint background_program = 0, background_vao = 0, background_texture = 0;
  GLint u_background_uv = -1, u_background_flip = -1, u_background_image = -1;
  const Image* background_uploaded = nullptr;
  int background_width = 0, background_height = 0;

  std::vector<float> marker_vertices;
  std::vector<float> text_vertices;

  ~Impl() { release(); }

  void release() {
    if (gl.DeleteProgram == nullptr) {
      return;
    }
    gl.DeleteProgram(textured.program);
    gl.DeleteProgram(plain.program);
    gl.DeleteProgram(textured_glossy.program);
    gl.DeleteProgram(plain_glossy.program);
    gl.DeleteProgram(marker_program);
    gl.DeleteProgram(text_program);
    const GLuint vaos[] = {mesh_vao, marker_vao, text_vao};
    gl.DeleteVertexArrays(3, vaos);
    const GLuint buffers[] = {vbo_position, vbo_normal, vbo_color,  vbo_override,
                              vbo_uv,       ebo,        vbo_marker, vbo_text};
    gl.DeleteBuffers(8, buffers);
    gl.DeleteTextures(1, &white_texture);
    gl.DeleteTextures(1, &font_texture);
    if (!face_textures.empty()) {
      gl.DeleteTextures(static_cast<GLsizei>(face_textures.size()), face_textures.data());
    }
    if (background_program != 0) {
      gl.DeleteProgram(background_program);
      gl.DeleteVertexArrays(1, &background_vao);
      gl.DeleteTextures(1, &background_texture);
    }
    gl.DeleteFramebuffers(1, &msaa_fbo);
    gl.DeleteRenderbuffers(1, &msaa_color);
    gl.DeleteRenderbuffers(1, &msaa_depth);
    gl = GlApi{};
  }

  Status init(const RendererSettings& settings) {
    for (MeshProgram* m : {&textured, &plain, &textured_glossy, &plain_glossy}) {
      const bool tex = m == &textured || m == &textured_glossy;
      const bool glossy = m == &textured_glossy || m == &plain_glossy;
      const std::string defines = std::string("#version 330 core\n") +
                                  (tex ? "#define TEXTURED\n" : "") +
                                  (glossy ? "#define GLOSSY\n" : "");
      const std::string vs = defines + kMeshVs;
      const std::string fs = defines + kMeshFs;
      auto mesh = compile_program(gl, tex ? "mesh" : "untextured mesh", vs.c_str(), fs.c_str());
      if (!mesh) {
        return mesh.error();
      }
      m->program = *mesh;
      m->u_view = gl.GetUniformLocation(m->program, "u_view");
      m->u_proj = gl.GetUniformLocation(m->program, "u_proj");
      m->u_part_color = gl.GetUniformLocation(m->program, "u_part_color");
      m->u_texture = gl.GetUniformLocation(m->program, "u_texture");
      m->u_material = gl.GetUniformLocation(m->program, "u_material");
    }

    GLuint vaos[3];
    gl.GenVertexArrays(3, vaos);
    mesh_vao = vaos[0];
    marker_vao = vaos[1];
    text_vao = vaos[2];
    GLuint buffers[8];
    gl.GenBuffers(8, buffers);
    vbo_position = buffers[0];
    vbo_normal = buffers[1];
    vbo_color = buffers[2];
    vbo_override = buffers[3];
    vbo_uv = buffers[4];
    ebo = buffers[5];
    vbo_marker = buffers[6];
    vbo_text = buffers[7];

    gl.BindVertexArray(mesh_vao);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
    auto attribute = [&](GLuint index, GLuint vbo, GLint size) {
      gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
      gl.VertexAttribPointer(index, size, GL_FLOAT, GL_FALSE, 0, nullptr);
      gl.EnableVertexAttribArray(index);
    };
    attribute(kAttrPosition, vbo_position, 3);
    attribute(kAttrNormal, vbo_normal, 3);
    attribute(kAttrColor, vbo_color, 4);
    attribute(kAttrUv, vbo_uv, 2);

    // Markers: x y z r g b a; text: x y z r g b a u v.
    gl.BindVertexArray(marker_vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo_marker);
    gl.VertexAttribPointer(kAttrPosition, 3, GL_FLOAT, GL_FALSE, 7 * sizeof(float), nullptr);
    gl.EnableVertexAttribArray(kAttrPosition);
    gl.VertexAttribPointer(kAttrColor, 4, GL_FLOAT, GL_FALSE, 7 * sizeof(float),
                           reinterpret_cast<void*>(3 * sizeof(float)));
    gl.EnableVertexAttribArray(kAttrColor);
    gl.BindVertexArray(text_vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo_text);
    gl.VertexAttribPointer(kAttrPosition, 3, GL_FLOAT, GL_FALSE, 9 * sizeof(float), nullptr);
    gl.EnableVertexAttribArray(kAttrPosition);
    gl.VertexAttribPointer(kAttrColor, 4, GL_FLOAT, GL_FALSE, 9 * sizeof(float),
                           reinterpret_cast<void*>(3 * sizeof(float)));
    gl.EnableVertexAttribArray(kAttrColor);
    gl.VertexAttribPointer(kAttrUv, 2, GL_FLOAT, GL_FALSE, 9 * sizeof(float),
                           reinterpret_cast<void*>(7 * sizeof(float)));
    gl.EnableVertexAttribArray(kAttrUv);
    gl.BindVertexArray(0);

    const uint8_t white[4] = {255, 255, 255, 255};
    white_texture = make_texture(1, 1, white, false);
    std::vector<uint8_t> atlas(size_t{kFontCells} * detail::kGlyphWidth * detail::kGlyphHeight, 0);
    const int atlas_width = kFontCells * detail::kGlyphWidth;
    for (int cell = 0; cell < kFontCells; ++cell) {
      const detail::Glyph& g = detail::glyph(static_cast<char>(cell + detail::kFirstGlyph));
      for (int y = 0; y < detail::kGlyphHeight; ++y) {
        for (int x = 0; x < detail::kGlyphWidth; ++x) {
          const bool ink = cell == kSolidCell || (g.rows[y] >> (detail::kGlyphWidth - 1 - x)) & 1;
          atlas[size_t(y) * atlas_width + cell * detail::kGlyphWidth + x] = ink ? 255 : 0;
        }
      }
    }
    gl.GenTextures(1, &font_texture);
    gl.BindTexture(GL_TEXTURE_2D, font_texture);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, atlas_width, detail::kGlyphHeight, 0, GL_RED,
                  GL_UNSIGNED_BYTE, atlas.data());
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);

    GLint max_samples = 1;
    gl.GetIntegerv(GL_MAX_SAMPLES, &max_samples);
    samples = std::clamp(settings.samples, 1, std::max(1, max_samples));
    front_faces_first = settings.front_faces_first;
    cull_back_faces = settings.cull_back_faces;
    if (GLenum e = gl.GetError(); e != GL_NO_ERROR) {
      return gl_failure("renderer setup", e);
    }
    return {};
  }

  // The marker and label shaders, compiled for the first frame with markers: `m4face
  // render` draws none, and llvmpipe spends milliseconds on every program.
  Status ensure_marker_programs() {
    if (marker_program != 0) {
      return {};
    }
    auto marker = compile_program(gl, "marker", kMarkerVs, kMarkerFs);
    if (!marker) {
      return marker.error();
    }
    auto text = compile_program(gl, "text", kTextVs, kTextFs);
    if (!text) {
      gl.DeleteProgram(*marker);
      return text.error();
    }
    marker_program = *marker;
    text_program = *text;
    u_marker_view = gl.GetUniformLocation(marker_program, "u_view");
    u_marker_proj = gl.GetUniformLocation(marker_program, "u_proj");
    u_marker_size = gl.GetUniformLocation(marker_program, "u_size");
    u_text_size = gl.GetUniformLocation(text_program, "u_size");
    u_text_flip = gl.GetUniformLocation(text_program, "u_flip");
    u_text_font = gl.GetUniformLocation(text_program, "u_font");
    return {};
  }

  // Draws options.background_image over the whole frame (compiling its program and
  // uploading the picture when needed); depth is left untouched.
  Status draw_background(const Image& image, const Target& target) {
    if (image.width < 1 || image.height < 1 ||
        image.rgba.size() != size_t(image.width) * size_t(image.height) * 4) {
      return make_error(ErrorKind::kUsage, "background_image has no pixels or a wrong size");
    }
    if (background_program == 0) {
      auto p = compile_program(gl, "background", kBackgroundVs, kBackgroundFs);
      if (!p) {
        return p.error();
      }
      background_program = *p;
      u_background_uv = gl.GetUniformLocation(background_program, "u_uv");
      u_background_flip = gl.GetUniformLocation(background_program, "u_flip");
      u_background_image = gl.GetUniformLocation(background_program, "u_image");
      gl.GenVertexArrays(1, &background_vao);
    }
    if (background_uploaded != &image || background_width != image.width ||
        background_height != image.height) {
      if (background_texture != 0) {
        gl.DeleteTextures(1, &background_texture);
      }
      background_texture = make_texture(image.width, image.height, image.rgba.data(), true);
      gl.BindTexture(GL_TEXTURE_2D, background_texture);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
      background_uploaded = &image;
      background_width = image.width;
      background_height = image.height;
    }
    // Cover: the picture's excess along one axis is cropped evenly from both sides.
    const float frame_aspect = float(target.width) / float(target.height);
    const float image_aspect = float(image.width) / float(image.height);
    std::array<float, 4> uv{0, 1, 0, 1};
    if (image_aspect > frame_aspect) {
      uv[1] = frame_aspect / image_aspect;
      uv[0] = 0.5f - uv[1] / 2;
    } else {
      uv[3] = image_aspect / frame_aspect;
      uv[2] = 0.5f - uv[3] / 2;
    }
    gl.Disable(GL_DEPTH_TEST);
    gl.DepthMask(GL_FALSE);
    gl.UseProgram(background_program);
    gl.Uniform4fv(u_background_uv, 1, uv.data());
    gl.Uniform1f(u_background_flip, target.top_row_first ? 1.0f : 0.0f);
    gl.Uniform1i(u_background_image, 0);
    gl.ActiveTexture(GL_TEXTURE0);
    gl.BindTexture(GL_TEXTURE_2D, background_texture);
    gl.BindVertexArray(background_vao);
    gl.DrawArrays(GL_TRIANGLES, 0, 3);
    gl.DepthMask(GL_TRUE);
    gl.Enable(GL_DEPTH_TEST);
    return {};
  }

  GLuint make_texture(int w, int h, const uint8_t* rgba, bool mipmaps) {
    GLuint t = 0;
    gl.GenTextures(1, &t);
    gl.BindTexture(GL_TEXTURE_2D, t);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    if (mipmaps) {
      // Made here rather than by glGenerateMipmap, which on llvmpipe first compiles a blit
      // shader: about 70 ms of every `m4face render` start.
      std::vector<uint8_t> level(rgba, rgba + size_t(w) * size_t(h) * 4);
      std::vector<uint8_t> next;
      for (int k = 1; w > 1 || h > 1; ++k) {
        detail::halve_rgba8(level, w, h, next);
        w = std::max(w / 2, 1);
        h = std::max(h / 2, 1);
        level.swap(next);
        gl.TexImage2D(GL_TEXTURE_2D, k, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, level.data());
      }
    }
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER,
                     mipmaps ? GL_LINEAR_MIPMAP_LINEAR : GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, mipmaps ? GL_LINEAR : GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    return t;
  }

  Status ensure_msaa(int w, int h) {
    if (msaa_fbo != 0 && w == msaa_width && h == msaa_height) {
      return {};
    }
    if (msaa_fbo == 0) {
      gl.GenFramebuffers(1, &msaa_fbo);
      gl.GenRenderbuffers(1, &msaa_color);
      gl.GenRenderbuffers(1, &msaa_depth);
    }
    const GLsizei n = samples > 1 ? samples : 0;  // 0: an ordinary single-sample buffer
    gl.BindRenderbuffer(GL_RENDERBUFFER, msaa_color);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, n, GL_RGBA8, w, h);
    gl.BindRenderbuffer(GL_RENDERBUFFER, msaa_depth);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, n, GL_DEPTH_COMPONENT24, w, h);
    gl.BindFramebuffer(GL_FRAMEBUFFER, msaa_fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth);
    const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      return make_error(ErrorKind::kUnsupported,
                        "cannot create a " + std::to_string(w) + "x" + std::to_string(h) + " " +
                            std::to_string(samples) + "x multisampled framebuffer");
    }
    msaa_width = w;
    msaa_height = h;
    return {};
  }

  Status set_face(const face::FaceModel& face);
  Status draw(std::span<const float> positions, std::span<const float> normals,
              const DrawOptions& options, const Target& target);
  void draw_markers(const DrawOptions& options, const detail::CameraMatrices& cam,
                    const Target& target, std::span<const float> positions);
};

Status Renderer::Impl::set_face(const face::FaceModel& face) {
  has_face = false;
  if (face.positions.empty() || face.positions.size() % 3 != 0) {
    return invalid_face(face, "positions must be #V by 3 with #V > 0, got " +
                                  std::to_string(face.positions.size()) + " floats");
  }
  const size_t nv = face.positions.size() / 3;
  if (nv > kMaxVertices) {
    return make_error(
        ErrorKind::kLimitExceeded,
        std::to_string(nv) + " vertices, at most " + std::to_string(kMaxVertices) + " supported",
        in_file(face.source));
  }
  for (float p : face.positions) {
    if (!std::isfinite(p)) {
      return invalid_face(face, "a vertex position is not finite");
    }
  }
  if (!face.colors.empty() && face.colors.size() != 4 * nv) {
    return invalid_face(face, "colors must be empty or #V by 4 (" + std::to_string(4 * nv) +
                                  " floats), got " + std::to_string(face.colors.size()));
  }
  if (!face.uvs.empty() && face.uvs.size() != 2 * nv) {
    return invalid_face(face, "uvs must be empty or #V by 2 (" + std::to_string(2 * nv) +
                                  " floats), got " + std::to_string(face.uvs.size()));
  }
  if (face.triangles.empty() || face.triangles.size() % 3 != 0) {
    return invalid_face(face, "triangles must be #T by 3 with #T > 0, got " +
                                  std::to_string(face.triangles.size()) + " indices");
  }
  const size_t nt = face.triangles.size() / 3;
  if (nt > kMaxTriangles) {
    return make_error(
        ErrorKind::kLimitExceeded,
        std::to_string(nt) + " triangles, at most " + std::to_string(kMaxTriangles) + " supported",
        in_file(face.source));
  }
  for (size_t i = 0; i < face.triangles.size(); ++i) {
    if (face.triangles[i] >= nv) {
      return invalid_face(face, "triangle " + std::to_string(i / 3) + " uses vertex " +
                                    std::to_string(face.triangles[i]) + ", but there are " +
                                    std::to_string(nv) + " vertices");
    }
  }
  GLint max_texture = 0;
  gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_texture);
  for (size_t i = 0; i < face.textures.size(); ++i) {
    const face::Texture& t = face.textures[i];
    if (t.width <= 0 || t.height <= 0 || t.width > max_texture || t.height > max_texture ||
        t.rgba.size() != size_t(t.width) * size_t(t.height) * 4) {
      return invalid_face(face, "texture " + std::to_string(i) + " is " + std::to_string(t.width) +
                                    "x" + std::to_string(t.height) + " with " +
                                    std::to_string(t.rgba.size()) +
                                    " bytes; expected sides of 1 to " +
                                    std::to_string(max_texture) + " and width*height*4 bytes");
    }
  }
  for (const face::Part& p : face.parts) {
    if (uint64_t{p.first_vertex} + p.vertex_count > nv ||
        uint64_t{p.first_triangle} + p.triangle_count > nt) {
      return invalid_face(face,
                          "part range (vertices " + std::to_string(p.first_vertex) + "+" +
                              std::to_string(p.vertex_count) + ", triangles " +
                              std::to_string(p.first_triangle) + "+" +
                              std::to_string(p.triangle_count) + ") is outside the mesh",
                          p.name);
    }
    if (p.texture < -1 || p.texture >= static_cast<int>(face.textures.size())) {
      return invalid_face(face,
                          "texture index " + std::to_string(p.texture) + " but there are " +
                              std::to_string(face.textures.size()) + " textures",
                          p.name);
    }
  }

  if (!face_textures.empty()) {
    gl.DeleteTextures(static_cast<GLsizei>(face_textures.size()), face_textures.data());
    face_textures.clear();
  }
  for (const face::Texture& t : face.textures) {
    face_textures.push_back(make_texture(t.width, t.height, t.rgba.data(), true));
  }
  parts.clear();
  // The order the triangles are drawn in (see below); within a part, its clear triangles
  // (all three corners' colour alpha below one half: an eye's cornea over the iris) last.
  std::vector<uint32_t> draw_order = face.triangles;
  const bool has_alpha = face.colors.size() == 4 * nv;
  const auto clear_corner = [&](uint32_t v) { return face.colors[4 * size_t{v} + 3] < 0.5f; };
  for (const face::Part& p : face.parts) {
    PartDraw d;
    d.first_triangle = p.first_triangle;
    d.triangle_count = p.triangle_count;
    d.texture = p.texture >= 0 ? face_textures[p.texture] : white_texture;
    if (p.texture >= 0) {
      const std::vector<uint8_t>& rgba = face.textures[size_t(p.texture)].rgba;
      for (size_t i = 3; i < rgba.size() && !d.blend; i += 4) d.blend = rgba[i] < 255;
    }
    if (d.blend) {
      // A strand texture ends at its strip's edges: repeating it would bleed the roots'
      // dark row into the tips once it is minified to a few texels.
      gl.BindTexture(GL_TEXTURE_2D, d.texture);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    d.color = p.color;
    d.material = part_material(p.kind);
    // Clear triangles are drawn blended after the opaque parts: a cornea that only carries
    // its highlight, over an iris at the iris's depth (painted on the cornea, the pupil
    // slid across the iris seen from the side: parallax).
    uint32_t clear = 0;
    if (has_alpha && !d.blend) {
      using Triangle = std::array<uint32_t, 3>;
      std::vector<Triangle> tris(p.triangle_count);
      std::memcpy(tris.data(), draw_order.data() + size_t{p.first_triangle} * 3,
                  sizeof(Triangle) * tris.size());
      const auto mid = std::stable_partition(tris.begin(), tris.end(), [&](const Triangle& t) {
        return !(clear_corner(t[0]) && clear_corner(t[1]) && clear_corner(t[2]));
      });
      clear = static_cast<uint32_t>(tris.end() - mid);
      std::memcpy(draw_order.data() + size_t{p.first_triangle} * 3, tris.data(),
                  sizeof(Triangle) * tris.size());
    }
    if (clear > 0 && clear == d.triangle_count) {
      d.blend = true;
    } else if (clear > 0) {
      d.triangle_count -= clear;
      PartDraw c = d;
      c.first_triangle = d.first_triangle + d.triangle_count;
      c.triangle_count = clear;
      c.blend = true;
      parts.push_back(d);
      d = c;
    }
    parts.push_back(d);
  }
  if (parts.empty()) {
    parts.push_back(PartDraw{0, static_cast<uint32_t>(nt), false, white_texture, {1, 1, 1, 1}});
  }
  // Blended parts are drawn after all the opaque ones.
  std::stable_partition(parts.begin(), parts.end(), [](const PartDraw& d) { return !d.blend; });
  for (PartDraw& d : parts) {
    d.cull = cull_back_faces &&
             part_is_outward_shell(face.positions, draw_order, d.first_triangle, d.triangle_count);
  }

  vertex_count = nv;
  neutral_positions = face.positions;
  triangles = face.triangles;
  weld = weld_coincident_vertices(neutral_positions, face.vertex_part);
  neutral_normals.assign(3 * nv, 0.0f);
  compute_smooth_normals(neutral_positions, triangles, neutral_normals, weld);
  normals_scratch.assign(3 * nv, 0.0f);
  frame_info = face_frame(face);
  box.min = {face.positions[0], face.positions[1], face.positions[2]};
  box.max = box.min;
  for (size_t v = 0; v < nv; ++v) {
    for (int k = 0; k < 3; ++k) {
      box.min[k] = std::min(box.min[k], face.positions[3 * v + k]);
      box.max[k] = std::max(box.max[k], face.positions[3 * v + k]);
    }
  }

  const auto bytes = [](const auto& v) { return static_cast<GLsizeiptr>(v.size() * sizeof(v[0])); };
  gl.BindVertexArray(0);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_position);
  gl.BufferData(GL_ARRAY_BUFFER, bytes(neutral_positions), neutral_positions.data(),
                GL_DYNAMIC_DRAW);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_normal);
  gl.BufferData(GL_ARRAY_BUFFER, bytes(neutral_normals), neutral_normals.data(), GL_DYNAMIC_DRAW);
  const std::vector<float> colors =
      face.colors.empty() ? std::vector<float>(4 * nv, 1.0f) : face.colors;
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_color);
  gl.BufferData(GL_ARRAY_BUFFER, bytes(colors), colors.data(), GL_STATIC_DRAW);
  const std::vector<float> uvs = face.uvs.empty() ? std::vector<float>(2 * nv, 0.0f) : face.uvs;
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_uv);
  gl.BufferData(GL_ARRAY_BUFFER, bytes(uvs), uvs.data(), GL_STATIC_DRAW);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_override);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(4 * nv), nullptr, GL_DYNAMIC_DRAW);
  gl.BindVertexArray(mesh_vao);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
  // The order the triangles are drawn in: within each part, first those facing the front
  // camera in the neutral pose (unchanged order otherwise), so that most of the ones
  // behind them fail the depth test before they are shaded. The normals are computed in
  // the face's own order.
  if (front_faces_first) {
    for (const PartDraw& p : parts) {
      // A blended part keeps the face's order: blending is not order independent.
      if (!p.blend) {
        order_front_facing_first(neutral_positions, p.first_triangle, p.triangle_count, draw_order);
      }
    }
  }
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, bytes(draw_order), draw_order.data(), GL_STATIC_DRAW);
  gl.BindVertexArray(0);
  if (GLenum e = gl.GetError(); e != GL_NO_ERROR) {
    return gl_failure("uploading the face", e);
  }
  has_face = true;
  return {};
}

Status Renderer::Impl::draw(std::span<const float> positions, std::span<const float> normals,
                            const DrawOptions& options, const Target& target) {
  if (!has_face) {
    return make_error(ErrorKind::kUsage, "Renderer::draw before a successful set_face");
  }
  const size_t nv = vertex_count;
  if (!positions.empty() && positions.size() != 3 * nv) {
    return make_error(ErrorKind::kUsage, "positions must be empty or #V by 3 (" +
                                             std::to_string(3 * nv) + " floats), got " +
                                             std::to_string(positions.size()));
  }
  if (!normals.empty() && normals.size() != 3 * nv) {
    return make_error(ErrorKind::kUsage, "normals must be empty or #V by 3 (" +
                                             std::to_string(3 * nv) + " floats), got " +
                                             std::to_string(normals.size()));
  }
  if (!options.vertex_colors.empty() && options.vertex_colors.size() != 4 * nv) {
    return make_error(ErrorKind::kUsage, "vertex_colors must be empty or #V by 4 (" +
                                             std::to_string(4 * nv) + " bytes), got " +
                                             std::to_string(options.vertex_colors.size()));
  }
  if (target.width < 1 || target.height < 1) {
    return make_error(ErrorKind::kUsage, "target size " + std::to_string(target.width) + "x" +
                                             std::to_string(target.height) + " is empty");
  }
  // Without multisampling a target with its own depth buffer is drawn into directly: the
  // copy from the renderer's buffer would be an exact one, a full frame per frame.
  const bool direct = samples == 1 && target.has_depth;
  if (!direct) {
    if (Status s = ensure_msaa(target.width, target.height); !s) {
      return s;
    }
  }
  const GLuint draw_fbo = direct ? target.framebuffer : msaa_fbo;

  const float* pos = positions.empty() ? neutral_positions.data() : positions.data();
  const float* nrm = normals.data();
  if (normals.empty()) {
    if (positions.empty()) {
      nrm = neutral_normals.data();
    } else {
      compute_smooth_normals(positions, triangles, normals_scratch, weld);
      nrm = normals_scratch.data();
    }
  }
  const GLsizeiptr vec3_bytes = static_cast<GLsizeiptr>(3 * nv * sizeof(float));
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_position);
  gl.BufferSubData(GL_ARRAY_BUFFER, 0, vec3_bytes, pos);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_normal);
  gl.BufferSubData(GL_ARRAY_BUFFER, 0, vec3_bytes, nrm);

  gl.BindVertexArray(mesh_vao);
  const bool override_colors = !options.vertex_colors.empty();
  if (override_colors) {
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo_override);
    gl.BufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(4 * nv),
                     options.vertex_colors.data());
    gl.VertexAttribPointer(kAttrColor, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0, nullptr);
  } else {
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo_color);
    gl.VertexAttribPointer(kAttrColor, 4, GL_FLOAT, GL_FALSE, 0, nullptr);
  }

  const detail::CameraMatrices cam = detail::camera_matrices(
      options.camera, options.camera.frame.value_or(box), target.width, target.height,
      target.top_row_first, frame_info ? &*frame_info : nullptr);

  gl.BindFramebuffer(GL_FRAMEBUFFER, draw_fbo);
  gl.Viewport(0, 0, target.width, target.height);
  gl.ClearColor(options.background[0], options.background[1], options.background[2],
                options.background[3]);
  gl.DepthMask(GL_TRUE);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.Disable(GL_BLEND);
  gl.Enable(GL_MULTISAMPLE);
  if (options.background_image != nullptr) {
    if (Status s = draw_background(*options.background_image, target); !s) {
      return s;
    }
    gl.BindVertexArray(mesh_vao);
  }
  // Flipping y mirrors the winding, so what faces the camera stays "front facing".
  gl.FrontFace(target.top_row_first ? GL_CW : GL_CCW);

  for (const MeshProgram& m : {textured, plain, textured_glossy, plain_glossy}) {
    gl.UseProgram(m.program);
    gl.UniformMatrix4fv(m.u_view, 1, GL_FALSE, cam.view.data());
    gl.UniformMatrix4fv(m.u_proj, 1, GL_FALSE, cam.proj.data());
    gl.Uniform1i(m.u_texture, 0);  // a location of -1 (plain) is ignored
  }
  gl.ActiveTexture(GL_TEXTURE0);
  gl.Disable(GL_CULL_FACE);
  gl.CullFace(GL_BACK);
  bool culling = false, blending = false;
  for (const PartDraw& p : parts) {
    if (p.triangle_count == 0) {
      continue;
    }
    if (p.blend && !blending) {
      // The blended parts come last (set_face): over the opaque ones, testing depth
      // without writing it (their overlaps are few and thin).
      blending = true;
      gl.Enable(GL_BLEND);
      // Colour blends over the picture; destination alpha stays as it is.
      gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);
      gl.DepthMask(GL_FALSE);
    }
    if (p.cull != culling) {
      culling = p.cull;
      if (culling) {
        gl.Enable(GL_CULL_FACE);
      } else {
        gl.Disable(GL_CULL_FACE);
      }
    }
    // A part without a texture samples none (its texture is white: the same colours).
    const bool sampled = !override_colors && p.texture != white_texture;
    const bool glossy = p.material[1] > 0;
    const MeshProgram& m =
        sampled ? (glossy ? textured_glossy : textured) : (glossy ? plain_glossy : plain);
    gl.UseProgram(m.program);
    const std::array<float, 4> white{1, 1, 1, 1};
    gl.Uniform4fv(m.u_part_color, 1, override_colors ? white.data() : p.color.data());
    gl.Uniform4fv(m.u_material, 1, p.material.data());
    if (sampled) {
      gl.BindTexture(GL_TEXTURE_2D, p.texture);
    }
    gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(3 * p.triangle_count), GL_UNSIGNED_INT,
                    reinterpret_cast<void*>(size_t{p.first_triangle} * 3 * sizeof(uint32_t)));
  }
  gl.Disable(GL_CULL_FACE);
  if (blending) {
    gl.Disable(GL_BLEND);
    gl.DepthMask(GL_TRUE);
  }
  gl.BindVertexArray(0);

  if (!options.markers.empty()) {
    if (Status s = ensure_marker_programs(); !s) {
      return s;
    }
    draw_markers(options, cam, target, {pos, 3 * nv});
  }

  if (!direct) {
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, msaa_fbo);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, target.framebuffer);
    gl.BlitFramebuffer(0, 0, target.width, target.height, 0, 0, target.width, target.height,
                       GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  gl.BindFramebuffer(GL_FRAMEBUFFER, target.framebuffer);
  if (GLenum e = gl.GetError(); e != GL_NO_ERROR) {
    return gl_failure("drawing the frame", e);
  }
  return {};
}

void Renderer::Impl::draw_markers(const DrawOptions& options, const detail::CameraMatrices& cam,
                                  const Target& target, std::span<const float> positions) {
  const float radius = options.marker_radius_px > 0
                           ? options.marker_radius_px
                           : std::max(3.0f, static_cast<float>(target.height) / 120.0f);
  const int scale = options.label_scale > 0 ? options.label_scale : (target.height < 400 ? 1 : 2);
  // A marker on the surface must not hide behind the surface it marks.
  const float bias = 0.015f * cam.box_diagonal;

  marker_vertices.clear();
  text_vertices.clear();
  auto quad = [&](float x0, float y0, float x1, float y1, float z, const std::array<float, 4>& c,
                  float u0, float u1) {
    const float corners[6][4] = {{x0, y0, u0, 0}, {x1, y0, u1, 0}, {x1, y1, u1, 1},
                                 {x0, y0, u0, 0}, {x1, y1, u1, 1}, {x0, y1, u0, 1}};
    for (const auto& k : corners) {
      text_vertices.insert(text_vertices.end(),
                           {k[0], k[1], z, c[0], c[1], c[2], c[3], k[2], k[3]});
    }
  };
  const float cell_u = 1.0f / kFontCells;
  const std::array<float, 4> label_bg{0.0f, 0.0f, 0.0f, 0.62f};
  const std::array<float, 4> label_ink{1.0f, 1.0f, 1.0f, 1.0f};
  for (const Marker& m : options.markers) {
    // Visibility is decided on the CPU, per marker, so that a label is drawn whole or not
    // at all (a depth test would cut it where nearer surface lies beside the point).
    if (options.hide_occluded_markers &&
        detail::occluded(cam, m.position, bias, positions, triangles)) {
      continue;
    }
    marker_vertices.insert(marker_vertices.end(),
                           {m.position[0], m.position[1], m.position[2], m.color[0] / 255.0f,
                            m.color[1] / 255.0f, m.color[2] / 255.0f, m.color[3] / 255.0f});
    if (m.label.empty()) {
      continue;
    }
    const detail::ScreenPoint s =
        detail::project(cam, m.position, bias, target.width, target.height);
    if (!s.in_front) {
      continue;
    }
    const float gw = float(detail::kGlyphWidth * scale), gh = float(detail::kGlyphHeight * scale);
    const float pad = float(scale);
    const float x = std::round(s.x + radius + 2.0f * pad);
    const float y = std::round(s.y - gh / 2.0f);
    const float width = float(m.label.size()) * (gw + pad) - pad;
    quad(x - pad, y - pad, x + width + pad, y + gh + pad, s.z, label_bg, kSolidCell * cell_u,
         (kSolidCell + 1) * cell_u);
    for (size_t i = 0; i < m.label.size(); ++i) {
      const int c = static_cast<unsigned char>(m.label[i]);
      const int cell =
          (c >= detail::kFirstGlyph && c <= detail::kLastGlyph ? c : '?') - detail::kFirstGlyph;
      const float x0 = x + float(i) * (gw + pad);
      quad(x0, y, x0 + gw, y + gh, s.z, label_ink, cell * cell_u, (cell + 1) * cell_u);
    }
  }

  auto upload = [&](GLuint vbo, size_t& capacity, const std::vector<float>& data) {
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    if (data.size() > capacity) {
      capacity = data.size();
      gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(capacity * sizeof(float)), nullptr,
                    GL_DYNAMIC_DRAW);
    }
    gl.BufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(data.size() * sizeof(float)),
                     data.data());
  };

  gl.Disable(GL_DEPTH_TEST);
  gl.Enable(GL_PROGRAM_POINT_SIZE);
  gl.UseProgram(marker_program);
  gl.UniformMatrix4fv(u_marker_view, 1, GL_FALSE, cam.view.data());
  gl.UniformMatrix4fv(u_marker_proj, 1, GL_FALSE, cam.proj.data());
  gl.Uniform1f(u_marker_size, 2.0f * radius);
  gl.BindVertexArray(marker_vao);
  upload(vbo_marker, marker_capacity, marker_vertices);
  gl.DrawArrays(GL_POINTS, 0, static_cast<GLsizei>(marker_vertices.size() / 7));

  if (!text_vertices.empty()) {
    gl.Enable(GL_BLEND);
    // Colour blends over the picture; destination alpha stays as it is.
    gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);
    gl.UseProgram(text_program);
    gl.Uniform2f(u_text_size, float(target.width), float(target.height));
    gl.Uniform1f(u_text_flip, target.top_row_first ? -1.0f : 1.0f);
    gl.Uniform1i(u_text_font, 0);
    gl.ActiveTexture(GL_TEXTURE0);
    gl.BindTexture(GL_TEXTURE_2D, font_texture);
    gl.BindVertexArray(text_vao);
    upload(vbo_text, text_capacity, text_vertices);
    gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(text_vertices.size() / 9));
    gl.Disable(GL_BLEND);
  }
  gl.BindVertexArray(0);
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
}

Result<Renderer> Renderer::create(GetProcAddressFn get_proc, const RendererSettings& settings) {
  auto impl = std::make_unique<Impl>();
  if (Status s = detail::load_gl(get_proc, impl->gl); !s) {
    impl->gl = GlApi{};
    return s.error();
  }
  if (Status s = impl->init(settings); !s) {
    return s.error();
  }
  return Renderer(std::move(impl));
}

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Renderer::~Renderer() = default;

Status Renderer::set_face(const face::FaceModel& face) {
  return impl_->set_face(face);
}

Status Renderer::draw(std::span<const float> positions, std::span<const float> normals,
                      const DrawOptions& options, const Target& target) {
  return impl_->draw(positions, normals, options, target);
}

Box Renderer::face_box() const {
  return impl_->box;
}
std::string Renderer::gl_description() const {
  return detail::gl_description(impl_->gl);
}

Result<Image> render_still(const face::FaceModel& face, std::span<const float> positions,
                           const DrawOptions& options, int width, int height) {
  auto context = OffscreenContext::create(width, height);
  if (!context) {
    return context.error();
  }
  auto renderer = Renderer::create(context->get_proc_address());
  if (!renderer) {
    return renderer.error();
  }
  if (Status s = renderer->set_face(face); !s) {
    return s.error();
  }
  if (Status s = renderer->draw(positions, {}, options, context->target()); !s) {
    return s.error();
  }
  return context->read_image();
}

}  // namespace m4face::render
