// `m4face play` in a window for a few frames (label "window"): under the current X display,
// or under xvfb-run when there is none. The hidden --frames/--screenshot options quit after
// N frames and save the last one, which must show a face (not a blank window).
#include <cstdlib>
#include <cstring>

#include "cli_player_util.h"
#include "m4face/render/image.h"
#include "m4face/render/overlay.h"

namespace m4face::cli_player_test {
namespace {

class CliPlay : public CliPlayerTest {
 protected:
  // How to get a display: none needed when DISPLAY is set, else xvfb-run.
  std::string display_prefix() {
    const char* d = std::getenv("DISPLAY");
    if (d && *d) return "";
    if (std::system("command -v xvfb-run >/dev/null 2>&1") == 0)
      return "xvfb-run -a -s '-screen 0 1280x1024x24'";
    return "none";
  }
};

// Share of the pixels that differ from the background's colour (taken at the corner).
double covered(const render::Image& img) {
  const uint8_t* bg = img.pixel(0, 0);
  int64_t n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.pixel(x, y);
      if (std::abs(p[0] - bg[0]) + std::abs(p[1] - bg[1]) + std::abs(p[2] - bg[2]) > 24) ++n;
    }
  return static_cast<double>(n) / (static_cast<double>(img.width) * img.height);
}

TEST_F(CliPlay, ShowsTheFaceInAWindow) {
  const std::string prefix = display_prefix();
  if (prefix == "none") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  write_synthetic_fap(path("talk.fap"), 10);
  Ran r = run("play " + quote(path("talk.fap")) + " --size 320x240 --frames 8 --screenshot " +
                  quote(path("shot.png")),
              "", prefix);
  ASSERT_EQ(r.code, 0) << r.err;
  auto shot = render::read_png(path("shot.png"));
  ASSERT_TRUE(shot.ok()) << shot.error().to_string();
  EXPECT_EQ(shot->width, 320);
  EXPECT_EQ(shot->height, 240);
  const double c = covered(*shot);
  EXPECT_GT(c, 0.05) << "the window looks blank";
  EXPECT_LT(c, 0.95) << "the face fills the whole window";
}

TEST_F(CliPlay, FollowsTheAudioClock) {
  const std::string prefix = display_prefix();
  if (prefix == "none") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  write_synthetic_fap(path("talk.fap"), 10);
  {
    // 0.5 s of silence, 16-bit mono 16 kHz.
    std::ofstream f(path("quiet.wav"), std::ios::binary);
    const auto u32 = [&](uint32_t v) { f.write(reinterpret_cast<const char*>(&v), 4); };
    const auto u16 = [&](uint16_t v) { f.write(reinterpret_cast<const char*>(&v), 2); };
    const uint32_t samples = 8000;
    f << "RIFF";
    u32(36 + samples * 2);
    f << "WAVEfmt ";
    u32(16), u16(1), u16(1), u32(16000), u32(32000), u16(2), u16(16);
    f << "data";
    u32(samples * 2);
    f << std::string(samples * 2, '\0');
  }
  // SDL_AUDIODRIVER=dummy (set by CTest) consumes the audio in real time without a device.
  Ran r = run("play " + quote(path("talk.fap")) + " --audio " + quote(path("quiet.wav")) +
                  " --size 160x120 --frames 5 --screenshot " + quote(path("shot.png")),
              "", prefix);
  ASSERT_EQ(r.code, 0) << r.err;
  auto shot = render::read_png(path("shot.png"));
  ASSERT_TRUE(shot.ok()) << shot.error().to_string();
  EXPECT_GT(covered(*shot), 0.05);
  Ran bad =
      run("play " + quote(path("talk.fap")) + " --audio " + quote(path("talk.fap")) + " --frames 1",
          "", prefix);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("talk.fap"), std::string::npos) << bad.err;
}

// Pixels of the scrub bar's played part (orange) inside the layout's bar.
int64_t bar_orange(const render::Image& img, const render::OverlayLayout& l) {
  int64_t n = 0;
  for (int y = int(l.bar.y0); y < int(l.bar.y1); ++y)
    for (int x = int(l.bar.x0); x < int(l.bar.x1); ++x) {
      const uint8_t* p = img.pixel(x, y);
      if (p[0] > 200 && p[1] > 110 && p[1] < 200 && p[2] < 90) ++n;
    }
  return n;
}

// The overlay is on by default and H hides it; the screenshot is the window's back buffer.
TEST_F(CliPlay, OverlayShowsAndHidesWithH) {
  const std::string prefix = display_prefix();
  if (prefix == "none") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  write_synthetic_fap(path("talk.fap"), 40);
  const render::OverlayLayout l = render::overlay_layout(320, 240);
  // Paused at once, then to the end (End), so that the bar is full.
  Ran on = run("play " + quote(path("talk.fap")) +
                   " --size 320x240 --frames 4 --events '1:key:space;1:key:end' --screenshot " +
                   quote(path("on.png")),
               "", prefix);
  ASSERT_EQ(on.code, 0) << on.err;
  EXPECT_NE(on.out.find("frame 40/40"), std::string::npos) << on.out;
  EXPECT_NE(on.out.find("paused"), std::string::npos) << on.out;
  Ran off = run("play " + quote(path("talk.fap")) +
                    " --size 320x240 --frames 4 --events '1:key:space;1:key:end;2:key:h' "
                    "--screenshot " +
                    quote(path("off.png")),
                "", prefix);
  ASSERT_EQ(off.code, 0) << off.err;
  auto a = render::read_png(path("on.png"));
  auto b = render::read_png(path("off.png"));
  ASSERT_TRUE(a.ok() && b.ok());
  const int64_t bar_px = int64_t(l.bar.width() * l.bar.height());
  EXPECT_GT(bar_orange(*a, l), bar_px * 8 / 10) << "no played bar in on.png";
  EXPECT_EQ(bar_orange(*b, l), 0) << "off.png still shows the bar";
  // Above the panel the two are the same picture; in it they differ.
  int64_t above = 0, in_panel = 0;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      const bool differs = std::memcmp(a->pixel(x, y), b->pixel(x, y), 3) != 0;
      (y < int(l.panel.y0) ? above : in_panel) += differs;
    }
  EXPECT_EQ(above, 0);
  EXPECT_GT(in_panel, int64_t(l.panel.width() * l.panel.height() / 2));
  // --no-overlay starts hidden; H then shows it.
  Ran shown = run("play " + quote(path("talk.fap")) +
                      " --no-overlay --size 320x240 --frames 4 --events '1:key:space;1:key:end;2:"
                      "key:h' --screenshot " +
                      quote(path("shown.png")),
                  "", prefix);
  ASSERT_EQ(shown.code, 0) << shown.err;
  auto c = render::read_png(path("shown.png"));
  ASSERT_TRUE(c.ok());
  EXPECT_GT(bar_orange(*c, l), bar_px * 8 / 10) << "H did not show the overlay";
  // ? shows the key help over the middle.
  Ran help = run("play " + quote(path("talk.fap")) +
                     " --size 320x240 --frames 4 --events '1:key:space;1:key:end;2:char:?' "
                     "--screenshot " +
                     quote(path("help.png")),
                 "", prefix);
  ASSERT_EQ(help.code, 0) << help.err;
  auto d = render::read_png(path("help.png"));
  ASSERT_TRUE(d.ok());
  int64_t darker = 0;
  for (int y = int(l.help_box.y0); y < int(l.help_box.y1); ++y)
    for (int x = int(l.help_box.x0); x < int(l.help_box.x1); ++x)
      darker += d->pixel(x, y)[1] + 30 < a->pixel(x, y)[1];
  EXPECT_GT(darker, int64_t(l.help_box.width() * l.help_box.height() / 4));
  Ran bad =
      run("play " + quote(path("talk.fap")) + " --frames 1 --events '1:key:nokey'", "", prefix);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--events"), std::string::npos) << bad.err;
}

// A click on the scrub bar seeks to the frame under it: the window then shows the frame
// `m4face render` draws for it.
TEST_F(CliPlay, ClickOnTheBarSeeksToThatFrame) {
  const std::string prefix = display_prefix();
  if (prefix == "none") GTEST_SKIP() << "no DISPLAY and no xvfb-run";
  write_synthetic_fap(path("talk.fap"), 40);
  const render::OverlayLayout l = render::overlay_layout(320, 240);
  const int64_t target = 5;  // the head turned furthest (the stream's yaw is a sine)
  const double x = l.bar.x0 + l.bar.width() * double(target) / 39.0;
  const double y = 0.5 * (l.bar.y0 + l.bar.y1);
  ASSERT_EQ(render::frame_at_x(l, x, 40), target);
  const std::string at = std::to_string(x) + "," + std::to_string(y);
  // Pause, press on the bar and drag it to the end, then back to `target`, release, hide
  // the overlay (to compare the whole picture).
  const std::string end_x = std::to_string(l.bar.x1 + 20) + "," + std::to_string(y);
  Ran r = run("play " + quote(path("talk.fap")) +
                  " --size 320x240 --frames 6 --events '1:key:space;2:press:" + at +
                  ";2:move:" + end_x + ";3:move:" + at + ";3:release:" + at +
                  ";4:key:h' --screenshot " + quote(path("seek.png")),
              "", prefix);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("frame 6/40"), std::string::npos) << r.out;
  // Multisampled 4x as the window is.
  Ran rendered = run("render " + quote(path("talk.fap")) +
                         " --size 320x240 --samples 4 --quiet --png-dir " + quote(path("png")),
                     "", "");
  ASSERT_EQ(rendered.code, 0) << rendered.err;
  auto shot = render::read_png(path("seek.png"));
  auto want = render::read_png(path("png/frame_000005.png"));
  auto first = render::read_png(path("png/frame_000000.png"));
  ASSERT_TRUE(shot.ok() && want.ok() && first.ok());
  const render::ImageDiff same = render::compare_images(*shot, *want, 24);
  const render::ImageDiff other = render::compare_images(*shot, *first, 24);
  ASSERT_TRUE(same.same_size);
  // The window and the video differ only where the video culls back faces (a few pixels).
  EXPECT_LT(same.pixels_over, 320 * 240 / 200) << "the window does not show frame 5";
  EXPECT_GT(other.pixels_over, 20 * same.pixels_over + 200) << "frame 5 looks like frame 0";
  // Without the overlay the bar does not seek: the press orbits the camera instead. The
  // press is where the bar shows frame 30 (1.2 s in), which playback cannot reach on its
  // own before the pause at the first frame, however slow the machine: frame 5 (0.2 s)
  // could, and did once on a loaded machine (the pause came at 0.22 s).
  const int64_t far = 30;
  const double far_x = l.bar.x0 + l.bar.width() * double(far) / 39.0;
  ASSERT_EQ(render::frame_at_x(l, far_x, 40), far);
  const std::string far_at = std::to_string(far_x) + "," + std::to_string(y);
  Ran hidden =
      run("play " + quote(path("talk.fap")) +
              " --no-overlay --size 320x240 --frames 4 --events '1:key:space;2:press:" + far_at +
              ";2:release:" + far_at + "'",
          "", prefix);
  ASSERT_EQ(hidden.code, 0) << hidden.err;
  EXPECT_NE(hidden.out.find("paused"), std::string::npos) << hidden.out;
  EXPECT_EQ(hidden.out.find("frame 31/40"), std::string::npos) << hidden.out;
}

TEST_F(CliPlay, WithoutADisplaySaysSoAndPointsAtRender) {
  write_synthetic_fap(path("talk.fap"), 3);
  Ran r = run("play " + quote(path("talk.fap")), "", "env -u DISPLAY -u WAYLAND_DISPLAY");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("DISPLAY"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("m4face render"), std::string::npos) << r.err;
}

TEST_F(CliPlay, BadStreamFailsBeforeOpeningAWindow) {
  Ran r = run("play " + quote(path("missing.fap")), "", "env -u DISPLAY");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("missing.fap"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("DISPLAY"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace m4face::cli_player_test
