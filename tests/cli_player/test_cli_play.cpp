// `m4face play` in a window for a few frames (label "window"): under the current X display,
// or under xvfb-run when there is none. The hidden --frames/--screenshot options quit after
// N frames and save the last one, which must show a face (not a blank window).
#include <cstdlib>

#include "cli_player_util.h"
#include "m4face/render/image.h"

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
