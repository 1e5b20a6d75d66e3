#include "shaders.h"

#include <string>

namespace m4face::render::detail {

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
// Compiled eight times, after "#version 330 core" and the defines TEXTURED (the part has a
// texture), GLOSSY (per-pixel highlight) and FRONT_ONLY (the part's back faces are culled,
// so only the front side is lit and interpolated: half the lighting per vertex and fewer
// varyings for llvmpipe to set up per triangle and interpolate per pixel; the colours are
// the same as the two-sided program's on a front face), into vertex and fragment shader
// alike. A matte untextured part (skin, hair) is lit wholly per vertex: two colours, one
// per side (one with FRONT_ONLY), are all the fragment shader reads.
extern const char* const kMeshVs = R"(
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
#ifndef FRONT_ONLY
out vec3 v_light_back;
#endif
#endif
#ifdef TEXTURED
out vec2 v_uv;
#endif
#ifdef GLOSSY
out vec3 v_position;
out vec3 v_normal;
#elif defined(FRONT_ONLY)
out float v_spec_front;  // the broad per-vertex highlight of matte parts
#else
out vec2 v_spec;  // the broad per-vertex highlight of matte parts: front and back side
#endif
#if !defined(TEXTURED) && !defined(GLOSSY)
out vec3 v_front;  // the lit colour (linear light) of each side
#ifndef FRONT_ONLY
out vec3 v_back;
#endif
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
#ifndef FRONT_ONLY
  vec3 light_back = diffuse(-n, to_eye);
#endif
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
  // Faded with the vertex colour as the glossy parts' highlight is (full from 0.8 up): a
  // dark vertex colour stands for light the surface is hidden from (the mouth's inside; its
  // sheen alone read as a grey wall over the tongue when the jaw opened wide).
  float seen = min(1.25 * max(a_color.r, max(a_color.g, a_color.b)), 1.0);
  vec2 spec =
      vec2(nk > 0.0 ? s2.x : 0.0, nk < 0.0 ? s2.y : 0.0) * (0.5 * u_material.x * seen);
#endif
#if defined(TEXTURED) || defined(GLOSSY)
  v_color = a_color;
  v_light_front = light_front;
#ifndef FRONT_ONLY
  v_light_back = light_back;
#endif
#endif
#ifdef TEXTURED
  v_uv = a_uv;
#endif
#if !defined(GLOSSY) && defined(FRONT_ONLY)
  v_spec_front = spec.x;
#elif !defined(GLOSSY)
  v_spec = spec;
#endif
#if !defined(TEXTURED) && !defined(GLOSSY)
  vec3 albedo = a_color.rgb * u_part_color.rgb;
  vec3 a = albedo * albedo;
  v_front = a * light_front + spec.x * kKeyColor;
#ifndef FRONT_ONLY
  v_back = a * light_back + spec.y * kKeyColor;
#endif
#endif
  gl_Position = u_proj * p;
}
)";

extern const char* const kMeshFs = R"(
#if defined(TEXTURED) || defined(GLOSSY)
in vec4 v_color;
in vec3 v_light_front;
#ifndef FRONT_ONLY
in vec3 v_light_back;
#endif
#endif
#ifdef TEXTURED
in vec2 v_uv;
#endif
#ifdef GLOSSY
in vec3 v_position;
in vec3 v_normal;
#elif defined(FRONT_ONLY)
in float v_spec_front;
#else
in vec2 v_spec;
#endif
#if !defined(TEXTURED) && !defined(GLOSSY)
in vec3 v_front;
#ifndef FRONT_ONLY
in vec3 v_back;
#endif
#endif
// SIDE(front value, back value): what the side being drawn sees.
#ifdef FRONT_ONLY
#define SIDE(f, b) (f)
#else
#define SIDE(f, b) (front ? (f) : (b))
#endif
uniform sampler2D u_texture;
uniform vec4 u_part_color;
uniform vec4 u_material;
out vec4 o_color;
const vec3 kKeyDir = vec3(-0.70, 0.45, 0.55);
const vec3 kKeyColor = vec3(1.10, 1.03, 0.94);
void main() {
#ifdef FRONT_ONLY
  const bool front = true;  // the back faces are culled
#else
  bool front = gl_FrontFacing;
#endif
#if !defined(TEXTURED) && !defined(GLOSSY)
  vec3 c = SIDE(v_front, v_back);
#else
  vec3 light = SIDE(v_light_front, v_light_back);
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
  // A vertex colour darker than white stands for light the part is hidden from (the back
  // teeth in the cheeks' shadow): the highlight fades with it (full from 0.8 up; a clear
  // cornea is white).
  float seen = min(1.25 * max(v_color.r, max(v_color.g, v_color.b)), 1.0);
  float ks = dot(n, key) > 0.0 ? lobe * u_material.x * seen : 0.0;
#else
#ifdef FRONT_ONLY
  float ks = v_spec_front;
#else
  float ks = front ? v_spec.x : v_spec.y;
#endif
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

extern const char* const kBackgroundVs = R"(#version 330 core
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

extern const char* const kBackgroundFs = R"(#version 330 core
in vec2 v_uv;
uniform sampler2D u_image;
out vec4 o_color;
void main() { o_color = vec4(texture(u_image, v_uv).rgb, 1.0); }
)";

extern const char* const kMarkerVs = R"(#version 330 core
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

extern const char* const kMarkerFs = R"(#version 330 core
in vec4 v_color;
out vec4 o_color;
void main() {
  vec2 d = gl_PointCoord * 2.0 - 1.0;
  float r2 = dot(d, d);
  if (r2 > 1.0) discard;
  o_color = r2 > 0.5 ? vec4(0.05, 0.05, 0.05, 1.0) : vec4(v_color.rgb, 1.0);
}
)";

extern const char* const kTextVs = R"(#version 330 core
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

extern const char* const kTextFs = R"(#version 330 core
in vec4 v_color;
in vec2 v_uv;
uniform sampler2D u_font;
out vec4 o_color;
void main() { o_color = vec4(v_color.rgb, v_color.a * texture(u_font, v_uv).r); }
)";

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

}  // namespace m4face::render::detail
