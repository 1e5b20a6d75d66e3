// The GLFW window (run under xvfb-run, label "window"): the renderer draws into it, the
// back buffer reads back the same picture as the headless context, events arrive, and
// creation fails clearly with no display.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "m4face/render/window.h"
#include "test_meshes.h"

namespace m4face::render {
namespace {

constexpr int kWidth = 320;
constexpr int kHeight = 240;

bool have_display() {
  const char* d = std::getenv("DISPLAY");
  return d != nullptr && *d != '\0';
}

TEST(Window, RendersTheSamePictureAsHeadless) {
  if (!have_display()) {
    GTEST_SKIP() << "no DISPLAY: run under xvfb-run (tools/test.sh does)";
  }
  auto win = Window::create(kWidth, kHeight, "m4face test", WindowOptions{true, false});
  ASSERT_TRUE(win.ok()) << win.error().to_string();
  const Target t = win->target();
  ASSERT_EQ(t.width, kWidth);
  ASSERT_EQ(t.height, kHeight);
  EXPECT_FALSE(t.top_row_first);
  auto renderer = Renderer::create(win->get_proc_address());
  ASSERT_TRUE(renderer.ok()) << renderer.error().to_string();
  const face::FaceModel quad = testing::make_textured_quad();
  ASSERT_TRUE(renderer->set_face(quad).ok());
  Image shot;
  for (int frame = 0; frame < 5; ++frame) {
    win->poll_events();
    DrawOptions o;
    o.camera.yaw_deg = float(frame);
    ASSERT_TRUE(renderer->draw({}, {}, o, win->target()).ok());
    if (frame == 4) {
      auto im = win->read_pixels();
      ASSERT_TRUE(im.ok()) << im.error().to_string();
      shot = std::move(im.value());
    }
    win->swap_buffers();
  }

  auto still_options = DrawOptions{};
  still_options.camera.yaw_deg = 4;
  auto still = render_still(quad, {}, still_options, kWidth, kHeight);
  ASSERT_TRUE(still.ok()) << still.error().to_string();
  // Same renderer, same picture: only the upside-down projection of the headless path may
  // move an edge pixel.
  const ImageDiff d = compare_images(shot, *still, 12);
  ASSERT_TRUE(d.same_size);
  EXPECT_LT(d.pixels_over, kWidth * kHeight / 100) << "max diff " << d.max_abs_diff;
  // The blue texture cell is at the top left in the window too.
  const uint8_t* p = shot.pixel(kWidth / 2 - 70, kHeight / 2 - 80);
  EXPECT_GT(p[2], 150);
  EXPECT_LT(p[0], 100);
}

TEST(Window, QueuesResizeAndCloseRequests) {
  if (!have_display()) {
    GTEST_SKIP() << "no DISPLAY: run under xvfb-run (tools/test.sh does)";
  }
  auto win = Window::create(200, 150, "m4face events");
  ASSERT_TRUE(win.ok()) << win.error().to_string();
  win->set_size(260, 180);
  bool resized = false;
  for (int i = 0; i < 50 && !resized; ++i) {
    win->poll_events();
    for (WindowEvent e; win->next_event(e);) {
      if (e.type == WindowEvent::Type::kResize) {
        resized = e.width == 260 && e.height == 180;
      }
    }
    if (!resized) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  EXPECT_TRUE(resized);
  EXPECT_EQ(win->target().width, 260);
  EXPECT_FALSE(win->should_close());
  win->request_close();
  EXPECT_TRUE(win->should_close());
}

TEST(Window, FailsClearlyWithoutDisplay) {
  const char* d = std::getenv("DISPLAY");
  const std::string saved = d ? d : "";
  unsetenv("DISPLAY");
  auto win = Window::create(100, 100, "none");
  if (!saved.empty()) {
    setenv("DISPLAY", saved.c_str(), 1);
  }
  ASSERT_FALSE(win.ok());
  EXPECT_EQ(win.error().kind, ErrorKind::kUnsupported);
  EXPECT_NE(win.error().message.find("DISPLAY"), std::string::npos) << win.error().message;
}

TEST(Window, RejectsBadSize) {
  auto win = Window::create(0, 100, "bad");
  ASSERT_FALSE(win.ok());
  EXPECT_EQ(win.error().kind, ErrorKind::kUsage);
}

}  // namespace
}  // namespace m4face::render
