// The player overlay's logic (render/overlay.h) without GL: layout, hit-testing, the frame
// under the cursor, the status text, the key table and the fonts; and, headless, that
// Overlay draws the bar where the layout says and nothing else when all is hidden.
#include "m4face/render/overlay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <string>

#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "m4face/render/window.h"
#include "test_meshes.h"

namespace m4face::render {
namespace {

TEST(OverlayLayout, SitsAlongTheBottomInsideTheWindow) {
  for (auto [w, h] : {std::pair{640, 480}, {320, 240}, {1920, 1080}, {200, 900}}) {
    const OverlayLayout l = overlay_layout(w, h, 18);
    SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h));
    EXPECT_EQ(l.panel.y1, float(h));
    EXPECT_EQ(l.panel.x0, 0);
    EXPECT_EQ(l.panel.x1, float(w));
    EXPECT_LT(l.panel.height(), 0.2f * float(h));
    EXPECT_GT(l.bar.width(), 0.8f * float(w));
    EXPECT_GE(l.bar.y0, l.text.y1);  // the bar under the text
    EXPECT_LE(l.bar.y1, float(h));
    EXPECT_GE(l.text.y0, l.panel.y0);
    EXPECT_TRUE(l.bar_hit.contains(l.bar.x0 + 1, l.bar.y0 + 1));
    EXPECT_FALSE(l.bar_hit.contains(w / 2.0, h / 2.0));  // the face stays draggable
    EXPECT_GE(l.help_box.x0, 0);
    EXPECT_LE(l.help_box.x1, float(w));
    EXPECT_GE(l.help_box.y0, 0);
    EXPECT_LE(l.help_box.y1, float(h));
  }
  // The text grows with the window.
  EXPECT_LT(overlay_layout(640, 480).font_px, overlay_layout(1920, 1080).font_px);
  EXPECT_GE(overlay_layout(160, 120).font_px, 11);
}

TEST(OverlayLayout, XOnTheBarPicksTheFrameAndBack) {
  const OverlayLayout l = overlay_layout(640, 480);
  EXPECT_EQ(frame_at_x(l, l.bar.x0, 101), 0);
  EXPECT_EQ(frame_at_x(l, l.bar.x1, 101), 100);
  EXPECT_EQ(frame_at_x(l, l.bar.x0 + 0.5 * l.bar.width(), 101), 50);
  EXPECT_EQ(frame_at_x(l, l.bar.x0 + 0.25 * l.bar.width(), 101), 25);
  EXPECT_EQ(frame_at_x(l, -100, 101), 0);  // clamped outside the bar
  EXPECT_EQ(frame_at_x(l, 10000, 101), 100);
  EXPECT_EQ(frame_at_x(l, 300, 1), 0);
  EXPECT_EQ(frame_at_x(l, 300, 0), 0);
  // The fill reaches back to where the click was, within half a frame.
  for (double x : {l.bar.x0 + 3.0, 200.0, 333.0, l.bar.x1 - 2.0}) {
    const int64_t f = frame_at_x(l, x, 250);
    const double fill_x = l.bar.x0 + bar_fraction(f, 250) * l.bar.width();
    EXPECT_NEAR(fill_x, x, 0.5 * l.bar.width() / 249 + 1e-3);
  }
  EXPECT_EQ(bar_fraction(0, 10), 0.0f);
  EXPECT_EQ(bar_fraction(9, 10), 1.0f);
  EXPECT_EQ(bar_fraction(12, 10), 1.0f);
}

TEST(OverlayStatus, SaysTimeFrameFpsAndState) {
  std::string s;
  PlayerStatus st;
  st.time_s = 1.24;
  st.duration_s = 4;
  st.frame = 31;
  st.frames = 100;
  st.draw_fps = 24.96;
  st.paused = false;
  st.looping = true;
  format_status_line(st, s);
  EXPECT_EQ(s, "0:01.24 / 0:04.00   frame 32/100   25.0 fps   playing   loop on");
  st.paused = true;
  st.looping = false;
  st.draw_fps = 0;
  st.time_s = 75.5;
  st.duration_s = 3725;
  st.frame = 1887;
  st.frames = 93125;
  format_status_line(st, s);
  EXPECT_EQ(s, "1:15.50 / 1:02:05.00   frame 1888/93125   -- fps   paused   loop off");
  // Out of range and nonsense values stay sensible.
  st.time_s = -3;
  st.frame = 500;
  st.frames = 10;
  format_status_line(st, s);
  EXPECT_EQ(s.rfind("0:00.00 / ", 0), 0u) << s;
  EXPECT_NE(s.find("frame 10/10"), std::string::npos) << s;
  std::string t;
  format_media_time(std::nan(""), t);
  EXPECT_EQ(t, "0:00.00");
}

TEST(OverlayStatus, ReusesTheStringItWritesInto) {
  std::string s;
  PlayerStatus st;
  st.duration_s = 10;
  st.frames = 250;
  format_status_line(st, s);
  const auto* data = s.data();
  const size_t cap = s.capacity();
  for (int i = 0; i < 50; ++i) {
    st.time_s = 0.04 * i;
    st.frame = i;
    format_status_line(st, s);
  }
  EXPECT_EQ(s.capacity(), cap);
  EXPECT_EQ(s.data(), data);
}

TEST(OverlayKeys, EveryBindingDispatchesAndIsListed) {
  const auto bindings = player_key_bindings();
  std::set<PlayerAction> actions;
  for (const KeyBinding& b : bindings) {
    actions.insert(b.action);
    if (b.key != 0) {
      const int mods = b.shift == 1 ? 1 : 0;
      ASSERT_TRUE(action_for_key(b.key, mods).has_value()) << b.keys;
      EXPECT_EQ(*action_for_key(b.key, mods), b.action) << b.keys;
    } else {
      ASSERT_TRUE(action_for_char(b.typed).has_value()) << b.keys;
      EXPECT_EQ(*action_for_char(b.typed), b.action) << b.keys;
    }
  }
  // Every action has a key.
  EXPECT_EQ(actions.size(), static_cast<size_t>(PlayerAction::kQuit) + 1);
  const auto help = key_help_lines();
  for (const KeyBinding& b : bindings) {
    bool listed = false;
    for (const HelpLine& h : help) listed |= h.keys.find(b.keys) != std::string::npos;
    EXPECT_TRUE(listed) << b.keys << " is missing from the help";
  }
  // Shift tells the short and the long seek apart; '?' is a typed character (layouts
  // differ in where it is), H the key.
  EXPECT_EQ(action_for_key(kKeyLeft, 0), PlayerAction::kSeekBack);
  EXPECT_EQ(action_for_key(kKeyLeft, 1), PlayerAction::kSeekBackFar);
  EXPECT_EQ(action_for_key(kKeyRight, 1 | 2), PlayerAction::kSeekForwardFar);
  EXPECT_EQ(action_for_key('H', 0), PlayerAction::kToggleOverlay);
  EXPECT_EQ(action_for_char(U'?'), PlayerAction::kToggleHelp);
  EXPECT_EQ(action_for_key('X', 0), std::nullopt);
  EXPECT_EQ(action_for_char(U'h'), std::nullopt);
  // Q and Esc share one line.
  bool quit = false;
  for (const HelpLine& h : help) quit |= h.keys == "Q, Esc";
  EXPECT_TRUE(quit);
}

TEST(OverlayFont, TrueTypeFromDebianElseBitmap) {
  const OverlayFont b = bitmap_overlay_font(20);
  EXPECT_FALSE(b.truetype);
  EXPECT_EQ(b.atlas.size(), size_t(b.atlas_width) * size_t(b.atlas_height));
  EXPECT_EQ(b.text_width("abc"), 3 * b.glyph('a').advance);
  EXPECT_GT(b.glyph('A').x1, b.glyph('A').x0);
  auto t = truetype_overlay_font(std::string(overlay_font_path()), 16);
  if (!t.ok()) GTEST_SKIP() << t.error().to_string() << " (fonts-dejavu-core)";
  EXPECT_TRUE(t->truetype);
  EXPECT_GT(t->line_height, 14);
  EXPECT_LT(t->line_height, 24);
  EXPECT_GT(t->text_width("WWW"), t->text_width("iii"));        // proportional
  EXPECT_EQ(t->text_width("0123"), 4 * t->glyph('8').advance);  // tabular digits
  // The solid texel is covered, the space glyph empty.
  const int sx = int(t->solid_s * float(t->atlas_width));
  const int sy = int(t->solid_t * float(t->atlas_height));
  EXPECT_EQ(t->atlas[size_t(sy) * size_t(t->atlas_width) + size_t(sx)], 255);
  EXPECT_EQ(t->glyph(' ').x1 - t->glyph(' ').x0, 0);
  auto missing = truetype_overlay_font("/nonexistent/font.ttf", 16);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().kind, ErrorKind::kIo);
  auto not_font = truetype_overlay_font(M4FACE_SOURCE_DIR "/README.md", 16);
  ASSERT_FALSE(not_font.ok());
  EXPECT_EQ(not_font.error().kind, ErrorKind::kInvalid);
}

// Headless: the overlay draws over what is there, the bar's played part in its colour up
// to the frame's place, and nothing when hidden.
TEST(OverlayDraw, DrawsTheBarWhereTheLayoutSays) {
  auto ctx = OffscreenContext::create(320, 240);
  if (!ctx.ok()) GTEST_SKIP() << ctx.error().to_string();
  auto overlay = Overlay::create(ctx->get_proc_address());
  ASSERT_TRUE(overlay.ok()) << overlay.error().to_string();
  OverlayContent c;
  c.status.frames = 11;
  c.status.frame = 5;
  c.status.duration_s = 0.44;
  c.status.time_s = 0.2;
  const Target t = ctx->target();
  // A grey frame with a quad in the middle under it, as the renderer leaves it.
  auto renderer = Renderer::create(ctx->get_proc_address());
  ASSERT_TRUE(renderer.ok()) << renderer.error().to_string();
  ASSERT_TRUE(renderer->set_face(testing::make_textured_quad()).ok());
  DrawOptions grey;
  grey.background = {0.5f, 0.5f, 0.5f, 1.0f};
  ASSERT_TRUE(renderer->draw({}, {}, grey, t).ok());
  auto plain = ctx->read_image();
  ASSERT_TRUE(plain.ok());
  ASSERT_TRUE(overlay->draw(c, t).ok());
  auto shot = ctx->read_image();
  ASSERT_TRUE(shot.ok());
  const OverlayLayout l = overlay_layout(320, 240);
  // Top row first in the offscreen target: image y is layout y.
  const int y = int(0.5f * (l.bar.y0 + l.bar.y1));
  const int xf = int(l.bar.x0 + bar_fraction(5, 11) * l.bar.width());
  const uint8_t* played = shot->pixel(int(l.bar.x0) + 3, y);
  EXPECT_GT(played[0], 200);
  EXPECT_GT(played[0], played[2] + 100) << "the played part is orange";
  const uint8_t* rest = shot->pixel(xf + 12, y);
  EXPECT_LT(std::abs(int(rest[0]) - int(rest[2])), 30) << "the rest of the track is grey";
  // Outside the panel nothing changed; in it the picture is darkened.
  for (int yy = 0; yy < int(l.panel.y0); ++yy)
    for (int x = 0; x < 320; x += 7)
      ASSERT_EQ(std::memcmp(shot->pixel(x, yy), plain->pixel(x, yy), 4), 0) << x << "," << yy;
  EXPECT_LT(shot->pixel(2, int(l.panel.y0) + 1)[1], plain->pixel(2, int(l.panel.y0) + 1)[1] - 40);
  // Hidden: nothing drawn at all.
  ASSERT_TRUE(renderer->draw({}, {}, grey, t).ok());
  OverlayContent hidden = c;
  hidden.show_status = false;
  ASSERT_TRUE(overlay->draw(hidden, t).ok());
  auto none = ctx->read_image();
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->rgba, plain->rgba);
  // The help panel covers the middle.
  OverlayContent help = hidden;
  help.show_help = true;
  ASSERT_TRUE(overlay->draw(help, t).ok());
  auto with_help = ctx->read_image();
  ASSERT_TRUE(with_help.ok());
  EXPECT_LT(with_help->pixel(160, 120)[1], plain->pixel(160, 120)[1] - 40);
  EXPECT_TRUE(overlay->uses_truetype() ||
              !truetype_overlay_font(std::string(overlay_font_path()), 12).ok());
}

}  // namespace
}  // namespace m4face::render
