// `m4face render A.fap B.fap ... --out-dir DIR [--audio-dir D]` through the built program:
// every stream gets DIR/<name>.mp4 with its paired audio, the pictures equal those of one
// `m4face render` per stream, a failing stream is reported by name while the others still
// render (exit 1 at the end), and the GNU parallel form of the README works.
#include <cstdlib>
#include <fstream>

#include "cli_player_util.h"
#include "media_check.h"

namespace m4face::cli_player_test {
namespace {

using video::testing::check_media;
using video::testing::psnr_rgb;
using video::testing::write_wav;

class CliRenderBatch : public CliPlayerTest {
 protected:
  void SetUp() override {
    CliPlayerTest::SetUp();
    std::filesystem::create_directories(dir_ / "in");
    std::filesystem::create_directories(dir_ / "audio");
  }
};

TEST_F(CliRenderBatch, EachStreamGetsItsFileAndAudio) {
  write_synthetic_fap(path("in/a.fap"), 12);
  write_synthetic_fap(path("in/b.fap"), 7);
  write_synthetic_fap(path("in/c.fap"), 10, 10);  // its own rate: 10 fps
  write_wav(path("audio/a.wav"), 44100, 2, 12 / 25.0);
  write_wav(path("audio/c.wav"), 16000, 1, 1.0);
  Ran r = run("render " + quote(path("in/a.fap")) + " " + quote(path("in/b.fap")) + " " +
              quote(path("in/c.fap")) + " --size 160x120 --out-dir " + quote(path("out")) +
              " --audio-dir " + quote(path("audio")));
  ASSERT_EQ(r.code, 0) << r.err;
  // b has no audio: a warning, and it renders silent.
  EXPECT_NE(r.err.find("warning: no audio"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("b.fap"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("3 of 3 streams rendered"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << "no progress bar into a file: " << r.err;
  EXPECT_EQ(entries("out"), (std::vector<std::string>{"a.mp4", "b.mp4", "c.mp4"}));

  const auto a = check_media(path("out/a.mp4"));
  ASSERT_EQ(a.error, "");
  EXPECT_EQ(a.video.width, 160);
  EXPECT_EQ(a.video.decoded_frames, 12);
  EXPECT_EQ(a.audio.codec, "aac");
  EXPECT_EQ(a.audio.sample_rate, 44100);
  const auto b = check_media(path("out/b.mp4"));
  ASSERT_EQ(b.error, "");
  EXPECT_EQ(b.video.decoded_frames, 7);
  EXPECT_EQ(b.audio.codec, "");
  const auto c = check_media(path("out/c.mp4"));
  ASSERT_EQ(c.error, "");
  EXPECT_DOUBLE_EQ(c.video.frame_rate, 10);
  EXPECT_EQ(c.video.decoded_frames, 10);  // the audio (1 s) is as long as the stream
  EXPECT_EQ(c.audio.codec, "aac");
  EXPECT_NEAR(c.audio.duration, 1.0, 0.1);
}

// The batch shares one driver, context and renderer between streams: the second stream's
// pictures equal those of a run of its own (the driver is reset between streams).
TEST_F(CliRenderBatch, PicturesEqualOneRunPerStream) {
  write_synthetic_fap(path("in/a.fap"), 9);
  write_synthetic_fap(path("in/b.fap"), 9);
  {
    // b differs from a: the jaw opens the other way round (its frames start closed).
    std::ofstream f(path("in/b.fap"));
    f << "2.1 other 25 9\n";
    for (int k = 0; k < 9; ++k) {
      for (int fap = 1; fap <= 68; ++fap) f << (fap == 3 ? 1 : 0) << (fap < 68 ? " " : "\n");
      f << k << " " << 100 * k << "\n";
    }
  }
  Ran batch = run("render " + quote(path("in/a.fap")) + " " + quote(path("in/b.fap")) +
                  " --quiet --size 160x120 --out-dir " + quote(path("out")));
  ASSERT_EQ(batch.code, 0) << batch.err;
  EXPECT_EQ(batch.err, "");  // --quiet
  Ran one = run("render " + quote(path("in/b.fap")) + " --quiet --size 160x120 -o " +
                quote(path("b_alone.mp4")));
  ASSERT_EQ(one.code, 0) << one.err;
  const auto x = check_media(path("out/b.mp4"), {0, 4, 8});
  const auto y = check_media(path("b_alone.mp4"), {0, 4, 8});
  ASSERT_EQ(x.frames.size(), 3u);
  ASSERT_EQ(y.frames.size(), 3u);
  for (size_t i = 0; i < 3; ++i)
    EXPECT_EQ(x.frames[i], y.frames[i])
        << "frame " << 4 * i << ": " << psnr_rgb(x.frames[i].data(), y.frames[i].data(), 160, 120)
        << " dB";
}

// The camera options reach the batch's frames as they reach one stream's: the batch drew
// with the default camera and background whatever was asked (found by the render-speed work).
TEST_F(CliRenderBatch, CameraAndBackgroundAsForOneStream) {
  write_synthetic_fap(path("in/a.fap"), 5);
  const std::string view = " --quiet --size 160x120 --camera side --background '#C03020'";
  Ran batch = run("render " + quote(path("in/a.fap")) + view + " --out-dir " + quote(path("out")));
  ASSERT_EQ(batch.code, 0) << batch.err;
  Ran one = run("render " + quote(path("in/a.fap")) + view + " -o " + quote(path("a_alone.mp4")));
  ASSERT_EQ(one.code, 0) << one.err;
  Ran plain = run("render " + quote(path("in/a.fap")) + " --quiet --size 160x120 -o " +
                  quote(path("a_plain.mp4")));
  ASSERT_EQ(plain.code, 0) << plain.err;
  const auto x = check_media(path("out/a.mp4"), {2});
  const auto y = check_media(path("a_alone.mp4"), {2});
  const auto z = check_media(path("a_plain.mp4"), {2});
  ASSERT_EQ(x.frames.size(), 1u);
  ASSERT_EQ(y.frames.size(), 1u);
  ASSERT_EQ(z.frames.size(), 1u);
  EXPECT_EQ(x.frames[0], y.frames[0])
      << psnr_rgb(x.frames[0].data(), y.frames[0].data(), 160, 120) << " dB";
  EXPECT_NE(x.frames[0], z.frames[0]) << "the view options changed nothing";
  // A bad option is a usage error before anything is rendered.
  Ran bad =
      run("render " + quote(path("in/a.fap")) + " --camera top --out-dir " + quote(path("out2")));
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(path("out2")));
}

TEST_F(CliRenderBatch, FailingStreamsAreReportedAndTheOthersRender) {
  write_synthetic_fap(path("in/a.fap"), 5);
  {
    std::ofstream f(path("in/bad.fap"));
    f << "2.1 bad 25 2\n" << std::string(67 * 2, ' ') << "\nnot a frame\n";
  }
  write_synthetic_fap(path("in/noisy.fap"), 5);
  {
    std::ofstream f(path("audio/noisy.wav"));
    f << "RIFF but not really a WAV file";
  }
  write_synthetic_fap(path("in/z.fap"), 6);
  Ran r = run("render " + quote(path("in/a.fap")) + " " + quote(path("in/bad.fap")) + " " +
              quote(path("in/missing.fap")) + " " + quote(path("in/noisy.fap")) + " " +
              quote(path("in/z.fap")) + " --size 64x48 --out-dir " + quote(path("out")) +
              " --audio-dir " + quote(path("audio")));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("bad.fap:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("missing.fap"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("noisy.wav"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no output written to " + path("out/bad.mp4")), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 of 5 streams rendered"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("3 failed"), std::string::npos) << r.err;
  // Nothing half-written: only the good streams' files.
  EXPECT_EQ(entries("out"), (std::vector<std::string>{"a.mp4", "z.mp4"}));
  EXPECT_EQ(check_media(path("out/z.mp4")).video.decoded_frames, 6);
}

// The coefficients go where one stream's render puts them (--cache-dir, else
// M4FACE_CACHE_DIR, ...), never beside the face: the batch wrote them beside the face.
TEST_F(CliRenderBatch, CoefficientsGoToTheCacheFolder) {
  write_synthetic_fap(path("in/a.fap"), 3);
  write_synthetic_fap(path("in/b.fap"), 3);
  auto cache_files = [&](const std::string& sub) {
    int n = 0;
    if (!std::filesystem::exists(path(sub))) return n;
    for (const auto& e : std::filesystem::directory_iterator(path(sub)))
      n += e.path().filename().string().rfind("m4face-deform-", 0) == 0;
    return n;
  };
  const std::string args = "render " + quote(path("in/a.fap")) + " " + quote(path("in/b.fap")) +
                           " --size 64x48 --quiet --out-dir " + quote(path("out"));
  Ran r = run(args + " --cache-dir " + quote(path("opt")), "",
              "M4FACE_CACHE_DIR=" + quote(path("env")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(cache_files("opt"), 1);
  EXPECT_EQ(cache_files("env"), 0);
  r = run(args, "", "M4FACE_CACHE_DIR=" + quote(path("env")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(cache_files("env"), 1);
}

TEST_F(CliRenderBatch, UsageErrors) {
  write_synthetic_fap(path("in/a.fap"), 3);
  write_synthetic_fap(path("in/b.fap"), 3);
  std::filesystem::create_directories(dir_ / "other");
  write_synthetic_fap(path("other/a.fap"), 3);
  const std::string ab = quote(path("in/a.fap")) + " " + quote(path("in/b.fap"));
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {ab + " -o x.mp4", "give --out-dir"},
      {ab + " --out-dir " + quote(path("out")) + " -o x.mp4", "-o names one output"},
      {ab + " --out-dir " + quote(path("out")) + " --audio a.wav", "use --audio-dir"},
      {ab + " --out-dir " + quote(path("out")) + " --png-dir p", "--png-dir"},
      {quote(path("in/a.fap")) + " " + quote(path("other/a.fap")) + " --out-dir " +
           quote(path("out")),
       "would both write a.mp4"},
      {ab + " --out-dir " + quote(path("out")) + " --audio-dir " + quote(path("nowhere")),
       "not a folder"},
      {"- " + quote(path("in/a.fap")) + " --out-dir " + quote(path("out")), "stdin"},
      // The same settings rules as one stream's render (check_render_settings).
      {ab + " --out-dir " + quote(path("out")) + " --fps 500", "up to 240"},
      {ab + " --out-dir " + quote(path("out")) + " --fps 0", "above 0"},
      {ab + " --out-dir " + quote(path("out")) + " --samples 3", "--samples must be 1, 2, 4 or 8"},
  };
  for (const Case& c : cases) {
    Ran r = run("render " + c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out"));
}

// The README's GNU parallel form, on a few streams: one `m4face render` per stream, two
// at a time.
TEST_F(CliRenderBatch, GnuParallelForm) {
  if (std::system("command -v parallel >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "GNU parallel is not installed (Debian: parallel; tools/setup.sh)";
  for (const char* name : {"s1", "s2", "s3"})
    write_synthetic_fap(path(std::string("in/") + name + ".fap"), 4);
  write_wav(path("audio/s2.wav"), 16000, 1, 4 / 25.0);
  std::filesystem::create_directories(dir_ / "out");
  // As in the README (with the test's folders and a small size).
  const std::string cmd =
      "cd " + quote(dir_.string()) + " && parallel --will-cite --halt soon,fail=1 -j 2 " +
      quote(M4FACE_CLI_PATH) +
      " render {} --quiet --size 64x48 -o out/{/.}.mp4 '$(test -f audio/{/.}.wav && echo "
      "--audio audio/{/.}.wav)' ::: in/*.fap";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  EXPECT_EQ(entries("out"), (std::vector<std::string>{"s1.mp4", "s2.mp4", "s3.mp4"}));
  EXPECT_EQ(check_media(path("out/s1.mp4")).video.decoded_frames, 4);
  EXPECT_EQ(check_media(path("out/s2.mp4")).audio.codec, "aac");
  EXPECT_EQ(check_media(path("out/s3.mp4")).audio.codec, "");
}

}  // namespace
}  // namespace m4face::cli_player_test
