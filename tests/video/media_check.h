// Test helpers: synthetic inputs (WAV files, moving-gradient frames) and an independent
// check of written MP4 files with the FFmpeg libraries themselves.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "m4face/video/frame_sink.h"

namespace m4face::video::testing {

// A fresh empty folder under the build tree, removed by the destructor.
class TempDir {
 public:
  explicit TempDir(const std::string& name);
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::vector<std::string> entries() const;  // file names inside, sorted
  static std::vector<std::string> entries_of(const std::string& folder);

 private:
  std::filesystem::path path_;
};

// Writes a 16-bit PCM WAV: a sine of `hz` Hz at amplitude 0.5 on every channel.
void write_wav(const std::string& path, int rate, int channels, double seconds, double hz = 440);

// Writes interleaved 16-bit samples as a PCM WAV.
void write_wav_pcm(const std::string& path, int rate, int channels,
                   const std::vector<int16_t>& samples);

// Fills a frame: a horizontal gradient scrolling with `index`, a vertical gradient in
// green and a bright box moving diagonally, in the format's row order (so that the
// picture, top row first, is the same whatever the order).
void make_frame(const FrameFormat& f, int64_t index, uint8_t* rgba);
std::vector<uint8_t> make_frame(const FrameFormat& f, int64_t index);

// make_frame plus a fine pseudo-random texture (+-16 levels) that scrolls with the
// gradient: closer to a textured face than the clean frame, and harder for x264.
void make_textured_frame(const FrameFormat& f, int64_t index, uint8_t* rgba);

// A stand-in for a rendered talking head: a still background, a smoothly shaded skin
// ellipse swaying slightly, and a dark mouth opening and closing with `index`.
void make_head_like_frame(const FrameFormat& f, int64_t index, uint8_t* rgba);

// The frame after a lossless trip through YUV 4:2:0 (RGBA -> YUV420P -> RGBA with
// libswscale, as the writer and check_media convert): the best an H.264 4:2:0 file can
// give back, to measure the encoder's own loss against. `rgba` is top-down.
std::vector<uint8_t> yuv420_round_trip(const uint8_t* rgba, int width, int height);

// PSNR in dB of two top-down RGBA frames over R, G and B.
double psnr_rgb(const uint8_t* a, const uint8_t* b, int width, int height);

bool have_ffmpeg_cli();

struct StreamCheck {
  std::string codec;           // "" when the stream is absent
  double duration = -1;        // seconds, the stream's duration as the demuxer reports it
  double start = 0;            // seconds, the stream's start time
  int64_t decoded_frames = 0;  // video: decoded pictures; audio: decoded samples
  double frame_rate = 0;       // video: avg_frame_rate
  int width = 0, height = 0, sample_rate = 0, channels = 0;
};

struct MediaCheck {
  std::string error;  // empty when the file opened and decoded
  std::string container;
  StreamCheck video;
  StreamCheck audio;
  std::vector<std::vector<uint8_t>> frames;  // requested decoded frames, top-down RGBA
  std::vector<float> audio_samples;          // first channel, decoded, when requested
};

// Opens `path` with libavformat, decodes every packet of the first video and audio
// streams, keeps the pictures listed in `keep_frames` and, if `keep_audio`, channel 0.
MediaCheck check_media(const std::string& path, const std::vector<int64_t>& keep_frames = {},
                       bool keep_audio = false);

}  // namespace m4face::video::testing
