#include "m4face/render/overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <utility>

// Debian's libstb-dev: the implementation is compiled here (a system header, so its own
// warnings stay quiet), nothing is linked.
#define STB_TRUETYPE_IMPLEMENTATION
#define STBTT_STATIC
#include <stb/stb_truetype.h>

#include "font5x7.h"
#include "gl_api.h"
#include "m4face/render/window.h"
#include "shaders.h"

#ifndef M4FACE_OVERLAY_FONT
#define M4FACE_OVERLAY_FONT "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"
#endif

namespace m4face::render {

// --- layout -------------------------------------------------------------------------------

OverlayLayout overlay_layout(int width, int height, int help_lines) {
  OverlayLayout l;
  const float w = static_cast<float>(std::max(width, 1));
  const float h = static_cast<float>(std::max(height, 1));
  l.font_px = std::clamp(static_cast<int>(std::lround(h / 32.0f)), 11, 28);
  const float f = static_cast<float>(l.font_px);
  l.margin = std::round(0.6f * f);
  const float line = std::round(1.25f * f);
  const float bar_h = std::max(4.0f, std::round(0.4f * f));
  const float panel_h = l.margin + line + 0.5f * l.margin + bar_h + l.margin;
  l.panel = {0, h - panel_h, w, h};
  l.text = {l.margin, l.panel.y0 + l.margin, w - l.margin, l.panel.y0 + l.margin + line};
  l.bar = {l.margin, h - l.margin - bar_h, w - l.margin, h - l.margin};
  l.bar_hit = {0, l.bar.y0 - l.margin, w, h};
  const float box_h = std::min(h - 2 * l.margin, 2 * l.margin + line * float(help_lines));
  const float box_w = std::min(w - 2 * l.margin, std::max(20.0f * f, 0.6f * w));
  l.help_box = {std::round(0.5f * (w - box_w)), std::round(0.5f * (h - box_h)),
                std::round(0.5f * (w + box_w)), std::round(0.5f * (h + box_h))};
  return l;
}

int64_t frame_at_x(const OverlayLayout& layout, double x, int64_t frames) {
  if (frames < 1) return 0;
  const double span = layout.bar.width();
  const double t = span > 0 ? std::clamp((x - layout.bar.x0) / span, 0.0, 1.0) : 0.0;
  return std::clamp<int64_t>(std::llround(t * double(frames - 1)), 0, frames - 1);
}

float bar_fraction(int64_t frame, int64_t frames) {
  if (frames < 2) return frames == 1 ? 1.0f : 0.0f;
  return static_cast<float>(std::clamp<double>(double(frame) / double(frames - 1), 0.0, 1.0));
}

// --- status text --------------------------------------------------------------------------

void format_media_time(double seconds, std::string& out) {
  if (!(seconds > 0)) seconds = 0;
  const auto centis = static_cast<int64_t>(std::min(seconds, 3.6e8) * 100 + 0.5);
  const int64_t cs = centis % 100, s = centis / 100 % 60, m = centis / 6000 % 60,
                hours = centis / 360000;
  char buf[48];
  if (hours > 0) {
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld.%02lld", static_cast<long long>(hours),
                  static_cast<long long>(m), static_cast<long long>(s), static_cast<long long>(cs));
  } else {
    std::snprintf(buf, sizeof buf, "%lld:%02lld.%02lld", static_cast<long long>(m),
                  static_cast<long long>(s), static_cast<long long>(cs));
  }
  out.append(buf);
}

void format_status_line(const PlayerStatus& st, std::string& out) {
  out.clear();
  format_media_time(st.time_s, out);
  out.append(" / ");
  format_media_time(st.duration_s, out);
  char buf[96];
  const long long total = std::max<int64_t>(st.frames, 0);
  const long long shown = total > 0 ? std::clamp<int64_t>(st.frame, 0, total - 1) + 1 : 0;
  std::snprintf(buf, sizeof buf, "   frame %lld/%lld   ", shown, total);
  out.append(buf);
  if (st.draw_fps > 0 && std::isfinite(st.draw_fps)) {
    std::snprintf(buf, sizeof buf, "%.1f fps", std::min(st.draw_fps, 9999.0));
    out.append(buf);
  } else {
    out.append("-- fps");
  }
  out.append(st.paused ? "   paused" : "   playing");
  out.append(st.looping ? "   loop on" : "   loop off");
}

// --- keys ---------------------------------------------------------------------------------

namespace {

constexpr int kKeyComma = 44, kKeyPeriod = 46;  // GLFW_KEY_COMMA, GLFW_KEY_PERIOD

constexpr KeyBinding kBindings[] = {
    {kKeySpace, -1, 0, PlayerAction::kPlayPause, "Space", "play / pause"},
    {kKeyLeft, 0, 0, PlayerAction::kSeekBack, "Left", "back 2 s"},
    {kKeyRight, 0, 0, PlayerAction::kSeekForward, "Right", "forward 2 s"},
    {kKeyLeft, 1, 0, PlayerAction::kSeekBackFar, "Shift+Left", "back 10 s"},
    {kKeyRight, 1, 0, PlayerAction::kSeekForwardFar, "Shift+Right", "forward 10 s"},
    {kKeyComma, -1, 0, PlayerAction::kFrameBack, ", (comma)", "one frame back (pauses)"},
    {kKeyPeriod, -1, 0, PlayerAction::kFrameForward, ". (period)", "one frame forward (pauses)"},
    {kKeyHome, -1, 0, PlayerAction::kToStart, "Home", "to the start"},
    {kKeyEnd, -1, 0, PlayerAction::kToEnd, "End", "to the last frame"},
    {'L', -1, 0, PlayerAction::kToggleLoop, "L", "looping on / off"},
    {'R', -1, 0, PlayerAction::kResetCamera, "R", "reset the camera"},
    {'H', -1, 0, PlayerAction::kToggleOverlay, "H", "hide / show this overlay"},
    {0, -1, U'?', PlayerAction::kToggleHelp, "?", "this key help"},
    {'Q', -1, 0, PlayerAction::kQuit, "Q", "quit"},
    {kKeyEscape, -1, 0, PlayerAction::kQuit, "Esc", "quit"},
};

}  // namespace

std::span<const KeyBinding> player_key_bindings() {
  return kBindings;
}

std::optional<PlayerAction> action_for_key(int key, int mods) {
  const int shift = (mods & 1) ? 1 : 0;
  for (const KeyBinding& b : kBindings) {
    if (b.key != 0 && b.key == key && (b.shift < 0 || b.shift == shift)) return b.action;
  }
  return std::nullopt;
}

std::optional<PlayerAction> action_for_char(char32_t typed) {
  for (const KeyBinding& b : kBindings) {
    if (b.key == 0 && b.typed == typed) return b.action;
  }
  return std::nullopt;
}

std::vector<HelpLine> key_help_lines() {
  std::vector<HelpLine> lines;
  lines.push_back({"Keys", ""});
  for (size_t i = 0; i < std::size(kBindings); ++i) {
    const KeyBinding& b = kBindings[i];
    if (i > 0 && kBindings[i - 1].action == b.action) {
      lines.back().keys += ", " + std::string(b.keys);
      continue;
    }
    lines.push_back({std::string(b.keys), std::string(b.what)});
  }
  lines.push_back({"Drag", "orbit the camera"});
  lines.push_back({"Wheel", "zoom"});
  lines.push_back({"Click, drag bar", "seek"});
  return lines;
}

// --- fonts --------------------------------------------------------------------------------

const OverlayFont::Glyph& OverlayFont::glyph(char c) const {
  const int i = static_cast<unsigned char>(c);
  return glyphs[static_cast<size_t>((i >= 32 && i <= 126 ? i : '?') - 32)];
}

float OverlayFont::text_width(std::string_view text) const {
  float w = 0;
  for (char c : text) w += glyph(c).advance;
  return w;
}

std::string_view overlay_font_path() {
  return M4FACE_OVERLAY_FONT;
}

namespace {

// Two fully covered rows under the glyphs, for filled rectangles.
void add_solid_rows(OverlayFont& f) {
  f.atlas.resize(f.atlas.size() + size_t(f.atlas_width) * 2, 255);
  f.atlas_height += 2;
  f.solid_s = 0.5f / float(f.atlas_width);
  f.solid_t = (float(f.atlas_height) - 1.0f) / float(f.atlas_height);
}

}  // namespace

Result<OverlayFont> truetype_overlay_font(const std::string& path, int px) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorKind::kIo, "cannot read the overlay font " + path);
  const std::vector<unsigned char> data{std::istreambuf_iterator<char>(in),
                                        std::istreambuf_iterator<char>()};
  stbtt_fontinfo info;
  if (data.size() < 12 || stbtt_GetNumberOfFonts(data.data()) < 1 ||
      !stbtt_InitFont(&info, data.data(), stbtt_GetFontOffsetForIndex(data.data(), 0))) {
    return make_error(ErrorKind::kInvalid, path + " is not a TrueType font stb_truetype reads");
  }
  px = std::clamp(px, 6, 96);
  OverlayFont f;
  f.truetype = true;
  std::array<stbtt_bakedchar, 95> baked{};
  for (int side = 256; side <= 2048; side *= 2) {
    f.atlas_width = side;
    f.atlas_height = side / 2;
    f.atlas.assign(size_t(f.atlas_width) * size_t(f.atlas_height), 0);
    if (stbtt_BakeFontBitmap(data.data(), 0, float(px), f.atlas.data(), f.atlas_width,
                             f.atlas_height, 32, 95, baked.data()) > 0) {
      break;
    }
    if (side == 2048) return make_error(ErrorKind::kInvalid, path + ": glyphs do not fit");
  }
  const float scale = stbtt_ScaleForPixelHeight(&info, float(px));
  int ascent = 0, descent = 0, gap = 0;
  stbtt_GetFontVMetrics(&info, &ascent, &descent, &gap);
  f.ascent = std::round(float(ascent) * scale);
  f.line_height = std::round(float(ascent - descent + gap) * scale);
  for (int c = 0; c < 95; ++c) {
    const stbtt_bakedchar& b = baked[size_t(c)];
    OverlayFont::Glyph& g = f.glyphs[size_t(c)];
    g.x0 = b.xoff;
    g.y0 = b.yoff;
    g.x1 = b.xoff + float(b.x1 - b.x0);
    g.y1 = b.yoff + float(b.y1 - b.y0);
    g.s0 = float(b.x0) / float(f.atlas_width);
    g.s1 = float(b.x1) / float(f.atlas_width);
    g.t0 = float(b.y0);  // rows: made relative once the solid rows are added
    g.t1 = float(b.y1);
    g.advance = std::round(b.xadvance);
  }
  add_solid_rows(f);
  for (OverlayFont::Glyph& g : f.glyphs) {
    g.t0 /= float(f.atlas_height);
    g.t1 /= float(f.atlas_height);
  }
  return f;
}

OverlayFont bitmap_overlay_font(int px) {
  OverlayFont f;
  const int s = std::max(1, static_cast<int>(std::lround(0.7 * px / detail::kGlyphHeight)));
  const int cw = detail::kGlyphWidth, ch = detail::kGlyphHeight;
  f.atlas_width = 95 * cw;
  f.atlas_height = ch;
  f.atlas.assign(size_t(f.atlas_width) * size_t(f.atlas_height), 0);
  for (int c = 0; c < 95; ++c) {
    const detail::Glyph& g = detail::glyph(static_cast<char>(c + 32));
    for (int y = 0; y < ch; ++y)
      for (int x = 0; x < cw; ++x)
        if ((g.rows[y] >> (cw - 1 - x)) & 1)
          f.atlas[size_t(y) * size_t(f.atlas_width) + size_t(c * cw + x)] = 255;
  }
  add_solid_rows(f);
  f.ascent = float(ch * s + s);
  f.line_height = float((ch + 3) * s);
  for (int c = 0; c < 95; ++c) {
    OverlayFont::Glyph& g = f.glyphs[size_t(c)];
    g.x0 = 0;
    g.y0 = -float(ch * s);
    g.x1 = float(cw * s);
    g.y1 = 0;
    g.s0 = float(c * cw) / float(f.atlas_width);
    g.s1 = float(c * cw + cw) / float(f.atlas_width);
    g.t0 = 0;
    g.t1 = float(ch) / float(f.atlas_height);
    g.advance = float((cw + 1) * s);
  }
  return f;
}

// --- drawing ------------------------------------------------------------------------------

namespace {

using detail::GlApi;

constexpr const char* kOverlayVs = R"(#version 330 core
layout(location = 0) in vec2 a_position;  // pixels from the top left
layout(location = 1) in vec2 a_uv;
layout(location = 2) in vec4 a_color;
uniform vec2 u_size;
uniform float u_flip;
out vec2 v_uv;
out vec4 v_color;
void main() {
  gl_Position = vec4(a_position.x / u_size.x * 2.0 - 1.0,
                     (1.0 - a_position.y / u_size.y * 2.0) * u_flip, 0.0, 1.0);
  v_uv = a_uv;
  v_color = a_color;
}
)";

constexpr const char* kOverlayFs = R"(#version 330 core
in vec2 v_uv;
in vec4 v_color;
uniform sampler2D u_atlas;
out vec4 o_color;
void main() { o_color = vec4(v_color.rgb, v_color.a * texture(u_atlas, v_uv).r); }
)";

using Color = std::array<float, 4>;
constexpr Color kPanel{0.0f, 0.0f, 0.0f, 0.55f};
constexpr Color kInk{0.95f, 0.95f, 0.95f, 1.0f};
constexpr Color kDim{0.70f, 0.72f, 0.75f, 1.0f};
constexpr Color kTrack{1.0f, 1.0f, 1.0f, 0.28f};
constexpr Color kFill{1.0f, 0.62f, 0.16f, 1.0f};  // the played part of the bar
constexpr Color kHandle{1.0f, 1.0f, 1.0f, 1.0f};
constexpr Color kHelpBox{0.02f, 0.02f, 0.03f, 0.82f};
constexpr Color kKeyInk{1.0f, 0.78f, 0.45f, 1.0f};

}  // namespace

struct Overlay::Impl {
  GlApi gl;
  GLuint program = 0, vao = 0, vbo = 0, atlas = 0;
  GLint u_size = -1, u_flip = -1, u_atlas = -1;
  OverlayFont font;
  int font_px = 0;
  std::vector<float> vertices;  // x y u v r g b a per vertex
  size_t capacity = 0;          // floats allocated in vbo
  std::string line;
  std::vector<HelpLine> help = key_help_lines();

  ~Impl() {
    if (gl.DeleteProgram == nullptr) return;
    gl.DeleteProgram(program);
    gl.DeleteVertexArrays(1, &vao);
    gl.DeleteBuffers(1, &vbo);
    gl.DeleteTextures(1, &atlas);
  }

  void use_font(int px) {
    if (px == font_px) return;
    font_px = px;
    auto tt = truetype_overlay_font(std::string(overlay_font_path()), px);
    font = tt.ok() ? std::move(*tt) : bitmap_overlay_font(px);
    gl.BindTexture(GL_TEXTURE_2D, atlas);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, font.atlas_width, font.atlas_height, 0, GL_RED,
                  GL_UNSIGNED_BYTE, font.atlas.data());
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  }

  void quad(float x0, float y0, float x1, float y1, float s0, float t0, float s1, float t1,
            const Color& c) {
    const float v[6][4] = {{x0, y0, s0, t0}, {x1, y0, s1, t0}, {x1, y1, s1, t1},
                           {x0, y0, s0, t0}, {x1, y1, s1, t1}, {x0, y1, s0, t1}};
    for (const auto& k : v)
      vertices.insert(vertices.end(), {k[0], k[1], k[2], k[3], c[0], c[1], c[2], c[3]});
  }
  void rect(const Rect& r, const Color& c) {
    quad(r.x0, r.y0, r.x1, r.y1, font.solid_s, font.solid_t, font.solid_s, font.solid_t, c);
  }
  // Text with its top at y; returns the pen's x after it.
  float text(std::string_view s, float x, float y, const Color& c) {
    const float base = std::round(y + font.ascent);
    for (char ch : s) {
      const OverlayFont::Glyph& g = font.glyph(ch);
      if (g.x1 > g.x0)
        quad(x + g.x0, base + g.y0, x + g.x1, base + g.y1, g.s0, g.t0, g.s1, g.t1, c);
      x += g.advance;
    }
    return x;
  }

  void build(const OverlayContent& content, const Target& target) {
    vertices.clear();
    const OverlayLayout l =
        overlay_layout(target.width, target.height, static_cast<int>(help.size()));
    use_font(l.font_px);
    const float text_top = std::round(l.text.y0 + 0.5f * (l.text.height() - font.line_height));
    if (content.show_status) {
      rect(l.panel, kPanel);
      format_status_line(content.status, line);
      text(line, l.text.x0, text_top, kInk);
      const std::string_view hint = "? keys";
      const float hx = l.text.x1 - font.text_width(hint);
      if (hx > l.text.x0 + font.text_width(line) + l.margin) text(hint, hx, text_top, kDim);
      rect(l.bar, kTrack);
      const float frac = bar_fraction(content.status.frame, content.status.frames);
      const float xf = std::round(l.bar.x0 + frac * l.bar.width());
      rect({l.bar.x0, l.bar.y0, xf, l.bar.y1}, kFill);
      const float hw = std::max(2.0f, std::round(0.5f * l.bar.height()));
      rect({xf - hw, l.bar.y0 - hw, xf + hw, l.bar.y1 + hw}, kHandle);
    }
    if (content.show_help) {
      rect(l.help_box, kHelpBox);
      const float step = std::round(1.25f * float(l.font_px));
      float key_w = 0;
      for (const HelpLine& h : help) key_w = std::max(key_w, font.text_width(h.keys));
      float y = l.help_box.y0 + l.margin;
      for (size_t i = 0; i < help.size() && y + step <= l.help_box.y1; ++i) {
        const float x = l.help_box.x0 + l.margin;
        text(help[i].keys, x, y, i == 0 ? kInk : kKeyInk);
        text(help[i].what, x + key_w + l.margin, y, kInk);
        y += step;
      }
    }
  }
};

Result<Overlay> Overlay::create(GetProcAddressFn get_proc) {
  auto impl = std::make_unique<Impl>();
  if (Status s = detail::load_gl(get_proc, impl->gl); !s) {
    impl->gl = GlApi{};
    return s.error();
  }
  const GlApi& gl = impl->gl;
  auto program = detail::compile_program(gl, "overlay", kOverlayVs, kOverlayFs);
  if (!program) {
    return program.error();
  }
  impl->program = *program;
  impl->u_size = gl.GetUniformLocation(impl->program, "u_size");
  impl->u_flip = gl.GetUniformLocation(impl->program, "u_flip");
  impl->u_atlas = gl.GetUniformLocation(impl->program, "u_atlas");
  gl.GenVertexArrays(1, &impl->vao);
  gl.GenBuffers(1, &impl->vbo);
  gl.GenTextures(1, &impl->atlas);
  gl.BindVertexArray(impl->vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, impl->vbo);
  const GLsizei stride = 8 * sizeof(float);
  gl.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, stride, nullptr);
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<void*>(2 * sizeof(float)));
  gl.EnableVertexAttribArray(1);
  gl.VertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<void*>(4 * sizeof(float)));
  gl.EnableVertexAttribArray(2);
  gl.BindVertexArray(0);
  if (GLenum e = gl.GetError(); e != GL_NO_ERROR) {
    return make_error(ErrorKind::kInvalid,
                      "overlay setup failed (GL error " + std::to_string(e) + ")");
  }
  return Overlay(std::move(impl));
}

Overlay::Overlay(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Overlay::Overlay(Overlay&&) noexcept = default;
Overlay& Overlay::operator=(Overlay&&) noexcept = default;
Overlay::~Overlay() = default;

bool Overlay::uses_truetype() const {
  return impl_->font.truetype;
}

Status Overlay::draw(const OverlayContent& content, const Target& target) {
  if (target.width < 1 || target.height < 1) {
    return make_error(ErrorKind::kUsage, "overlay target is empty");
  }
  Impl& o = *impl_;
  const GlApi& gl = o.gl;
  o.build(content, target);
  if (o.vertices.empty()) return {};
  gl.BindFramebuffer(GL_FRAMEBUFFER, target.framebuffer);
  gl.Viewport(0, 0, target.width, target.height);
  gl.Disable(GL_DEPTH_TEST);
  gl.Disable(GL_CULL_FACE);
  gl.Enable(GL_BLEND);
  // Colour blends over the picture; destination alpha stays as it is.
  gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);
  gl.UseProgram(o.program);
  gl.Uniform2f(o.u_size, float(target.width), float(target.height));
  gl.Uniform1f(o.u_flip, target.top_row_first ? -1.0f : 1.0f);
  gl.Uniform1i(o.u_atlas, 0);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, o.atlas);
  gl.BindVertexArray(o.vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, o.vbo);
  if (o.vertices.size() > o.capacity) {
    o.capacity = o.vertices.size();
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(o.capacity * sizeof(float)), nullptr,
                  GL_DYNAMIC_DRAW);
  }
  gl.BufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(o.vertices.size() * sizeof(float)),
                   o.vertices.data());
  gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(o.vertices.size() / 8));
  gl.BindVertexArray(0);
  gl.Disable(GL_BLEND);
  gl.Enable(GL_DEPTH_TEST);
  if (GLenum e = gl.GetError(); e != GL_NO_ERROR) {
    return make_error(ErrorKind::kInvalid,
                      "drawing the overlay failed (GL error " + std::to_string(e) + ")");
  }
  return {};
}

}  // namespace m4face::render
