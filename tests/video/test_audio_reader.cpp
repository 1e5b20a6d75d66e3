// probe_audio and AudioReader on WAV files written here, on MP3 and FLAC made with the
// ffmpeg command-line tool when it is installed, and on bad files.
#include "m4face/video/audio_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <tuple>
#include <vector>

#include "media_check.h"

namespace m4face::video {
namespace {

using testing::TempDir;
using testing::write_wav;

std::vector<float> read_all(AudioReader& r) {
  std::vector<float> out;
  std::vector<float> buf(1000 * static_cast<size_t>(r.channels()));
  for (;;) {
    Result<int> got = r.read(buf.data(), 1000);
    EXPECT_TRUE(got.ok()) << got.error().to_string();
    if (!got.ok() || *got == 0) break;
    out.insert(out.end(), buf.begin(), buf.begin() + *got * r.channels());
  }
  return out;
}

// Sign changes per second of channel `ch` of interleaved samples: twice the frequency.
double zero_crossings_per_second(const std::vector<float>& s, int channels, int ch, int rate) {
  int n = 0;
  for (size_t i = static_cast<size_t>(channels + ch); i < s.size();
       i += static_cast<size_t>(channels)) {
    if ((s[i] >= 0) != (s[i - static_cast<size_t>(channels)] >= 0)) ++n;
  }
  return n / (static_cast<double>(s.size() / static_cast<size_t>(channels)) / rate);
}

TEST(AudioReader, ProbesWav) {
  TempDir dir("audio_probe");
  write_wav(dir.file("a.wav"), 16000, 1, 1.5);
  Result<AudioInfo> info = probe_audio(dir.file("a.wav"));
  ASSERT_TRUE(info.ok()) << info.error().to_string();
  EXPECT_EQ(info->container, "wav");
  EXPECT_EQ(info->codec, "pcm_s16le");
  EXPECT_EQ(info->sample_rate, 16000);
  EXPECT_EQ(info->channels, 1);
  EXPECT_NEAR(info->duration, 1.5, 1e-3);
}

TEST(AudioReader, ResamplesToTheRequestedRateAndChannels) {
  TempDir dir("audio_resample");
  write_wav(dir.file("a.wav"), 16000, 1, 1.5, 500);
  AudioReaderSettings rs;
  rs.sample_rate = 48000;
  rs.channels = 2;
  Result<std::unique_ptr<AudioReader>> r = AudioReader::open(dir.file("a.wav"), rs);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ((*r)->sample_rate(), 48000);
  EXPECT_EQ((*r)->channels(), 2);
  std::vector<float> s = read_all(**r);
  EXPECT_NEAR(static_cast<double>(s.size() / 2), 72000, 64);
  EXPECT_NEAR(zero_crossings_per_second(s, 2, 0, 48000), 1000, 5);
  float peak = 0;
  for (size_t i = 0; i + 1 < s.size(); i += 2) {
    EXPECT_EQ(s[i], s[i + 1]);
    peak = std::max(peak, std::fabs(s[i]));
  }
  EXPECT_GT(peak, 0.3f);
  EXPECT_LT(peak, 0.55f);
}

// AudioReaderSettings::choose sees the file as probed and picks the output from it (one
// probe where probe_audio and open made two): the MP4 writer's 48 kHz / 44.1 kHz rule.
TEST(AudioReader, ChooseSetsTheOutputFromTheProbedFile) {
  TempDir dir("audio_choose");
  write_wav(dir.file("a.wav"), 22050, 2, 0.5);
  write_wav(dir.file("b.wav"), 44100, 1, 0.5);
  for (const auto& [name, rate, channels] :
       {std::tuple{"a.wav", 48000, 1}, std::tuple{"b.wav", 44100, 1}}) {
    AudioReaderSettings rs;
    rs.format = SampleFormat::kFloatPlanar;
    int calls = 0;
    AudioInfo seen;
    rs.choose = [&](const AudioInfo& file, AudioReaderSettings& out) {
      ++calls;
      seen = file;
      EXPECT_FALSE(out.choose);  // the copy handed over, not the caller's settings
      EXPECT_EQ(out.format, SampleFormat::kFloatPlanar);
      out.sample_rate = file.sample_rate == 44100 ? 44100 : 48000;
      out.channels = 1;
    };
    Result<std::unique_ptr<AudioReader>> r = AudioReader::open(dir.file(name), rs);
    ASSERT_TRUE(r.ok()) << r.error().to_string();
    EXPECT_EQ(calls, 1);
    EXPECT_EQ(seen.sample_rate, std::string(name) == "a.wav" ? 22050 : 44100);
    EXPECT_EQ(seen.channels, std::string(name) == "a.wav" ? 2 : 1);
    EXPECT_EQ((*r)->info().sample_rate, seen.sample_rate);
    EXPECT_EQ((*r)->sample_rate(), rate);
    EXPECT_EQ((*r)->channels(), channels);
    EXPECT_EQ((*r)->format(), SampleFormat::kFloatPlanar);
    std::vector<float> mono(4096);
    int total = 0;
    for (;;) {
      Result<int> got = (*r)->read(mono.data(), 4096);
      ASSERT_TRUE(got.ok()) << got.error().to_string();
      if (*got == 0) break;
      total += *got;
    }
    EXPECT_NEAR(total, rate / 2, 64);
  }
  // A choice out of range is the same usage error as given directly.
  AudioReaderSettings bad;
  bad.choose = [](const AudioInfo&, AudioReaderSettings& out) { out.channels = 9; };
  Result<std::unique_ptr<AudioReader>> r = AudioReader::open(dir.file("a.wav"), bad);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::kUsage);
}

TEST(AudioReader, FormatsAgree) {
  TempDir dir("audio_formats");
  write_wav(dir.file("a.wav"), 22050, 2, 0.5);
  AudioReaderSettings rs;
  rs.sample_rate = 44100;
  Result<std::unique_ptr<AudioReader>> fr = AudioReader::open(dir.file("a.wav"), rs);
  ASSERT_TRUE(fr.ok());
  std::vector<float> inter = read_all(**fr);
  rs.format = SampleFormat::kFloatPlanar;
  Result<std::unique_ptr<AudioReader>> pr = AudioReader::open(dir.file("a.wav"), rs);
  ASSERT_TRUE(pr.ok());
  rs.format = SampleFormat::kS16Interleaved;
  Result<std::unique_ptr<AudioReader>> sr = AudioReader::open(dir.file("a.wav"), rs);
  ASSERT_TRUE(sr.ok());
  std::vector<float> left(777), right(777);
  std::vector<int16_t> s16(777 * 2);
  size_t at = 0;
  for (;;) {
    void* planes[2] = {left.data(), right.data()};
    Result<int> got = (*pr)->read(planes, 777);
    ASSERT_TRUE(got.ok());
    Result<int> got16 = (*sr)->read(s16.data(), 777);
    ASSERT_TRUE(got16.ok());
    ASSERT_EQ(*got, *got16);
    for (int i = 0; i < *got; ++i, ++at) {
      ASSERT_LT(2 * at + 1, inter.size());
      EXPECT_EQ(left[static_cast<size_t>(i)], inter[2 * at]);
      EXPECT_EQ(right[static_cast<size_t>(i)], inter[2 * at + 1]);
      EXPECT_NEAR(s16[2 * static_cast<size_t>(i)] / 32768.0, inter[2 * at], 4.0 / 32768);
    }
    if (*got == 0) break;
  }
  EXPECT_EQ(2 * at, inter.size());
}

TEST(AudioReader, ReadsMp3AndFlacMadeByTheFfmpegTool) {
  if (!testing::have_ffmpeg_cli()) GTEST_SKIP() << "the ffmpeg command-line tool is not installed";
  TempDir dir("audio_cli");
  write_wav(dir.file("a.wav"), 44100, 2, 2.0, 440);
  for (const char* ext : {"mp3", "flac", "m4a", "ogg"}) {
    const std::string out = dir.file(std::string("a.") + ext);
    const std::string cmd = "ffmpeg -hide_banner -loglevel error -y -i " + dir.file("a.wav") +
                            (std::string(ext) == "ogg" ? " -c:a libvorbis " : " ") + out;
    if (std::system(cmd.c_str()) != 0) {
      ADD_FAILURE() << "ffmpeg could not write " << ext;
      continue;
    }
    Result<AudioInfo> info = probe_audio(out);
    ASSERT_TRUE(info.ok()) << info.error().to_string();
    EXPECT_EQ(info->sample_rate, 44100) << ext;
    EXPECT_EQ(info->channels, 2) << ext;
    EXPECT_NEAR(info->duration, 2.0, 0.06) << ext;
    AudioReaderSettings rs;
    rs.sample_rate = 48000;
    Result<std::unique_ptr<AudioReader>> r = AudioReader::open(out, rs);
    ASSERT_TRUE(r.ok()) << r.error().to_string();
    std::vector<float> s = read_all(**r);
    EXPECT_NEAR(static_cast<double>(s.size() / 2) / 48000, 2.0, 0.06) << ext;
    EXPECT_NEAR(zero_crossings_per_second(s, 2, 1, 48000), 880, 30) << ext;
  }
}

// Damaged frames in the middle of an MP3: skipped and counted by default, an error with
// the byte position when strict.
TEST(AudioReader, CorruptPacketsAreSkippedOrRejected) {
  if (!testing::have_ffmpeg_cli()) GTEST_SKIP() << "the ffmpeg command-line tool is not installed";
  TempDir dir("audio_corrupt");
  write_wav(dir.file("a.wav"), 44100, 1, 2.0);
  const std::string cmd = "ffmpeg -hide_banner -loglevel error -y -i " + dir.file("a.wav") +
                          " -b:a 64k " + dir.file("a.mp3");
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::vector<char> bytes;
  {
    std::ifstream in(dir.file("a.mp3"), std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const size_t from = bytes.size() / 2;
  for (size_t i = from; i < from + 2000 && i < bytes.size(); ++i)
    bytes[i] = static_cast<char>(0xff);
  std::ofstream(dir.file("bad.mp3"), std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));

  Result<std::unique_ptr<AudioReader>> lenient = AudioReader::open(dir.file("bad.mp3"));
  ASSERT_TRUE(lenient.ok()) << lenient.error().to_string();
  std::vector<float> s = read_all(**lenient);
  EXPECT_GT((*lenient)->corrupt_packets(), 0);
  EXPECT_GT(static_cast<double>(s.size()) / 44100, 1.5);

  AudioReaderSettings strict;
  strict.max_corrupt_packets = 0;
  Result<std::unique_ptr<AudioReader>> r = AudioReader::open(dir.file("bad.mp3"), strict);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  std::vector<float> buf(4096);
  Result<int> got = 0;
  while ((got = (*r)->read(buf.data(), 4096)).ok() && *got > 0) {
  }
  ASSERT_FALSE(got.ok());
  EXPECT_EQ(got.error().kind, ErrorKind::kSyntax);
  EXPECT_GT(got.error().where.bit, static_cast<int64_t>(from) * 8 - 8 * 4096);
  EXPECT_NE(got.error().to_string().find("bad.mp3"), std::string::npos);
}

TEST(AudioReader, BadFilesFailClearly) {
  TempDir dir("audio_bad");
  {
    std::ofstream(dir.file("text.wav")) << "RIFF? no, just text that pretends\n";
    std::ofstream(dir.file("empty.mp3"));
  }
  write_wav(dir.file("good.wav"), 8000, 1, 0.5);
  {
    std::ifstream in(dir.file("good.wav"), std::ios::binary);
    std::vector<char> head(30);
    in.read(head.data(), 30);
    std::ofstream(dir.file("cut.wav"), std::ios::binary).write(head.data(), 30);
    std::vector<char> header_only(44);
    in.seekg(0);
    in.read(header_only.data(), 44);
    std::ofstream(dir.file("silent.wav"), std::ios::binary).write(header_only.data(), 44);
  }
  for (const char* name : {"text.wav", "empty.mp3", "cut.wav", "silent.wav", "missing.flac"}) {
    Result<AudioInfo> info = probe_audio(dir.file(name));
    ASSERT_FALSE(info.ok()) << name;
    EXPECT_EQ(info.error().where.file, dir.file(name));
    EXPECT_FALSE(info.error().message.empty());
    EXPECT_FALSE(AudioReader::open(dir.file(name)).ok()) << name;
  }
  EXPECT_EQ(probe_audio(dir.file("missing.flac")).error().kind, ErrorKind::kIo);
  EXPECT_EQ(probe_audio(dir.file("silent.wav")).error().kind, ErrorKind::kTruncated);
  EXPECT_EQ(probe_audio(dir.path().string()).error().kind, ErrorKind::kIo);
}

TEST(AudioReader, PathsAreFilesNotUrls) {
  TempDir dir("audio_url");
  write_wav(dir.file("a:b.wav"), 8000, 1, 0.25);
  EXPECT_TRUE(probe_audio(dir.file("a:b.wav")).ok());
  EXPECT_FALSE(probe_audio("http://127.0.0.1:9/a.wav").ok());
}

TEST(AudioReader, RejectsBadSettings) {
  TempDir dir("audio_settings");
  write_wav(dir.file("a.wav"), 8000, 1, 0.25);
  AudioReaderSettings rs;
  rs.channels = 9;
  EXPECT_EQ(AudioReader::open(dir.file("a.wav"), rs).error().kind, ErrorKind::kUsage);
  rs = {};
  rs.sample_rate = 10;
  EXPECT_EQ(AudioReader::open(dir.file("a.wav"), rs).error().kind, ErrorKind::kUsage);
}

}  // namespace
}  // namespace m4face::video
