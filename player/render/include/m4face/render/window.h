// A GLFW window with an OpenGL 3.3 core context, for `m4face play`. It is a thin shell:
// the same Renderer draws into it (target() is the back buffer). GLFW 3.3 needs an X
// display even for its OSMesa backend (docs/design.md §5), so create() fails with a clear
// error when there is none; tests run under xvfb-run.
//
//   auto win = Window::create(640, 480, "m4face");
//   auto r = Renderer::create(win->get_proc_address());
//   while (!win->should_close()) {
//     win->poll_events();
//     for (WindowEvent e; win->next_event(e);) { ... }
//     r->draw(positions, {}, options, win->target());
//     win->swap_buffers();
//   }
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "m4face/fapu/result.h"
#include "m4face/render/context.h"
#include "m4face/render/image.h"

namespace m4face::render {

// Key codes of WindowEvent::key: GLFW's, where a printable key is its upper-case ASCII
// ('L', 'Q', ' ').
inline constexpr int kKeySpace = 32;
inline constexpr int kKeyEscape = 256;
inline constexpr int kKeyRight = 262;
inline constexpr int kKeyLeft = 263;
inline constexpr int kKeyDown = 264;
inline constexpr int kKeyUp = 265;
inline constexpr int kKeyHome = 268;
inline constexpr int kKeyEnd = 269;

struct WindowEvent {
  enum class Type : uint8_t {
    kKey,          // key, action, mods
    kMouseButton,  // button (0 left, 1 right, 2 middle), action, mods, x, y
    kCursor,       // x, y: cursor position in window coordinates (pixels from the top left)
    kScroll,       // x, y: scroll offsets (y > 0: wheel up)
    kResize,       // width, height: new framebuffer size in pixels
    kClose,        // the user asked to close the window
    kChar,         // codepoint: a character typed (after the keyboard layout), e.g. '?'
  };
  Type type = Type::kKey;
  int key = 0;
  int button = 0;
  int action = 0;  // 0 release, 1 press, 2 repeat
  int mods = 0;    // GLFW modifier bits: 1 shift, 2 control, 4 alt
  double x = 0, y = 0;
  int width = 0, height = 0;
  char32_t codepoint = 0;
};

struct WindowOptions {
  bool visible = true;
  bool vsync = true;  // swap_buffers waits for the display's refresh
};

// Owns the window and its context. Movable, not copyable; use it on the thread that
// created it (GLFW requires the main thread for events).
class Window {
 public:
  // kUnsupported with a message naming the cause when DISPLAY is unset, the X server cannot
  // be opened, or no OpenGL 3.3 core context is available; kUsage for a bad size.
  static Result<Window> create(int width, int height, const std::string& title,
                               const WindowOptions& options = {});

  Window(Window&&) noexcept;
  Window& operator=(Window&&) noexcept;
  ~Window();

  Status make_current();
  GetProcAddressFn get_proc_address() const;  // glfwGetProcAddress
  Target target() const;                      // the back buffer at the framebuffer size
  // Framebuffer pixels per window coordinate (cursor positions are in window coordinates),
  // horizontally and vertically; 1 where the two agree.
  std::array<double, 2> pixels_per_coordinate() const;
  std::string gl_description() const;

  // Reads the events of the window system into the queue (at most kMaxQueuedEvents are
  // kept; older ones are dropped first) and returns them one by one, oldest first.
  static constexpr int kMaxQueuedEvents = 256;
  void poll_events();
  bool next_event(WindowEvent& event);
  // Queues an event as if the window system had sent it (scripted input, tests).
  void push_event(const WindowEvent& event);

  bool should_close() const;
  void request_close();
  void set_size(int width, int height);  // in window coordinates; a kResize event follows
  void swap_buffers();

  // The back buffer as drawn so far (call before swap_buffers), rows top to bottom.
  Result<Image> read_pixels();

  struct Impl;

 private:
  explicit Window(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace m4face::render
