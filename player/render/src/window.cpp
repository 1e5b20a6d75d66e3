#include "m4face/render/window.h"

#include "gl_api.h"

// glcorearb.h (from gl_api.h) declares GL; GLFW must not include GL/gl.h as well.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <utility>

namespace m4face::render {
namespace {

// GLFW is process-wide: initialised with the first window, terminated after the last.
std::mutex g_glfw_mutex;
int g_glfw_windows = 0;
std::string g_glfw_error;

void on_glfw_error(int code, const char* description) {
  g_glfw_error = "GLFW error " + std::to_string(code) + ": " + (description ? description : "");
}

void* glfw_get_proc(const char* name) {
  return reinterpret_cast<void*>(glfwGetProcAddress(name));
}

Error unsupported(const std::string& message) {
  return make_error(ErrorKind::kUnsupported, message);
}

}  // namespace

struct Window::Impl {
  GLFWwindow* window = nullptr;
  detail::GlApi gl;
  std::array<WindowEvent, kMaxQueuedEvents> queue{};
  size_t head = 0, count = 0;  // ring buffer: no allocation per event

  ~Impl() {
    if (window == nullptr) {
      return;
    }
    glfwDestroyWindow(window);
    std::lock_guard<std::mutex> lock(g_glfw_mutex);
    if (--g_glfw_windows == 0) {
      glfwTerminate();
    }
  }

  void push(const WindowEvent& e) {
    if (count == queue.size()) {
      head = (head + 1) % queue.size();
      --count;
    }
    queue[(head + count) % queue.size()] = e;
    ++count;
  }

  static Impl& of(GLFWwindow* w) { return *static_cast<Impl*>(glfwGetWindowUserPointer(w)); }

  void install_callbacks() {
    glfwSetWindowUserPointer(window, this);
    glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int mods) {
      WindowEvent e;
      e.type = WindowEvent::Type::kKey;
      e.key = key;
      e.action = action;
      e.mods = mods;
      of(w).push(e);
    });
    glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int mods) {
      WindowEvent e;
      e.type = WindowEvent::Type::kMouseButton;
      e.button = button;
      e.action = action;
      e.mods = mods;
      glfwGetCursorPos(w, &e.x, &e.y);
      of(w).push(e);
    });
    glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) {
      WindowEvent e;
      e.type = WindowEvent::Type::kCursor;
      e.x = x;
      e.y = y;
      of(w).push(e);
    });
    glfwSetCharCallback(window, [](GLFWwindow* w, unsigned int codepoint) {
      WindowEvent e;
      e.type = WindowEvent::Type::kChar;
      e.codepoint = static_cast<char32_t>(codepoint);
      of(w).push(e);
    });
    glfwSetScrollCallback(window, [](GLFWwindow* w, double x, double y) {
      WindowEvent e;
      e.type = WindowEvent::Type::kScroll;
      e.x = x;
      e.y = y;
      of(w).push(e);
    });
    glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int width, int height) {
      WindowEvent e;
      e.type = WindowEvent::Type::kResize;
      e.width = width;
      e.height = height;
      of(w).push(e);
    });
    glfwSetWindowCloseCallback(window, [](GLFWwindow* w) {
      WindowEvent e;
      e.type = WindowEvent::Type::kClose;
      of(w).push(e);
    });
  }
};

Result<Window> Window::create(int width, int height, const std::string& title,
                              const WindowOptions& options) {
  if (width < 1 || height < 1 || width > 16384 || height > 16384) {
    return make_error(ErrorKind::kUsage, "window size " + std::to_string(width) + "x" +
                                             std::to_string(height) + " is not 1x1..16384x16384");
  }
  const char* display = std::getenv("DISPLAY");
  if (display == nullptr || *display == '\0') {
    return unsupported(
        "no X display: the DISPLAY environment variable is not set (a window needs X; run "
        "under xvfb-run, or render headless instead)");
  }
  auto impl = std::make_unique<Impl>();
  {
    std::lock_guard<std::mutex> lock(g_glfw_mutex);
    if (g_glfw_windows == 0) {
      glfwSetErrorCallback(on_glfw_error);
      g_glfw_error.clear();
      if (!glfwInit()) {
        return unsupported("cannot open the X display \"" + std::string(display) +
                           "\": " + g_glfw_error);
      }
    }
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_VISIBLE, options.visible ? GLFW_TRUE : GLFW_FALSE);
    glfwWindowHint(GLFW_SAMPLES, 0);  // the renderer multisamples in its own buffers
    impl->window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
    if (impl->window == nullptr) {
      std::string why = g_glfw_error;
      if (g_glfw_windows == 0) {
        glfwTerminate();
      }
      return unsupported("cannot create a window with an OpenGL 3.3 core context: " + why);
    }
    ++g_glfw_windows;
  }
  glfwMakeContextCurrent(impl->window);
  glfwSwapInterval(options.vsync ? 1 : 0);
  if (Status s = detail::load_gl(glfw_get_proc, impl->gl); !s) {
    return s.error();
  }
  impl->install_callbacks();
  return Window(std::move(impl));
}

Window::Window(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Window::Window(Window&&) noexcept = default;
Window& Window::operator=(Window&&) noexcept = default;
Window::~Window() = default;

Status Window::make_current() {
  glfwMakeContextCurrent(impl_->window);
  return {};
}

GetProcAddressFn Window::get_proc_address() const {
  return glfw_get_proc;
}

Target Window::target() const {
  Target t;
  glfwGetFramebufferSize(impl_->window, &t.width, &t.height);
  return t;
}

std::string Window::gl_description() const {
  return detail::gl_description(impl_->gl);
}

void Window::poll_events() {
  glfwPollEvents();
}

bool Window::next_event(WindowEvent& event) {
  if (impl_->count == 0) {
    return false;
  }
  event = impl_->queue[impl_->head];
  impl_->head = (impl_->head + 1) % impl_->queue.size();
  --impl_->count;
  return true;
}

void Window::push_event(const WindowEvent& event) {
  impl_->push(event);
}

std::array<double, 2> Window::pixels_per_coordinate() const {
  int w = 0, h = 0, fw = 0, fh = 0;
  glfwGetWindowSize(impl_->window, &w, &h);
  glfwGetFramebufferSize(impl_->window, &fw, &fh);
  return {w > 0 && fw > 0 ? double(fw) / w : 1.0, h > 0 && fh > 0 ? double(fh) / h : 1.0};
}

bool Window::should_close() const {
  return glfwWindowShouldClose(impl_->window) != 0;
}
void Window::request_close() {
  glfwSetWindowShouldClose(impl_->window, GLFW_TRUE);
}
void Window::set_size(int width, int height) {
  glfwSetWindowSize(impl_->window, width, height);
}
void Window::swap_buffers() {
  glfwSwapBuffers(impl_->window);
}

Result<Image> Window::read_pixels() {
  const Target t = target();
  if (t.width < 1 || t.height < 1) {
    return make_error(ErrorKind::kUsage, "the window's framebuffer is empty (minimised?)");
  }
  Image image(t.width, t.height);
  const detail::GlApi& gl = impl_->gl;
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  gl.ReadBuffer(GL_BACK);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, t.width, t.height, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
  if (GLenum e = gl.GetError(); e != GL_NO_ERROR) {
    return make_error(ErrorKind::kInvalid,
                      "glReadPixels failed (GL error " + std::to_string(e) + ")");
  }
  // GL rows are bottom to top; screenshots are not on the frame path, so swap in place.
  const size_t row = size_t(t.width) * 4;
  for (int y = 0; y < t.height / 2; ++y) {
    std::swap_ranges(image.rgba.begin() + std::ptrdiff_t(y * row),
                     image.rgba.begin() + std::ptrdiff_t((y + 1) * row),
                     image.rgba.begin() + std::ptrdiff_t((t.height - 1 - y) * row));
  }
  return image;
}

}  // namespace m4face::render
