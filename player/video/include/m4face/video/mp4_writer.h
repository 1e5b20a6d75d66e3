// H.264 + AAC MP4 output of `m4face render` (FFmpeg: libx264, native AAC encoder, the
// mp4 muxer with +faststart).
//
// Timing rules (what happens when the audio and the animation differ in length):
//   * The first video frame is at t = 0, and so is the first audio sample.
//   * Video frame i covers [i/fps, (i+1)/fps); every packet has its duration set, so the
//     last frame is not lost and the video lasts exactly frames/fps.
//   * Audio shorter than the video: padded with silence up to the video's end.
//   * Audio longer than the video: with AudioTail::kHoldLastFrame (the default) the last
//     video frame is repeated until the audio ends, so speech is never cut; with
//     AudioTail::kCut the audio stops at the video's end and the video keeps the stream's
//     duration.
//   * Either way the audio track ends within one video frame of the video track (the
//     last AAC packet's duration is trimmed to the exact sample count).
// The audio file is decoded in full (any format AudioReader reads) and resampled to
// 48 kHz (44.1 kHz files stay at 44.1 kHz), mono or stereo (more channels are downmixed).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include "m4face/fapu/result.h"
#include "m4face/video/audio_reader.h"
#include "m4face/video/frame_sink.h"

namespace m4face::video {

enum class AudioTail : uint8_t { kHoldLastFrame, kCut };

struct Mp4Settings {
  FrameFormat frame;  // input frame layout; output is frame.width x frame.height
  int fps_num = 25;   // frame rate as a fraction, frames per second
  int fps_den = 1;
  // x264 constant rate factor (0 lossless .. 51 worst; x264's own default is 23).
  // Defaults measured with tests/video/bench_video.cpp (BM_EncodePreset, 640x480 head-like
  // frames, 2 cores): veryfast/20 costs about 3 ms of CPU per frame including the colour
  // conversion, writes about 0.5 kB per frame, and the decoded frames are within 45 dB
  // PSNR of their lossless 4:2:0 version. superfast saves a quarter of the CPU for files
  // almost 3 times larger; ultrafast half the CPU for 5 times larger.
  int crf = 20;
  // x264 preset (ultrafast, superfast, veryfast, faster, fast, medium, slow, ...).
  std::string preset = "veryfast";
  int x264_threads = 0;    // 0: libx264 chooses (about 1.5 x cores)
  std::string audio_path;  // empty: no audio track
  AudioTail audio_tail = AudioTail::kHoldLastFrame;
  int audio_bitrate = 128000;  // AAC bits per second
  // Optional stop flag (not owned), polled while finish() holds the last frame for the
  // audio (which can take long): finish() then fails with kIo "cancelled".
  const std::atomic<bool>* cancel = nullptr;
  // Optional: called as each step of open() ends, with its name ("audio input", "video
  // encoder", "audio encoder", "muxer"), for a caller timing its start-up.
  std::function<void(const char* step)> on_open_step;
};

// Its members are virtual so that a program that opens this module with dlopen (the m4face
// program: player/video/module/README.md) reaches them through the object alone.
class Mp4Writer : public FrameSink {
 public:
  // Checks the settings (size, rate, CRF, preset), probes and opens the audio file, opens
  // the encoders and creates the temporary output next to `path`. Every failure happens
  // here, before any frame is encoded: kUsage for bad settings, the AudioReader's errors
  // for the audio file, kIo when the folder is not writable.
  static Result<std::unique_ptr<Mp4Writer>> open(const std::string& path,
                                                 const Mp4Settings& settings);
  ~Mp4Writer() override;  // without a successful finish(): removes the temporary file

  // Converts one RGBA frame (FrameFormat layout) to YUV 4:2:0 (BT.601, limited range,
  // tagged so), encodes it and muxes the audio up to its end time. Allocates nothing.
  Status write_frame(const uint8_t* rgba) override;
  // Applies the timing rules above, flushes the encoders, writes the index at the front
  // (+faststart) and renames the temporary file to `path`.
  Status finish() override;
  const FrameFormat& format() const override;
  // Video frames encoded so far, held frames included.
  int64_t frames_written() const override;
  // Damaged audio packets skipped so far (AudioReaderSettings::max_corrupt_packets, at
  // its default), for the caller's warning; 0 without audio.
  virtual int audio_corrupt_packets() const;
  // The audio file as probed by open(), or nullptr without audio.
  virtual const AudioInfo* audio_info() const;

  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

 private:
  struct Impl;
  explicit Mp4Writer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace m4face::video
