// `m4face render` through the built program: the MP4 is checked with the FFmpeg libraries
// (streams, codecs, decoded frame count, frame rate, durations), a video frame is compared
// with a still rendered through the library API, and failed or interrupted runs must leave
// no file behind.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "cli_player_util.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/render/image.h"
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "media_check.h"

extern char** environ;

namespace m4face::cli_player_test {
namespace {

using video::testing::check_media;
using video::testing::psnr_rgb;
using video::testing::write_wav;

class CliRender : public CliPlayerTest {};

TEST_F(CliRender, SyntheticStreamWithAudio) {
  write_synthetic_fap(path("talk.fap"), 20);
  write_wav(path("talk.wav"), 44100, 2, 0.8);
  Ran r = run("render " + quote(path("talk.fap")) + " --audio " + quote(path("talk.wav")) +
              " --size 160x120 -o " + quote(path("talk.mp4")));
  ASSERT_EQ(r.code, 0) << r.err;
  // Not a terminal: no progress bar, only the summary line.
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("20 frames at 25 fps"), std::string::npos) << r.err;
  const auto m = check_media(path("talk.mp4"));
  ASSERT_EQ(m.error, "");
  EXPECT_EQ(m.video.codec, "h264");
  EXPECT_EQ(m.video.width, 160);
  EXPECT_EQ(m.video.height, 120);
  EXPECT_EQ(m.video.decoded_frames, 20);
  EXPECT_DOUBLE_EQ(m.video.frame_rate, 25);
  EXPECT_NEAR(m.video.duration, 0.8, 1e-3);
  EXPECT_EQ(m.audio.codec, "aac");
  EXPECT_EQ(m.audio.sample_rate, 44100);
  EXPECT_NEAR(m.audio.duration, 0.8, 1.0 / 25);
  EXPECT_NEAR(m.audio.start, m.video.start, 1e-3);
  EXPECT_EQ(entries(), (std::vector<std::string>{"talk.fap", "talk.mp4", "talk.wav"}));
}

TEST_F(CliRender, SharedSampleWithItsAudio) {
  const auto fap = shared_sample("anger.fap"), wav = shared_sample("sample.wav");
  if (!std::filesystem::exists(fap) || !std::filesystem::exists(wav))
    GTEST_SKIP() << fap << " or " << wav << " is absent";
  Ran r = run("render " + quote(fap.string()) + " --audio " + quote(wav.string()) +
              " --size 320x240 --quiet -o " + quote(path("anger.mp4")));
  ASSERT_EQ(r.code, 0) << r.err;
  // --quiet: no progress bar and no summary (the driver's warnings about the stream stay).
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("frames at"), std::string::npos) << r.err;
  const auto m = check_media(path("anger.mp4"));
  ASSERT_EQ(m.error, "");
  // 108 frames at 25 fps: 4.32 s; the 4.29 s of speech is padded with silence.
  EXPECT_EQ(m.video.codec, "h264");
  EXPECT_EQ(m.video.decoded_frames, 108);
  EXPECT_DOUBLE_EQ(m.video.frame_rate, 25);
  EXPECT_NEAR(m.video.duration, 4.32, 1e-3);
  EXPECT_EQ(m.audio.codec, "aac");
  EXPECT_EQ(m.audio.channels, 1);
  EXPECT_NEAR(m.audio.duration, m.video.duration, 1.0 / 25);
}

TEST_F(CliRender, LongerAudioHoldsTheLastFrameOrIsCut) {
  write_synthetic_fap(path("talk.fap"), 10);  // 0.4 s
  write_wav(path("long.wav"), 48000, 1, 1.0);
  Ran hold = run("render " + quote(path("talk.fap")) + " --audio " + quote(path("long.wav")) +
                 " --size 64x48 -o " + quote(path("hold.mp4")));
  ASSERT_EQ(hold.code, 0) << hold.err;
  EXPECT_NE(hold.err.find("last frame held 15 more frames"), std::string::npos) << hold.err;
  const auto h = check_media(path("hold.mp4"));
  EXPECT_EQ(h.video.decoded_frames, 25);
  EXPECT_NEAR(h.audio.duration, 1.0, 1.0 / 25);
  Ran cut = run("render " + quote(path("talk.fap")) + " --audio " + quote(path("long.wav")) +
                " --audio-tail cut --size 64x48 -o " + quote(path("cut.mp4")));
  ASSERT_EQ(cut.code, 0) << cut.err;
  const auto c = check_media(path("cut.mp4"));
  EXPECT_EQ(c.video.decoded_frames, 10);
  EXPECT_NEAR(c.video.duration, 0.4, 1e-3);
  EXPECT_NEAR(c.audio.duration, 0.4, 1.0 / 25);
}

// M4FACE_TIMINGS=1 says where the time went: every phase before the first frame, the
// frame loop with each thread's CPU and the idle cores; without it, nothing is said.
TEST_F(CliRender, TimingsNameEveryPhase) {
  write_synthetic_fap(path("talk.fap"), 6);
  write_wav(path("talk.wav"), 16000, 1, 6 / 25.0);
  const std::string args = "render " + quote(path("talk.fap")) + " --audio " +
                           quote(path("talk.wav")) + " --size 64x48 --quiet -o " +
                           quote(path("t.mp4"));
  Ran r = run(args, "", "M4FACE_TIMINGS=1");
  ASSERT_EQ(r.code, 0) << r.err;
  // This thread's phases in their order; the MP4 writer's and the GL thread's overlap them.
  size_t at = 0;
  for (const char* phase :
       {"before main", "stream read", "face loaded", "driver", "waited for the MP4 writer",
        "waited for the GL thread", "first frame: drawn", "first frame: rasterised",
        "first frame encoded", "the other frames", "frame loop"}) {
    const size_t found = r.err.find(phase, at);
    EXPECT_NE(found, std::string::npos) << phase << " after byte " << at << " of\n" << r.err;
    if (found != std::string::npos) at = found;
  }
  for (const char* phase :
       {"MP4 writer thread: video module (FFmpeg) loaded", "MP4 writer thread: audio input",
        "MP4 writer thread: video encoder", "MP4 writer thread: muxer", "GL thread: library load",
        "GL thread: shaders compiled", "GL thread: face upload, a first frame"})
    EXPECT_NE(r.err.find(phase), std::string::npos) << phase << " in\n" << r.err;
  EXPECT_NE(r.err.find(", CPU "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" cores (idle to it: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("  thread "), std::string::npos) << r.err;
  EXPECT_EQ(check_media(path("t.mp4")).video.decoded_frames, 6);
  for (const char* off : {"M4FACE_TIMINGS=0", "M4FACE_TIMINGS=", "env -u M4FACE_TIMINGS"}) {
    Ran quiet = run(args, "", off);
    ASSERT_EQ(quiet.code, 0) << quiet.err;
    EXPECT_EQ(quiet.err, "") << off;
  }
}

// The program opens FFmpeg and the speech engines through their modules
// (player/video/module, player/speech/module) only when a command needs them: not linked, and a
// missing module is a clear error naming the file that leaves no output, while commands without
// media still work.
TEST_F(CliRender, VideoModuleIsLoadedOnlyWhenNeeded) {
  Ran ldd = run("", "", "ldd");  // `ldd m4face`
  ASSERT_EQ(ldd.code, 0) << ldd.err;
  ASSERT_NE(ldd.out.find("libstdc++"), std::string::npos) << ldd.out;
  for (const char* lib : {"libavcodec", "libavformat", "libavutil", "libswscale", "libSDL2",
                          "libx264", "libyuv", "libespeak-ng", "libpocketsphinx"})
    EXPECT_EQ(ldd.out.find(lib), std::string::npos) << lib << " in\n" << ldd.out;
  // The video module links FFmpeg but not SDL2 (and its ~23 libraries: PulseAudio, ALSA,
  // Wayland, ...): only `play --audio` needs it, and opens it then (audio_player.cpp).
  std::string module_ldd;
  {
    FILE* p = popen(("ldd " + quote(M4FACE_VIDEO_MODULE_PATH)).c_str(), "r");
    ASSERT_NE(p, nullptr);
    char buf[4096];
    for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) module_ldd.append(buf, n);
    ASSERT_EQ(pclose(p), 0) << module_ldd;
  }
  ASSERT_NE(module_ldd.find("libavcodec"), std::string::npos) << module_ldd;
  for (const char* lib : {"libSDL2", "libpulse", "libasound", "libwayland"})
    EXPECT_EQ(module_ldd.find(lib), std::string::npos) << lib << " in\n" << module_ldd;

  write_synthetic_fap(path("talk.fap"), 3);
  const std::string missing = path("no_modules");
  Ran r =
      run("render " + quote(path("talk.fap")) + " --size 64x48 --quiet -o " + quote(path("t.mp4")),
          "", "M4FACE_MODULE_DIR=" + quote(missing));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find(missing + "/libm4face_video.so: cannot load the video module"),
            std::string::npos)
      << r.err;
  Ran png = run("render " + quote(path("talk.fap")) + " --size 64x48 --quiet --png-dir " +
                    quote(path("frames")),
                "", "M4FACE_MODULE_DIR=" + quote(missing));
  EXPECT_EQ(png.code, 1) << png.err;
  EXPECT_NE(png.err.find("libm4face_video.so"), std::string::npos) << png.err;
  EXPECT_EQ(entries(), (std::vector<std::string>{"talk.fap"}));
  Ran info = run("info " + quote(path("talk.fap")), "", "M4FACE_MODULE_DIR=" + quote(missing));
  EXPECT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.out.find("3"), std::string::npos) << info.out;
  Ran say = run("say hello --size 64x48 --quiet -o " + quote(path("say.mp4")), "",
                "M4FACE_MODULE_DIR=" + quote(missing));
  EXPECT_EQ(say.code, 1) << say.err;
  EXPECT_NE(say.err.find(missing + "/libm4face_speech.so: cannot load the speech module"),
            std::string::npos)
      << say.err;
  EXPECT_EQ(entries(), (std::vector<std::string>{"talk.fap"}));
  // And with the module where the build puts it, the same render works.
  Ran ok =
      run("render " + quote(path("talk.fap")) + " --size 64x48 --quiet -o " + quote(path("t.mp4")));
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(check_media(path("t.mp4")).video.decoded_frames, 3);
}

TEST_F(CliRender, OutputRateResamplesTheStream) {
  write_synthetic_fap(path("talk.fap"), 20);  // 0.8 s
  Ran r = run("render " + quote(path("talk.fap")) + " --fps 50 --size 64x48 -o " +
              quote(path("talk.mp4")));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto m = check_media(path("talk.mp4"));
  EXPECT_EQ(m.video.decoded_frames, 40);
  EXPECT_DOUBLE_EQ(m.video.frame_rate, 50);
  EXPECT_NEAR(m.video.duration, 0.8, 1e-3);
  EXPECT_EQ(m.audio.codec, "");
  Ran ntsc = run("render " + quote(path("talk.fap")) + " --fps 29.97 --size 64x48 -o " +
                 quote(path("ntsc.mp4")));
  ASSERT_EQ(ntsc.code, 0) << ntsc.err;
  const auto n = check_media(path("ntsc.mp4"));
  EXPECT_EQ(n.video.decoded_frames, 24);  // k / 29.97 < 0.8 for k = 0..23
  EXPECT_NEAR(n.video.frame_rate, 30000.0 / 1001, 1e-6);
}

TEST_F(CliRender, StdinIsReadInFull) {
  write_synthetic_fap(path("talk.fap"), 15);
  Ran r = run("render - --size 64x48 -o " + quote(path("talk.mp4")), path("talk.fap"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(check_media(path("talk.mp4")).video.decoded_frames, 15);
  // A bad stream on stdin is reported as "-", not as the temporary copy.
  std::ofstream(path("bad.fap")) << "2.1 bad 25 1\n1 0 0\n";
  Ran bad = run("render - --size 64x48 -o " + quote(path("bad.mp4")), path("bad.fap"));
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("-:2:"), std::string::npos) << bad.err;
  EXPECT_EQ(bad.err.find("m4face-stdin"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(path("bad.mp4")));
}

// Frame k of the MP4 is the picture the library renders for the stream at t = k / fps:
// the --png-dir frame matches a still rendered through the API (driver + render_still)
// and is clearly closer to it than its neighbours are, and the decoded video frame is
// within the encoder's loss of the still and closer to it than the neighbouring frames.
// The renderer settings of `m4face render` on the default head, through a talking
// stream: front-facing triangles first, each group reordered for vertex reuse (the
// defaults), gives the picture of the face's own triangle order bit for bit (only exact depth ties
// could differ; the head has none).
TEST_F(CliRender, HeadPictureDoesNotDependOnTriangleOrder) {
  auto face = face::load_default_face();
  if (!face.ok()) GTEST_SKIP() << "default head not built: " << face.error().to_string();
  write_synthetic_fap(path("talk.fap"), 20);
  auto stream = codec::open_fap_stream(path("talk.fap"));
  ASSERT_TRUE(stream.ok());
  auto driver = drive::Driver::create(*face);
  ASSERT_TRUE(driver.ok()) << driver.error().to_string();
  auto ctx = render::OffscreenContext::create(640, 480);
  ASSERT_TRUE(ctx.ok()) << ctx.error().to_string();
  std::vector<render::Renderer> renderers;
  for (bool front_first : {false, true}) {
    render::RendererSettings rs;
    rs.samples = 1;
    rs.front_faces_first = front_first;
    rs.vertex_reuse_order = front_first;  // false, false: the face's own order
    auto r = render::Renderer::create(ctx->get_proc_address(), rs);
    ASSERT_TRUE(r.ok()) << r.error().to_string();
    ASSERT_TRUE(r->set_face(*face).ok());
    renderers.push_back(std::move(*r));
  }
  drive::FapSampler sampler(**stream);
  drive::FapValues values;
  std::vector<float> pos(face->positions.size());
  for (int i = 0; i < 20; i += 3) {
    auto more = sampler.sample(i / 25.0, values);
    ASSERT_TRUE(more.ok() && *more);
    (*driver)->apply(values, pos, {});
    render::Image pictures[2];
    for (int k = 0; k < 2; ++k) {
      ASSERT_TRUE(renderers[k].draw(pos, {}, {}, ctx->target()).ok());
      auto im = ctx->read_image();
      ASSERT_TRUE(im.ok());
      pictures[k] = std::move(*im);
    }
    const render::ImageDiff d = render::compare_images(pictures[1], pictures[0], 0);
    EXPECT_EQ(d.pixels_over, 0) << "frame " << i << ": max diff " << d.max_abs_diff;
  }
}

TEST_F(CliRender, VideoFrameMatchesTheStillOfTheSameFrame) {
  auto face = face::load_default_face();
  if (!face.ok()) GTEST_SKIP() << "default head not built: " << face.error().to_string();
  write_synthetic_fap(path("talk.fap"), 20);
  // --samples 4: render_still draws with the renderer's default multisampling.
  Ran r =
      run("render " + quote(path("talk.fap")) + " --size 320x240 --samples 4 --quiet --png-dir " +
          quote(path("png")) + " -o " + quote(path("talk.mp4")));
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(entries("png").size(), 20u);
  const int k = 5;  // the jaw is opening fast here (sine, period 20 frames)

  auto stream = codec::open_fap_stream(path("talk.fap"));
  ASSERT_TRUE(stream.ok());
  auto driver = drive::Driver::create(*face);
  ASSERT_TRUE(driver.ok()) << driver.error().to_string();
  drive::FapSampler sampler(**stream);
  drive::FapValues values;
  std::vector<float> pos(face->positions.size());
  for (int i = 0; i <= k; ++i) {  // frame by frame, as the command does
    auto more = sampler.sample(i / 25.0, values);
    ASSERT_TRUE(more.ok() && *more);
    (*driver)->apply(values, pos, {});
  }
  auto still = render::render_still(*face, pos, {}, 320, 240);
  ASSERT_TRUE(still.ok()) << still.error().to_string();

  auto png = render::read_png(path("png/frame_000005.png"));
  ASSERT_TRUE(png.ok()) << png.error().to_string();
  ASSERT_EQ(png->width, 320);
  ASSERT_EQ(png->height, 240);
  // The PNG frames are RGB; compare colour. The frame is the still of frame k (about 39 dB
  // here; small differences remain around the lips), far from its neighbours (about 28 dB).
  const double png_same = psnr_rgb(png->rgba.data(), still->rgba.data(), 320, 240);
  EXPECT_GT(png_same, 35.0);
  for (int n : {k - 1, k + 1}) {
    char name[64];
    std::snprintf(name, sizeof name, "png/frame_%06d.png", n);
    auto other = render::read_png(path(name));
    ASSERT_TRUE(other.ok()) << other.error().to_string();
    EXPECT_GT(png_same, psnr_rgb(other->rgba.data(), still->rgba.data(), 320, 240) + 5) << name;
  }
  if (HasFailure()) (void)render::write_png(path("still.png"), *still);  // to look at

  const auto m = check_media(path("talk.mp4"), {k - 2, k, k + 2});
  ASSERT_EQ(m.frames.size(), 3u);
  const double same = psnr_rgb(m.frames[1].data(), still->rgba.data(), 320, 240);
  EXPECT_GT(same, 32.0);
  EXPECT_GT(same, psnr_rgb(m.frames[0].data(), still->rgba.data(), 320, 240) + 3);
  EXPECT_GT(same, psnr_rgb(m.frames[2].data(), still->rgba.data(), 320, 240) + 3);
}

TEST_F(CliRender, PngOnly) {
  write_synthetic_fap(path("talk.fap"), 4);
  Ran r =
      run("render " + quote(path("talk.fap")) + " --size 64x48 --png-dir " + quote(path("png")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(entries("png"), (std::vector<std::string>{"frame_000000.png", "frame_000001.png",
                                                      "frame_000002.png", "frame_000003.png"}));
}

// The camera options and a background colour reach the frames: the corners are the
// colour, and the three-quarter camera moves the head off the picture's centre line.
TEST_F(CliRender, CameraAndBackground) {
  write_synthetic_fap(path("talk.fap"), 1);
  Ran r = run("render " + quote(path("talk.fap")) + " --size 96x72 --png-dir " + quote(path("a")) +
              " --background '#4080c0' --camera bust --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  auto a = render::read_png(path("a/frame_000000.png"));
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->pixel(0, 0)[0], 0x40);
  EXPECT_EQ(a->pixel(95, 71)[2], 0xc0);
  r = run("render " + quote(path("talk.fap")) + " --size 96x72 --png-dir " + quote(path("b")) +
          " --camera three-quarter --yaw 10 --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  auto b = render::read_png(path("b/frame_000000.png"));
  ASSERT_TRUE(b.ok());
  EXPECT_NE(a->rgba, b->rgba);
}

// Bad input fails before any frame is rendered, with a message naming the problem, and
// leaves the folder as it was.
TEST_F(CliRender, BadInputFailsEarlyAndLeavesNothing) {
  write_synthetic_fap(path("talk.fap"), 5);
  std::ofstream(path("notaudio.wav")) << "this is not a sound file\n";
  const std::string out = " -o " + quote(path("out.mp4"));
  const std::string fap = quote(path("talk.fap"));
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"render " + fap + " --audio " + quote(path("notaudio.wav")) + out, 1, "notaudio.wav"},
      {"render " + fap + " --audio " + quote(path("missing.wav")) + out, 1, "missing.wav"},
      {"render " + fap + " --size 641x480" + out, 2, "641"},
      {"render " + fap + " --size 3840x2160" + out, 2, "1920x1080"},
      {"render " + fap + " --size big" + out, 2, "--size"},
      {"render " + fap + " --fps 0" + out, 2, "--fps"},  // leave --fps out for the stream's rate
      {"render " + fap + " --fps -3" + out, 2, "--fps"},
      {"render " + quote(path("missing.fap")) + out, 1, "missing.fap"},
      {"render " + fap + " --crf 80" + out, 2, "CRF"},
      {"render " + fap + " --preset warp" + out, 2, "warp"},
      {"render " + fap + " -o " + quote(path("no/such/folder/out.mp4")), 1, "no/such/folder"},
      {"render " + fap + " -o " + quote(dir_.string()), 2,
       "folder"},  // a usage error, as for export
      {"render " + fap, 2, "-o"},
      {"render " + fap + " --camera top" + out, 2, "--camera"},
      {"render " + fap + " --yaw 400" + out, 2, "--yaw"},
      {"render " + fap + " --background '#12'" + out, 2, "#12"},
      {"render " + fap + " --background " + quote(path("missing.png")) + out, 1, "missing.png"},
      {"render " + fap + " --background " + quote(path("talk.fap")) + out, 1, "talk.fap"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const bool sized = c.args.find("--size") != std::string::npos;
    Ran r = run(c.args + (sized ? "" : " --size 64x48") + " --quiet");
    EXPECT_EQ(r.code, c.code) << r.err;
    if (c.code != 0) {
      EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
      EXPECT_EQ(entries(), (std::vector<std::string>{"notaudio.wav", "talk.fap"}));
    } else {
      std::filesystem::remove(path("out.mp4"));
    }
  }
  std::ofstream(path("corrupt.fap")) << "2.1 corrupt 25 2\n0 1 zz\n";
  Ran r = run("render " + quote(path("corrupt.fap")) + " --size 64x48" + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("corrupt.fap:2"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("out.mp4")));
}

// Ctrl-C in the middle of a render: exit status 1, a message, and no output file nor
// temporary file (MP4 or PNG frames) left in the folder.
TEST_F(CliRender, InterruptedRunLeavesNoFile) {
  write_synthetic_fap(path("long.fap"), 5000);  // 200 s: far longer than the test waits
  std::filesystem::create_directories(path("out"));
  const std::string err = path("stderr.txt");
  const std::string cmd = "exec " + quote(M4FACE_CLI_PATH) + " render " + quote(path("long.fap")) +
                          " --size 320x240 --png-dir " + quote(path("out/png")) + " -o " +
                          quote(path("out/long.mp4")) + " 2>" + quote(err);
  const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
  // Wait until frames are being written (the PNG folder fills), then interrupt.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if (std::filesystem::exists(path("out/png")) && entries("out/png").size() >= 10) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GE(entries("out/png").size(), 10u);
  ASSERT_EQ(kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string message = slurp(err);
  EXPECT_NE(message.find("interrupted by SIGINT"), std::string::npos) << message;
  // The PNG writer removes the frames it wrote and the folder it created.
  EXPECT_TRUE(entries("out").empty());
}

}  // namespace
}  // namespace m4face::cli_player_test
