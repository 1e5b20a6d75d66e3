// A headless GL context: no display, no window system. The OSMesa backend (llvmpipe) is the
// default; EGL on Mesa's surfaceless platform is the second backend behind the same
// interface (OSMesa is gone from the newest upstream Mesa). Both libraries are opened with
// dlopen at run time, so no program links libGL or libOSMesa (docs/design.md §4).
//
// Typical use (see also render_still in renderer.h):
//   auto ctx = OffscreenContext::create(640, 480);          // current on this thread
//   auto r = Renderer::create(ctx->get_proc_address());
//   r->set_face(face);
//   r->draw(positions, {}, options, ctx->target());
//   ctx->read_pixels(frame_rgba);                           // no allocation
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "m4face/fapu/result.h"
#include "m4face/render/context.h"
#include "m4face/render/image.h"

namespace m4face::render {

enum class OffscreenBackend : uint8_t {
  kAuto,    // OSMesa if libOSMesa.so.8 loads, else EGL surfaceless
  kOsMesa,  // libOSMesa.so.8, OpenGL 3.3 core profile requested
  kEgl,     // libEGL.so.1, EGL_PLATFORM_SURFACELESS_MESA, OpenGL 3.3 core
};

// Process-wide settings for a program that renders many frames headless (m4face render,
// benchmarks). Call once, before the first OffscreenContext and before starting threads
// (it calls setenv):
//  * glibc keeps freed memory for reuse (M_TRIM_THRESHOLD 512 MiB, M_MMAP_THRESHOLD
//    32 MiB). llvmpipe frees and reallocates its vertex and binning buffers on every draw;
//    with glibc's defaults each frame then shrinks the heap and faults the pages back in,
//    zeroed by the kernel, which doubled the CPU time of a 640x480 frame. The cost is that
//    the heap stays at its peak size.
//  * llvmpipe's rasteriser threads (LP_NUM_THREADS) = raster_threads, 0 for rasterising
//    on the drawing thread, unless the environment already sets LP_NUM_THREADS.
void tune_process_for_offscreen_frames(int raster_threads);

// Loads the library of the kAuto backend (libOSMesa, else libEGL) now; about 0.1 s, most
// of it relocating libLLVM. Safe to call from any thread, any number of times: run it on
// a helper thread while the program does other start-up work, and the first
// OffscreenContext::create waits for it instead of loading the library itself.
void preload_offscreen_library();

// Largest width or height of an offscreen target.
inline constexpr int kMaxOffscreenSide = 8192;

// Owns a GL context and a single-sample RGBA8 + 24-bit depth framebuffer of width x height
// that the renderer resolves into (with multisampling) or draws straight into (without),
// top row first. Movable, not copyable. Use it from one thread at
// a time, and call make_current() before drawing on a thread other than the creator's.
class OffscreenContext {
 public:
  // Creates the context and makes it current on the calling thread. Errors: kUsage for a
  // side outside 1..kMaxOffscreenSide; kUnsupported when the library is missing, the
  // context cannot be created, or glGetString(GL_VERSION) is null once it is current.
  static Result<OffscreenContext> create(int width, int height,
                                         OffscreenBackend backend = OffscreenBackend::kAuto);

  OffscreenContext(OffscreenContext&&) noexcept;
  OffscreenContext& operator=(OffscreenContext&&) noexcept;
  ~OffscreenContext();

  Status make_current();
  // Makes no context current on the calling thread, so that another thread may then
  // make_current() this one (a context is current on one thread at most): a helper thread
  // can create the context and compile the shaders, and the drawing thread take it over.
  Status release_current();
  // For Renderer::create; valid for the life of the process.
  GetProcAddressFn get_proc_address() const;
  // The framebuffer to pass to Renderer::draw.
  Target target() const;
  int width() const;
  int height() const;
  const char* backend_name() const;    // "osmesa" or "egl"
  std::string gl_description() const;  // "4.5 (Core Profile) Mesa 22.3.6 / llvmpipe (...)"

  // Waits for the frame and copies it into `rgba` (width * height * 4 bytes, rows top to
  // bottom). Allocates nothing; kUsage when the span has the wrong size.
  Status read_pixels(std::span<uint8_t> rgba);
  // The same into a new Image.
  Result<Image> read_image();

  struct Impl;

 private:
  explicit OffscreenContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace m4face::render
