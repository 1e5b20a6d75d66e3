#include "m4face/render/offscreen.h"

#include <dlfcn.h>
#include <malloc.h>

#define EGL_NO_X11 1
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <string>
#include <utility>

#include "gl_api.h"

namespace m4face::render {
namespace {

// The few OSMesa declarations used, with the values of <GL/osmesa.h> (Mesa 22.3). That
// header includes <GL/gl.h>, which cannot be mixed with glcorearb.h in one file.
using OSMesaContext = struct osmesa_context*;
using OsmesaProc = void (*)();
constexpr int kOsmesaFormat = 0x22, kOsmesaDepthBits = 0x30, kOsmesaStencilBits = 0x31,
              kOsmesaProfile = 0x33, kOsmesaCoreProfile = 0x34, kOsmesaMajor = 0x36,
              kOsmesaMinor = 0x37, kOsmesaRgba = 0x1908 /* GL_RGBA */;

struct OsmesaLib {
  OSMesaContext (*create_context_attribs)(const int*, OSMesaContext) = nullptr;
  GLboolean (*make_current)(OSMesaContext, void*, GLenum, GLsizei, GLsizei) = nullptr;
  void (*destroy_context)(OSMesaContext) = nullptr;
  OsmesaProc (*get_proc_address)(const char*) = nullptr;
  std::string error;
};

struct EglLib {
  PFNEGLGETPROCADDRESSPROC get_proc_address = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display = nullptr;
  PFNEGLINITIALIZEPROC initialize = nullptr;
  PFNEGLBINDAPIPROC bind_api = nullptr;
  PFNEGLCHOOSECONFIGPROC choose_config = nullptr;
  PFNEGLCREATECONTEXTPROC create_context = nullptr;
  PFNEGLMAKECURRENTPROC make_current = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroy_context = nullptr;
  PFNEGLGETERRORPROC get_error = nullptr;
  std::string error;
};

template <class F>
bool load_symbol(void* lib, const char* name, F& f) {
  f = reinterpret_cast<F>(dlsym(lib, name));
  return f != nullptr;
}

// Loaded once per process and never unloaded: Mesa does not survive dlclose well.
const OsmesaLib& osmesa_lib() {
  static OsmesaLib lib;
  static std::once_flag once;
  std::call_once(once, [] {
    void* h = dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) {
      lib.error = std::string("cannot load libOSMesa.so.8 (Debian: libosmesa6): ") + dlerror();
      return;
    }
    if (!load_symbol(h, "OSMesaCreateContextAttribs", lib.create_context_attribs) ||
        !load_symbol(h, "OSMesaMakeCurrent", lib.make_current) ||
        !load_symbol(h, "OSMesaDestroyContext", lib.destroy_context) ||
        !load_symbol(h, "OSMesaGetProcAddress", lib.get_proc_address)) {
      lib = OsmesaLib{};
      lib.error = "libOSMesa.so.8 lacks OSMesaCreateContextAttribs or another entry point";
    }
  });
  return lib;
}

const EglLib& egl_lib() {
  static EglLib lib;
  static std::once_flag once;
  std::call_once(once, [] {
    void* h = dlopen("libEGL.so.1", RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) {
      lib.error = std::string("cannot load libEGL.so.1 (Debian: libegl1): ") + dlerror();
      return;
    }
    if (!load_symbol(h, "eglGetProcAddress", lib.get_proc_address) ||
        !load_symbol(h, "eglInitialize", lib.initialize) ||
        !load_symbol(h, "eglBindAPI", lib.bind_api) ||
        !load_symbol(h, "eglChooseConfig", lib.choose_config) ||
        !load_symbol(h, "eglCreateContext", lib.create_context) ||
        !load_symbol(h, "eglMakeCurrent", lib.make_current) ||
        !load_symbol(h, "eglDestroyContext", lib.destroy_context) ||
        !load_symbol(h, "eglGetError", lib.get_error)) {
      lib = EglLib{};
      lib.error = "libEGL.so.1 lacks a core EGL 1.4 entry point";
      return;
    }
    lib.get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        lib.get_proc_address("eglGetPlatformDisplayEXT"));
    if (lib.get_platform_display == nullptr) {
      lib = EglLib{};
      lib.error = "libEGL.so.1 lacks eglGetPlatformDisplayEXT";
    }
  });
  return lib;
}

void* osmesa_get_proc(const char* name) {
  return reinterpret_cast<void*>(osmesa_lib().get_proc_address(name));
}
void* egl_get_proc(const char* name) {
  return reinterpret_cast<void*>(egl_lib().get_proc_address(name));
}

Error unsupported(std::string message) {
  return make_error(ErrorKind::kUnsupported, std::move(message));
}

}  // namespace

struct OffscreenContext::Impl {
  OffscreenBackend backend = OffscreenBackend::kOsMesa;
  int width = 0, height = 0;
  OSMesaContext osmesa = nullptr;
  uint8_t osmesa_buffer[4] = {};  // OSMesa wants a default colour buffer; frames go to fbo
  EGLDisplay egl_display = EGL_NO_DISPLAY;
  EGLContext egl_context = EGL_NO_CONTEXT;
  detail::GlApi gl;
  GLuint fbo = 0, color = 0, depth = 0;

  ~Impl() {
    if (osmesa == nullptr && egl_context == EGL_NO_CONTEXT) {
      return;
    }
    if (fbo != 0 && make_current().ok()) {
      gl.DeleteFramebuffers(1, &fbo);
      gl.DeleteRenderbuffers(1, &color);
      gl.DeleteRenderbuffers(1, &depth);
    }
    if (osmesa != nullptr) {
      osmesa_lib().destroy_context(osmesa);
    }
    if (egl_context != EGL_NO_CONTEXT) {
      egl_lib().make_current(egl_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      egl_lib().destroy_context(egl_display, egl_context);
    }
  }

  Status make_current() {
    if (backend == OffscreenBackend::kOsMesa) {
      if (!osmesa_lib().make_current(osmesa, osmesa_buffer, GL_UNSIGNED_BYTE, 1, 1)) {
        return unsupported("OSMesaMakeCurrent failed");
      }
    } else if (!egl_lib().make_current(egl_display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_context)) {
      return unsupported("eglMakeCurrent failed (EGL error " +
                         std::to_string(egl_lib().get_error()) + ")");
    }
    return {};
  }

  Status create_osmesa() {
    const OsmesaLib& lib = osmesa_lib();
    if (!lib.error.empty()) {
      return unsupported(lib.error);
    }
    const int attribs[] = {kOsmesaFormat,
                           kOsmesaRgba,
                           kOsmesaDepthBits,
                           24,
                           kOsmesaStencilBits,
                           0,
                           kOsmesaProfile,
                           kOsmesaCoreProfile,
                           kOsmesaMajor,
                           3,
                           kOsmesaMinor,
                           3,
                           0};
    osmesa = lib.create_context_attribs(attribs, nullptr);
    if (osmesa == nullptr) {
      return unsupported("OSMesaCreateContextAttribs failed for an OpenGL 3.3 core context");
    }
    return make_current();
  }

  Status create_egl() {
    const EglLib& lib = egl_lib();
    if (!lib.error.empty()) {
      return unsupported(lib.error);
    }
    egl_display =
        lib.get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (egl_display == EGL_NO_DISPLAY || !lib.initialize(egl_display, &major, &minor)) {
      return unsupported("EGL: no surfaceless Mesa display (EGL error " +
                         std::to_string(lib.get_error()) + ")");
    }
    if (!lib.bind_api(EGL_OPENGL_API)) {
      return unsupported("EGL: eglBindAPI(EGL_OPENGL_API) failed");
    }
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, 0, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                     EGL_NONE};
    EGLConfig config = nullptr;
    EGLint n = 0;
    if (!lib.choose_config(egl_display, config_attribs, &config, 1, &n) || n < 1) {
      return unsupported("EGL: no config for a surfaceless OpenGL context");
    }
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      3,
                                      EGL_CONTEXT_MINOR_VERSION,
                                      3,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
    egl_context = lib.create_context(egl_display, config, EGL_NO_CONTEXT, context_attribs);
    if (egl_context == EGL_NO_CONTEXT) {
      return unsupported("EGL: eglCreateContext failed for OpenGL 3.3 core (EGL error " +
                         std::to_string(lib.get_error()) + ")");
    }
    return make_current();
  }

  Status create_framebuffer() {
    gl.GenFramebuffers(1, &fbo);
    gl.GenRenderbuffers(1, &color);
    gl.BindRenderbuffer(GL_RENDERBUFFER, color);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    gl.GenRenderbuffers(1, &depth);
    gl.BindRenderbuffer(GL_RENDERBUFFER, depth);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    const GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    if (status != GL_FRAMEBUFFER_COMPLETE || gl.GetError() != GL_NO_ERROR) {
      return unsupported("cannot create a " + std::to_string(width) + "x" + std::to_string(height) +
                         " RGBA8 framebuffer with a depth buffer");
    }
    return {};
  }
};

void preload_offscreen_library() {
  if (!osmesa_lib().error.empty()) {
    (void)egl_lib();
  }
}

void tune_process_for_offscreen_frames(int raster_threads) {
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  setenv("LP_NUM_THREADS", std::to_string(std::max(raster_threads, 0)).c_str(), 0);
}

Result<OffscreenContext> OffscreenContext::create(int width, int height, OffscreenBackend backend) {
  if (width < 1 || height < 1 || width > kMaxOffscreenSide || height > kMaxOffscreenSide) {
    return make_error(ErrorKind::kUsage, "offscreen size " + std::to_string(width) + "x" +
                                             std::to_string(height) + " is outside 1x1.." +
                                             std::to_string(kMaxOffscreenSide) + "x" +
                                             std::to_string(kMaxOffscreenSide));
  }
  if (backend == OffscreenBackend::kAuto) {
    backend = osmesa_lib().error.empty() ? OffscreenBackend::kOsMesa : OffscreenBackend::kEgl;
  }
  auto impl = std::make_unique<Impl>();
  impl->backend = backend;
  impl->width = width;
  impl->height = height;
  Status made = backend == OffscreenBackend::kOsMesa ? impl->create_osmesa() : impl->create_egl();
  if (!made) {
    return made.error();
  }
  GetProcAddressFn get_proc = backend == OffscreenBackend::kOsMesa ? osmesa_get_proc : egl_get_proc;
  if (Status s = detail::load_gl(get_proc, impl->gl); !s) {
    return s.error();
  }
  if (Status s = impl->create_framebuffer(); !s) {
    return s.error();
  }
  return OffscreenContext(std::move(impl));
}

OffscreenContext::OffscreenContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OffscreenContext::OffscreenContext(OffscreenContext&&) noexcept = default;
OffscreenContext& OffscreenContext::operator=(OffscreenContext&&) noexcept = default;
OffscreenContext::~OffscreenContext() = default;

Status OffscreenContext::make_current() {
  return impl_->make_current();
}

Status OffscreenContext::release_current() {
  if (impl_->backend == OffscreenBackend::kOsMesa) {
    if (!osmesa_lib().make_current(nullptr, nullptr, 0, 0, 0)) {
      return unsupported("OSMesaMakeCurrent(NULL) failed");
    }
  } else if (!egl_lib().make_current(impl_->egl_display, EGL_NO_SURFACE, EGL_NO_SURFACE,
                                     EGL_NO_CONTEXT)) {
    return unsupported("eglMakeCurrent(EGL_NO_CONTEXT) failed (EGL error " +
                       std::to_string(egl_lib().get_error()) + ")");
  }
  return {};
}

GetProcAddressFn OffscreenContext::get_proc_address() const {
  return impl_->backend == OffscreenBackend::kOsMesa ? osmesa_get_proc : egl_get_proc;
}

Target OffscreenContext::target() const {
  return Target{impl_->fbo, impl_->width, impl_->height, true, true};
}
int OffscreenContext::width() const {
  return impl_->width;
}
int OffscreenContext::height() const {
  return impl_->height;
}
const char* OffscreenContext::backend_name() const {
  return impl_->backend == OffscreenBackend::kOsMesa ? "osmesa" : "egl";
}
std::string OffscreenContext::gl_description() const {
  return detail::gl_description(impl_->gl);
}

Status OffscreenContext::read_pixels(std::span<uint8_t> rgba) {
  const size_t need = static_cast<size_t>(impl_->width) * impl_->height * 4;
  if (rgba.size() != need) {
    return make_error(ErrorKind::kUsage, "read_pixels: buffer has " + std::to_string(rgba.size()) +
                                             " bytes, expected " + std::to_string(need));
  }
  const detail::GlApi& gl = impl_->gl;
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, impl_->fbo);
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, impl_->width, impl_->height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  if (GLenum e = gl.GetError(); e != GL_NO_ERROR) {
    return make_error(ErrorKind::kInvalid,
                      "glReadPixels failed (GL error " + std::to_string(e) + ")");
  }
  return {};
}

Result<Image> OffscreenContext::read_image() {
  Image image(impl_->width, impl_->height);
  if (Status s = read_pixels(image.rgba); !s) {
    return s.error();
  }
  return image;
}

}  // namespace m4face::render
