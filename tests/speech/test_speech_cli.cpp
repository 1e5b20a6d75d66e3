// `m4face say`, `m4face lipsync` and `m4face play --say` through the built program: the
// MP4's audio and video agree, the streams start and end at rest, and bad input (empty
// text, unknown voice, unreadable audio) fails clearly and leaves no file.
#include <cmath>

#include "../cli_player/cli_player_util.h"
#include "m4face/codec/stream.h"
#include "m4face/speech/audio_io.h"
#include "media_check.h"

namespace m4face::cli_player_test {
namespace {

using video::testing::check_media;

class CliSpeech : public CliPlayerTest {
 protected:
  std::vector<codec::FapFrame> read_fap(const std::string& p) {
    std::vector<codec::FapFrame> frames;
    auto s = codec::open_fap_stream(p);
    EXPECT_TRUE(s.ok());
    if (!s.ok()) return frames;
    codec::FapFrame f;
    while (true) {
      auto more = (*s)->next(f);
      EXPECT_TRUE(more.ok());
      if (!more.ok() || !*more) break;
      frames.push_back(f);
    }
    return frames;
  }
  static bool at_rest(const codec::FapFrame& f) {
    for (int fap = 3; fap <= 68; ++fap)
      if (f.has(fap) && f.get(fap) != 0) return false;
    return true;
  }
};

TEST_F(CliSpeech, SayRendersTheTalkingHeadWithItsSpeech) {
  Ran r = run("say 'Hello, my name is Bob.' --size 160x120 --expression joy:0.6 -o " +
              quote(path("hello.mp4")));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("frames at 25 fps"), std::string::npos) << r.err;
  const auto m = check_media(path("hello.mp4"));
  ASSERT_EQ(m.error, "");
  EXPECT_EQ(m.video.codec, "h264");
  EXPECT_EQ(m.audio.codec, "aac");
  EXPECT_GT(m.audio.sample_rate, 0);  // the writer's AAC rate
  EXPECT_GT(m.video.duration, 1.5);
  EXPECT_NEAR(m.audio.duration, m.video.duration, 1.0 / 25);
  EXPECT_NEAR(static_cast<double>(m.video.decoded_frames), m.video.duration * 25, 0.5);
  EXPECT_EQ(entries(), std::vector<std::string>{"hello.mp4"});  // nothing else left behind
}

TEST_F(CliSpeech, SayWritesTheStreamAndTheSpeech) {
  Ran r = run("say --text-file - --voice en --rate 200 --still --fap " + quote(path("s.fap")) +
                  " --wav " + quote(path("s.wav")),
              "", "echo 'The birch canoe slid on the smooth planks.' |");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto frames = read_fap(path("s.fap"));
  ASSERT_GT(frames.size(), 40u);
  EXPECT_TRUE(at_rest(frames.front()));
  EXPECT_TRUE(at_rest(frames.back()));
  for (const auto& f : frames) EXPECT_FALSE(f.has(19) && f.get(19) != 0);  // --still: no blink
  auto audio = speech::read_audio_mono(path("s.wav"), 22050);
  ASSERT_TRUE(audio.ok()) << audio.error().to_string();
  const double seconds = static_cast<double>(audio->size()) / 22050;
  EXPECT_NEAR(seconds, static_cast<double>(frames.size()) / 25, 1.0 / 25);
}

TEST_F(CliSpeech, SayRejectsBadInputAndLeavesNoFile) {
  struct Case {
    std::string args, message;
    int code;
  };
  const std::vector<Case> cases = {
      {"say '' -o " + quote(path("a.mp4")) + " --fap " + quote(path("a.fap")), "no text", 1},
      {"say '   ' --wav " + quote(path("a.wav")), "no text", 1},
      {"say hello --voice xx-nope -o " + quote(path("a.mp4")) + " --wav " + quote(path("a.wav")),
       "unknown espeak-ng voice \"xx-nope\"", 1},
      {"say hello --rate 5 -o " + quote(path("a.mp4")), "80..450", 2},
      {"say hello --expression glee -o " + quote(path("a.mp4")), "unknown expression", 2},
      {"say hello", "give -o", 2},
      {"say --text-file " + quote(path("missing.txt")) + " -o " + quote(path("a.mp4")),
       "missing.txt", 1},
  };
  for (const Case& c : cases) {
    Ran r = run(c.args);
    EXPECT_EQ(r.code, c.code) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_TRUE(entries().empty()) << c.args;
  }
}

// --text-file reads at most 1 MiB (before: /dev/zero was read until memory ran out, and
// say hung), and --fps takes render's rates (before: nan and 0 were taken, say rendered
// at 25 fps, and -1 and 500 got two different messages).
TEST_F(CliSpeech, TextFilesAreBoundedAndRatesChecked) {
  const std::string limit = memory_limit(2000000) + " timeout 60";
  for (const char* cmd :
       {"say --text-file /dev/zero --fap ", "lipsync /dev/null --text-file /dev/zero -o "}) {
    const Ran r = run(cmd + quote(path("a.fap")), "", limit);
    EXPECT_EQ(r.code, 1) << cmd << "\n" << r.err;
    EXPECT_NE(r.err.find("/dev/zero: the "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(" is larger than 1048576 bytes"), std::string::npos) << r.err;
  }
  for (const char* fps : {"nan", "0", "-1", "500"})
    for (const char* cmd : {"say hello --fap ", "lipsync /dev/null -o "}) {
      const Ran r = run(std::string(cmd) + quote(path("a.fap")) + " --fps " + fps);
      EXPECT_EQ(r.code, 2) << cmd << fps << "\n" << r.err;
      EXPECT_NE(r.err.find("--fps must be a frame rate above 0 and up to 240"), std::string::npos)
          << r.err;
    }
  EXPECT_TRUE(entries().empty());
  std::ofstream(path("t.txt")) << "Hello there.";
  EXPECT_EQ(run("say --text-file " + quote(path("t.txt")) + " --fap " + quote(path("a.fap"))).code,
            0);
}

TEST_F(CliSpeech, LipsyncMakesAStreamAndAVideoFromRecordedSpeech) {
  const std::string text = "My mother made a warm apple pie.";
  ASSERT_EQ(run("say " + quote(text) + " --wav " + quote(path("speech.wav"))).code, 0);
  // Any format FFmpeg decodes: a FLAC copy, when the ffmpeg program is there.
  std::string input = path("speech.wav");
  if (video::testing::have_ffmpeg_cli() &&
      std::system(("ffmpeg -loglevel error -i " + quote(input) + " " + quote(path("speech.flac")))
                      .c_str()) == 0)
    input = path("speech.flac");
  Ran a = run("lipsync " + quote(input) + " --text " + quote(text) + " --still -o " +
              quote(path("aligned.fap")) + " --phonemes " + quote(path("phones.txt")));
  ASSERT_EQ(a.code, 0) << a.err;
  const auto frames = read_fap(path("aligned.fap"));
  ASSERT_GT(frames.size(), 30u);
  EXPECT_TRUE(at_rest(frames.front()));
  EXPECT_TRUE(at_rest(frames.back()));
  // The lead silence keeps the mouth closed (at rest).
  for (size_t k = 0; k < 5; ++k) EXPECT_LT(std::abs(frames[k].get(3)), 5) << k;
  const std::string phones = slurp(path("phones.txt"));
  EXPECT_NE(phones.find(" M PP\n"), std::string::npos) << phones;
  EXPECT_NE(phones.find(" P PP\n"), std::string::npos) << phones;
  EXPECT_NE(phones.find(" AY aa+ih\n"), std::string::npos) << phones;

  Ran v = run("lipsync " + quote(input) + " --size 160x120 -o " + quote(path("free.mp4")));
  ASSERT_EQ(v.code, 0) << v.err;
  const auto m = check_media(path("free.mp4"));
  ASSERT_EQ(m.error, "");
  EXPECT_NEAR(m.audio.duration, m.video.duration, 1.0 / 25);
  EXPECT_NEAR(m.video.duration, static_cast<double>(frames.size()) / 25, 1.0 / 25);
}

TEST_F(CliSpeech, LipsyncRejectsUnreadableAudioAndLeavesNoFile) {
  { std::ofstream(path("noise.wav")) << "not a sound file\n"; }
  for (const std::string out : {"out.fap", "out.mp4"}) {
    Ran r = run("lipsync " + quote(path("noise.wav")) + " -o " + quote(path(out)));
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("noise.wav"), std::string::npos) << r.err;
    EXPECT_EQ(entries(), std::vector<std::string>{"noise.wav"});
  }
  Ran m = run("lipsync " + quote(path("absent.wav")) + " -o " + quote(path("out.fap")));
  EXPECT_EQ(m.code, 1) << m.err;
  EXPECT_NE(m.err.find("absent.wav"), std::string::npos) << m.err;
  EXPECT_EQ(entries(), std::vector<std::string>{"noise.wav"});
}

TEST_F(CliSpeech, PlaySaysATextInTheWindow) {
  const char* d = std::getenv("DISPLAY");
  std::string prefix;
  if (!d || !*d) {
    if (std::system("command -v xvfb-run >/dev/null 2>&1") != 0) GTEST_SKIP() << "no display";
    prefix = "SDL_AUDIODRIVER=dummy xvfb-run -a -s '-screen 0 1280x1024x24'";
  }
  Ran r =
      run("play --say 'Hello.' --size 160x120 --frames 5 --screenshot " + quote(path("shot.png")),
          "", prefix);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(path("shot.png")));
  Ran bad = run("play --say '' --frames 1", "", prefix);
  EXPECT_EQ(bad.code, 1) << bad.err;
  EXPECT_NE(bad.err.find("no text"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace m4face::cli_player_test
