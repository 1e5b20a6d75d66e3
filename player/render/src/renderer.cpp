#include "m4face/render/renderer.h"

// The draw orchestration: setup, the frame (background, the face's parts, markers),
// multisampling. The rest of the renderer: renderer_impl.h.
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "camera_math.h"
#include "gl_api.h"
#include "m4face/render/offscreen.h"
#include "renderer_impl.h"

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

namespace detail {

Error gl_failure(const std::string& what, GLenum code) {
  return make_error(ErrorKind::kInvalid, what + " failed (GL error " + std::to_string(code) + ")");
}

}  // namespace detail

void Renderer::Impl::release() {
  if (gl.DeleteProgram == nullptr) {
    return;
  }
  for (const MeshProgram& m : mesh_programs) {
    gl.DeleteProgram(m.program);
  }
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

Status Renderer::Impl::init(const RendererSettings& settings) {
  for (size_t i = 0; i < mesh_programs.size(); ++i) {
    MeshProgram* m = &mesh_programs[i];
    const bool tex = i & mesh_program_index(true, false, false);
    const bool glossy = i & mesh_program_index(false, true, false);
    const bool front_only = i & mesh_program_index(false, false, true);
    const std::string defines =
        std::string("#version 330 core\n") + (tex ? "#define TEXTURED\n" : "") +
        (glossy ? "#define GLOSSY\n" : "") + (front_only ? "#define FRONT_ONLY\n" : "");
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
  init_font_texture();

  GLint max_samples = 1;
  gl.GetIntegerv(GL_MAX_SAMPLES, &max_samples);
  samples = std::clamp(settings.samples, 1, std::max(1, max_samples));
  front_faces_first = settings.front_faces_first;
  vertex_reuse_order = settings.vertex_reuse_order;
  cull_back_faces = settings.cull_back_faces;
  if (GLenum e = gl.GetError(); e != GL_NO_ERROR) {
    return gl_failure("renderer setup", e);
  }
  return {};
}

Status Renderer::Impl::ensure_msaa(int w, int h) {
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

// Draws options.background_image over the whole frame (compiling its program and
// uploading the picture when needed); depth is left untouched.
Status Renderer::Impl::draw_background(const Image& image, const Target& target) {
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

  for (const MeshProgram& m : mesh_programs) {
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
    // Culled: every fragment is a front face's, which the front-only program colours alike.
    const MeshProgram& m = mesh_programs[mesh_program_index(sampled, glossy, p.cull)];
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