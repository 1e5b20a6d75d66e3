#include "gl_api.h"

namespace m4face::render::detail {

Status load_gl(GetProcAddressFn get_proc, GlApi& gl) {
  if (get_proc == nullptr) {
    return make_error(ErrorKind::kUsage, "no get-proc-address function for the GL context");
  }
  gl = GlApi{};
#define M4FACE_GL_LOAD(name)                                                             \
  gl.name = reinterpret_cast<decltype(gl.name)>(get_proc("gl" #name));                   \
  if (gl.name == nullptr) {                                                              \
    return make_error(ErrorKind::kUnsupported,                                           \
                      "the GL context does not provide gl" #name " (needs OpenGL 3.3)"); \
  }
  M4FACE_GL_FUNCTIONS(M4FACE_GL_LOAD)
#undef M4FACE_GL_LOAD
  if (gl.GetString(GL_VERSION) == nullptr) {
    return make_error(ErrorKind::kUnsupported,
                      "glGetString(GL_VERSION) returned null: no GL context is current, or "
                      "the GL dispatch does not know it (is libGL linked into an OSMesa "
                      "program?)");
  }
  return {};
}

std::string gl_description(const GlApi& gl) {
  auto str = [&](GLenum e) {
    const GLubyte* s = gl.GetString(e);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  return str(GL_VERSION) + " / " + str(GL_RENDERER);
}

}  // namespace m4face::render::detail
