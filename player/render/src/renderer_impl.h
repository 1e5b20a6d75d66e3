// Internals of the renderer shared by its files (not a public header):
//  - renderer.cpp: setup and release, the frame's draw (background, parts, then markers);
//  - shaders.cpp (shaders.h): the GLSL sources and their compilation;
//  - upload.cpp: the face's mesh and textures into GL buffers (set_face);
//  - markers.cpp: feature-point markers and their labels, the label font;
//  - normals.cpp: the renderer's smooth normals (face::smooth_normals, welded).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "camera_math.h"
#include "gl_api.h"
#include "m4face/render/renderer.h"
#include "shaders.h"

namespace m4face::render {
namespace detail {

// A GL error as an Error: "`what` failed (GL error N)".
Error gl_failure(const std::string& what, GLenum code);

struct MeshProgram {
  GLuint program = 0;
  GLint u_view = -1, u_proj = -1, u_part_color = -1, u_texture = -1, u_material = -1;
};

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

}  // namespace detail

// Used unqualified by the renderer's files (they were one file's anonymous namespace).
using detail::compile_program;
using detail::gl_failure;
using detail::GlApi;
using detail::kAttrColor;
using detail::kAttrNormal;
using detail::kAttrPosition;
using detail::kAttrUv;
using detail::kBackgroundFs;
using detail::kBackgroundVs;
using detail::kMarkerFs;
using detail::kMarkerVs;
using detail::kMeshFs;
using detail::kMeshVs;
using detail::kTextFs;
using detail::kTextVs;
using detail::MeshProgram;
using detail::PartDraw;

struct Renderer::Impl {
  GlApi gl;
  // The mesh shader with and without the texture lookup, matte and glossy, lit on both
  // sides or (a part whose back faces are culled) on the front only (kMeshVs), indexed by
  // mesh_program_index.
  std::array<MeshProgram, 8> mesh_programs;
  static constexpr size_t mesh_program_index(bool textured, bool glossy, bool front_only) {
    return size_t{textured} | size_t{glossy} << 1 | size_t{front_only} << 2;
  }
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
  bool vertex_reuse_order = true;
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

  void release();
  Status init(const RendererSettings& settings);
  Status ensure_msaa(int w, int h);
  // Draws options.background_image over the whole frame (compiling its program and
  // uploading the picture when needed); depth is left untouched.
  Status draw_background(const Image& image, const Target& target);
  Status draw(std::span<const float> positions, std::span<const float> normals,
              const DrawOptions& options, const Target& target);

  // upload.cpp
  Status set_face(const face::FaceModel& face);
  GLuint make_texture(int w, int h, const uint8_t* rgba, bool mipmaps);

  // markers.cpp
  void init_font_texture();
  Status ensure_marker_programs();
  void draw_markers(const DrawOptions& options, const detail::CameraMatrices& cam,
                    const Target& target, std::span<const float> positions);
};

}  // namespace m4face::render
