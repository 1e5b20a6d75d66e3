// Mp4Writer: streams, codecs, frame count, frame rate, durations and picture quality,
// checked by decoding the output with the FFmpeg libraries; the audio timing rules; the
// errors that must happen before any work; no output left behind on failure.
#include "m4face/video/mp4_writer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "m4face/video/audio_reader.h"
#include "media_check.h"

namespace m4face::video {
namespace {

using testing::check_media;
using testing::make_frame;
using testing::psnr_rgb;
using testing::TempDir;
using testing::write_wav;

constexpr double kFrame = 1.0 / 25;

Mp4Settings small_settings(const std::string& audio = "") {
  Mp4Settings s;
  s.frame.width = 320;
  s.frame.height = 240;
  s.audio_path = audio;
  return s;
}

void encode(const std::string& path, const Mp4Settings& s, int frames) {
  Result<std::unique_ptr<Mp4Writer>> w = Mp4Writer::open(path, s);
  ASSERT_TRUE(w.ok()) << w.error().to_string();
  for (int i = 0; i < frames; ++i) {
    std::vector<uint8_t> f = make_frame(s.frame, i);
    Status st = (*w)->write_frame(f.data());
    ASSERT_TRUE(st.ok()) << st.error().to_string();
  }
  Status st = (*w)->finish();
  ASSERT_TRUE(st.ok()) << st.error().to_string();
}

TEST(Mp4Writer, VideoAndAudioStreamsInSync) {
  TempDir dir("mp4_sync");
  write_wav(dir.file("a.wav"), 44100, 2, 2.0);
  const std::string out = dir.file("out.mp4");
  Mp4Settings s = small_settings(dir.file("a.wav"));
  encode(out, s, 50);
  testing::MediaCheck mc = check_media(out, {0, 24, 49});
  ASSERT_EQ(mc.error, "");
  EXPECT_NE(mc.container.find("mp4"), std::string::npos);
  EXPECT_EQ(mc.video.codec, "h264");
  EXPECT_EQ(mc.audio.codec, "aac");
  EXPECT_EQ(mc.video.width, 320);
  EXPECT_EQ(mc.video.height, 240);
  EXPECT_EQ(mc.video.decoded_frames, 50);
  EXPECT_NEAR(mc.video.frame_rate, 25.0, 1e-6);
  EXPECT_NEAR(mc.video.duration, 2.0, 1e-6);
  EXPECT_NEAR(mc.video.start, 0.0, 1e-6);
  EXPECT_NEAR(mc.audio.start, 0.0, 1e-6);
  EXPECT_NEAR(mc.audio.duration, mc.video.duration, 1e-3);
  EXPECT_EQ(mc.audio.sample_rate, 44100);
  EXPECT_EQ(mc.audio.channels, 2);
  EXPECT_NEAR(static_cast<double>(mc.audio.decoded_frames) / 44100, 2.0, kFrame);
  for (int k = 0; k < 3; ++k) {
    const int64_t index = std::array<int64_t, 3>{0, 24, 49}[static_cast<size_t>(k)];
    std::vector<uint8_t> ref = make_frame(s.frame, index);
    ASSERT_EQ(mc.frames[static_cast<size_t>(k)].size(), ref.size());
    EXPECT_GT(psnr_rgb(ref.data(), mc.frames[static_cast<size_t>(k)].data(), 320, 240), 35.0)
        << "frame " << index;
  }
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"a.wav", "out.mp4"}));
  // +faststart: the index (moov) comes before the media data (mdat).
  std::ifstream in(out, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_NE(bytes.find("mdat"), std::string::npos);
  EXPECT_LT(bytes.find("moov"), bytes.find("mdat"));
  // The temporary file's private mode does not stick to the output.
  const auto perms = std::filesystem::status(out).permissions();
  EXPECT_NE(perms & std::filesystem::perms::owner_read, std::filesystem::perms::none);
  EXPECT_EQ(perms & std::filesystem::perms::others_read,
            std::filesystem::status(dir.file("a.wav")).permissions() &
                std::filesystem::perms::others_read);
}

// A 20 ms tone burst at exactly 1.000 s must decode at 1.000 s: the encoder's priming
// samples are hidden by the edit list and the audio starts with the first frame.
TEST(Mp4Writer, AudioStartsWithTheFirstFrame) {
  TempDir dir("mp4_burst");
  std::vector<int16_t> pcm(48000 * 2, 0);
  for (int i = 48000; i < 48000 + 960; ++i) {
    pcm[static_cast<size_t>(i)] =
        static_cast<int16_t>(26000 * std::sin(2 * M_PI * 1000.0 * i / 48000));
  }
  testing::write_wav_pcm(dir.file("burst.wav"), 48000, 1, pcm);
  encode(dir.file("out.mp4"), small_settings(dir.file("burst.wav")), 50);
  testing::MediaCheck mc = check_media(dir.file("out.mp4"), {}, true);
  ASSERT_EQ(mc.error, "");
  size_t first = 0;
  while (first < mc.audio_samples.size() && std::fabs(mc.audio_samples[first]) < 0.3f) ++first;
  ASSERT_LT(first, mc.audio_samples.size());
  EXPECT_NEAR(static_cast<double>(first) / 48000, 1.0, 0.002);
}

TEST(Mp4Writer, BottomUpRowsAreFlipped) {
  TempDir dir("mp4_flip");
  Mp4Settings s = small_settings();
  s.frame.rows = RowOrder::kBottomUp;
  encode(dir.file("out.mp4"), s, 5);
  testing::MediaCheck mc = check_media(dir.file("out.mp4"), {3});
  ASSERT_EQ(mc.error, "");
  EXPECT_EQ(mc.audio.codec, "");
  EXPECT_EQ(mc.video.decoded_frames, 5);
  FrameFormat top = s.frame;
  top.rows = RowOrder::kTopDown;
  std::vector<uint8_t> ref = make_frame(top, 3);
  EXPECT_GT(psnr_rgb(ref.data(), mc.frames[0].data(), 320, 240), 35.0);
  // An unflipped reading would put the bright box in the wrong half: far from the reference.
  std::vector<uint8_t> upside_down(ref.size());
  for (int y = 0; y < 240; ++y) {
    std::copy_n(ref.data() + y * 1280, 1280, upside_down.data() + (239 - y) * 1280);
  }
  EXPECT_LT(psnr_rgb(upside_down.data(), mc.frames[0].data(), 320, 240), 20.0);
}

TEST(Mp4Writer, ShorterAudioIsPaddedWithSilence) {
  TempDir dir("mp4_pad");
  write_wav(dir.file("a.wav"), 48000, 1, 1.0);
  Mp4Settings s = small_settings(dir.file("a.wav"));
  encode(dir.file("out.mp4"), s, 50);
  testing::MediaCheck mc = check_media(dir.file("out.mp4"), {}, true);
  ASSERT_EQ(mc.error, "");
  EXPECT_EQ(mc.video.decoded_frames, 50);
  EXPECT_NEAR(mc.video.duration, 2.0, 1e-6);
  EXPECT_NEAR(mc.audio.duration, 2.0, 1e-3);
  EXPECT_EQ(mc.audio.channels, 1);
  ASSERT_GT(mc.audio_samples.size(), 96000u - 2048u);
  double loud = 0, tail = 0;
  for (size_t i = 4800; i < 43200; ++i)
    loud = std::max(loud, std::fabs(double{mc.audio_samples[i]}));
  for (size_t i = 52800; i < mc.audio_samples.size(); ++i) {
    tail = std::max(tail, std::fabs(double{mc.audio_samples[i]}));
  }
  EXPECT_GT(loud, 0.4);
  EXPECT_LT(tail, 0.01);
}

TEST(Mp4Writer, LongerAudioHoldsTheLastFrame) {
  TempDir dir("mp4_hold");
  write_wav(dir.file("a.wav"), 48000, 2, 3.0);
  Mp4Settings s = small_settings(dir.file("a.wav"));
  encode(dir.file("out.mp4"), s, 50);
  testing::MediaCheck mc = check_media(dir.file("out.mp4"), {49, 74});
  ASSERT_EQ(mc.error, "");
  EXPECT_EQ(mc.video.decoded_frames, 75);
  EXPECT_NEAR(mc.video.duration, 3.0, 1e-6);
  EXPECT_NEAR(mc.audio.duration, 3.0, 1e-3);
  std::vector<uint8_t> last = make_frame(s.frame, 49);
  EXPECT_GT(psnr_rgb(last.data(), mc.frames[0].data(), 320, 240), 35.0);
  EXPECT_GT(psnr_rgb(last.data(), mc.frames[1].data(), 320, 240), 35.0);
}

TEST(Mp4Writer, CancelWhileHoldingTheLastFrame) {
  TempDir dir("mp4_hold_interrupt");
  write_wav(dir.file("a.wav"), 48000, 2, 30.0);
  {
    std::atomic<bool> cancel{false};
    Mp4Settings ms = small_settings(dir.file("a.wav"));
    ms.cancel = &cancel;
    Result<std::unique_ptr<Mp4Writer>> w = Mp4Writer::open(dir.file("out.mp4"), ms);
    ASSERT_TRUE(w.ok());
    std::vector<uint8_t> f = make_frame((*w)->format(), 0);
    ASSERT_TRUE((*w)->write_frame(f.data()).ok());
    cancel = true;
    Status st = (*w)->finish();
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.error().message.find("cancelled"), std::string::npos);
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"a.wav"});
}

TEST(Mp4Writer, LongerAudioCanBeCut) {
  TempDir dir("mp4_cut");
  write_wav(dir.file("a.wav"), 16000, 1, 3.0);
  Mp4Settings s = small_settings(dir.file("a.wav"));
  s.audio_tail = AudioTail::kCut;
  encode(dir.file("out.mp4"), s, 50);
  testing::MediaCheck mc = check_media(dir.file("out.mp4"));
  ASSERT_EQ(mc.error, "");
  EXPECT_EQ(mc.video.decoded_frames, 50);
  EXPECT_NEAR(mc.video.duration, 2.0, 1e-6);
  EXPECT_NEAR(mc.audio.duration, 2.0, 1e-3);
  EXPECT_EQ(mc.audio.sample_rate, 48000);
}

TEST(Mp4Writer, OddAndOversizedFramesAreRejectedUpFront) {
  TempDir dir("mp4_size");
  for (auto [w, h] : {std::pair{321, 240}, std::pair{320, 241}, std::pair{2000, 1000},
                      std::pair{1920, 1200}, std::pair{8, 8}}) {
    Mp4Settings s = small_settings();
    s.frame.width = w;
    s.frame.height = h;
    Result<std::unique_ptr<Mp4Writer>> wr = Mp4Writer::open(dir.file("out.mp4"), s);
    ASSERT_FALSE(wr.ok()) << w << "x" << h;
    EXPECT_EQ(wr.error().kind, ErrorKind::kUsage);
    EXPECT_NE(wr.error().message.find(std::to_string(w) + "x" + std::to_string(h)),
              std::string::npos)
        << wr.error().message;
  }
  EXPECT_TRUE(dir.entries().empty());
  Mp4Settings portrait = small_settings();
  portrait.frame.width = 1080;
  portrait.frame.height = 1920;
  EXPECT_TRUE(check_frame_size(1080, 1920).ok());
  EXPECT_TRUE(check_frame_size(1920, 1080).ok());
}

TEST(FrameSize, ParsesWidthByHeight) {
  Result<FrameFormat> f = parse_frame_size("1280x720");
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->width, 1280);
  EXPECT_EQ(f->height, 720);
  EXPECT_EQ(f->rows, RowOrder::kTopDown);
  for (const char* bad : {"", "x", "640", "640x", "x480", "640x480x2", "-640x480", "640 x480",
                          "640x48o", "99999999999999x2"}) {
    Result<FrameFormat> r = parse_frame_size(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().kind, ErrorKind::kSyntax) << bad;
  }
  EXPECT_EQ(parse_frame_size("641x480").error().kind, ErrorKind::kUsage);
  EXPECT_EQ(parse_frame_size("3840x2160").error().kind, ErrorKind::kUsage);
}

TEST(Mp4Writer, BadSettingsAreRejected) {
  TempDir dir("mp4_settings");
  Mp4Settings s = small_settings();
  s.preset = "warp";
  EXPECT_EQ(Mp4Writer::open(dir.file("o.mp4"), s).error().kind, ErrorKind::kUsage);
  s = small_settings();
  s.crf = 60;
  EXPECT_EQ(Mp4Writer::open(dir.file("o.mp4"), s).error().kind, ErrorKind::kUsage);
  s = small_settings();
  s.fps_num = 0;
  EXPECT_EQ(Mp4Writer::open(dir.file("o.mp4"), s).error().kind, ErrorKind::kUsage);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(Mp4Writer, BadAudioFailsBeforeAnyWork) {
  TempDir dir("mp4_badaudio");
  { std::ofstream(dir.file("notes.wav")) << "these are not samples\n"; }
  Result<std::unique_ptr<Mp4Writer>> w =
      Mp4Writer::open(dir.file("out.mp4"), small_settings(dir.file("notes.wav")));
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().to_string().find("notes.wav"), std::string::npos) << w.error().to_string();
  w = Mp4Writer::open(dir.file("out.mp4"), small_settings(dir.file("missing.wav")));
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().kind, ErrorKind::kIo);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"notes.wav"});
}

TEST(Mp4Writer, UnwritableFolderFailsAtOpen) {
  Result<std::unique_ptr<Mp4Writer>> w =
      Mp4Writer::open("/nonexistent-m4face-folder/out.mp4", small_settings());
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().kind, ErrorKind::kIo);
}

TEST(Mp4Writer, UnfinishedWriterLeavesNothing) {
  TempDir dir("mp4_unfinished");
  write_wav(dir.file("a.wav"), 48000, 2, 1.0);
  {
    Result<std::unique_ptr<Mp4Writer>> w =
        Mp4Writer::open(dir.file("out.mp4"), small_settings(dir.file("a.wav")));
    ASSERT_TRUE(w.ok()) << w.error().to_string();
    EXPECT_EQ(dir.entries().size(), 2u);  // the wav and the temporary file
    for (int i = 0; i < 10; ++i) {
      std::vector<uint8_t> f = make_frame((*w)->format(), i);
      ASSERT_TRUE((*w)->write_frame(f.data()).ok());
    }
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"a.wav"});
}

TEST(Mp4Writer, FinishWithoutFramesFails) {
  TempDir dir("mp4_empty");
  Result<std::unique_ptr<Mp4Writer>> w = Mp4Writer::open(dir.file("out.mp4"), small_settings());
  ASSERT_TRUE(w.ok());
  EXPECT_FALSE((*w)->finish().ok());
  w = Mp4Writer::open(dir.file("out2.mp4"), small_settings());
  EXPECT_TRUE(dir.entries().size() == 1u);
}

TEST(Mp4Writer, FullHdAndSurroundAudio) {
  TempDir dir("mp4_fullhd");
  write_wav(dir.file("six.wav"), 48000, 6, 0.2);
  Mp4Settings s;
  s.frame = {1920, 1080, RowOrder::kBottomUp};
  s.audio_path = dir.file("six.wav");
  s.preset = "ultrafast";
  encode(dir.file("out.mp4"), s, 5);
  testing::MediaCheck mc = check_media(dir.file("out.mp4"));
  ASSERT_EQ(mc.error, "");
  EXPECT_EQ(mc.video.width, 1920);
  EXPECT_EQ(mc.video.height, 1080);
  EXPECT_EQ(mc.video.decoded_frames, 5);
  EXPECT_EQ(mc.audio.channels, 2);  // downmixed
  EXPECT_NEAR(mc.audio.duration, 0.2, 1e-3);
}

TEST(Mp4Writer, SharedSampleSpeech) {
  const std::string wav = std::string(M4FACE_SHARED_DIR) + "/samples/xface/sample.wav";
  if (!std::filesystem::exists(wav)) GTEST_SKIP() << "no shared samples at " << wav;
  TempDir dir("mp4_sample");
  Result<AudioInfo> info = probe_audio(wav);
  ASSERT_TRUE(info.ok()) << info.error().to_string();
  encode(dir.file("out.mp4"), small_settings(wav), 100);  // 4.0 s of video, 4.29 s of speech
  testing::MediaCheck mc = check_media(dir.file("out.mp4"));
  ASSERT_EQ(mc.error, "");
  const auto frames = static_cast<int64_t>(std::ceil(info->duration * 25 - 1e-9));
  EXPECT_EQ(mc.video.decoded_frames, frames);
  EXPECT_NEAR(mc.video.duration, static_cast<double>(frames) / 25, 1e-6);
  EXPECT_NEAR(mc.audio.duration, mc.video.duration, 1e-3);
  EXPECT_EQ(mc.audio.sample_rate, 48000);
  EXPECT_EQ(mc.audio.channels, 1);
}

TEST(Mp4Writer, FractionalFrameRate) {
  TempDir dir("mp4_ntsc");
  write_wav(dir.file("a.wav"), 48000, 2, 1.0);
  Mp4Settings s = small_settings(dir.file("a.wav"));
  s.fps_num = 30000;
  s.fps_den = 1001;
  encode(dir.file("out.mp4"), s, 29);
  testing::MediaCheck mc = check_media(dir.file("out.mp4"));
  ASSERT_EQ(mc.error, "");
  EXPECT_EQ(mc.video.decoded_frames, 30);  // 1.0 s of audio needs 29.97 frames: one is held
  EXPECT_NEAR(mc.video.frame_rate, 30000.0 / 1001, 1e-3);
  EXPECT_NEAR(mc.audio.duration, mc.video.duration, 1001.0 / 30000);
}

}  // namespace
}  // namespace m4face::video
