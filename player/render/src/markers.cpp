// Feature-point markers (round points) and their labels (quads of the 5x7 bitmap font
// over a dark box), drawn over the frame after the face; a marker hidden by the surface
// is left out whole, label included (DrawOptions::hide_occluded_markers).
#include <algorithm>
#include <cmath>
#include <vector>

#include "font5x7.h"
#include "renderer_impl.h"

namespace m4face::render {
namespace {

constexpr int kFontCells = detail::kLastGlyph - detail::kFirstGlyph + 2;  // + a solid cell
constexpr int kSolidCell = kFontCells - 1;

}  // namespace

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

// The bitmap font of the labels as a one-channel atlas (font5x7.h), a solid cell last.
void Renderer::Impl::init_font_texture() {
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
}

// The marker and label shaders, compiled for the first frame with markers: `m4face
// render` draws none, and llvmpipe spends milliseconds on every program.
Status Renderer::Impl::ensure_marker_programs() {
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

}  // namespace m4face::render
