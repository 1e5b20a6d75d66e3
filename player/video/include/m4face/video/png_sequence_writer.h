// `m4face render --png-dir DIR`: numbered PNG frames (libpng), DIR/frame_000000.png,
// frame_000001.png, ..., 8-bit RGB (the alpha channel is dropped).
#pragma once

#include <memory>
#include <string>

#include "m4face/fapu/result.h"
#include "m4face/video/frame_sink.h"

namespace m4face::video {

struct PngSequenceSettings {
  FrameFormat frame;
  // zlib level 0..9. Rows are filtered with PNG's Sub filter only (good on rendered,
  // smoothly shaded pictures); with level 1 that writes about twice as fast as libpng's
  // adaptive filtering at its default level 6.
  int compression = 1;
  std::string prefix = "frame_";  // file name: <prefix><6-digit index>.png
};

// Its members are virtual so that a program that opens this module with dlopen (the m4face
// program: player/video/module/README.md) reaches them through the object alone.
class PngSequenceWriter : public FrameSink {
 public:
  // Creates `dir` (and its parents) when missing. kUsage for bad settings, kIo when the
  // folder cannot be created or written.
  static Result<std::unique_ptr<PngSequenceWriter>> open(const std::string& dir,
                                                         const PngSequenceSettings& settings);
  // Without a successful finish(): removes every frame this writer wrote, and the folders
  // open() created when they are left empty.
  ~PngSequenceWriter() override;

  // Writes the next frame to a temporary name and renames it to its numbered name.
  Status write_frame(const uint8_t* rgba) override;
  Status finish() override;
  const FrameFormat& format() const override;
  int64_t frames_written() const override;
  // The file name of frame `index` inside the folder.
  virtual std::string frame_path(int64_t index) const;

  PngSequenceWriter(const PngSequenceWriter&) = delete;
  PngSequenceWriter& operator=(const PngSequenceWriter&) = delete;

 private:
  struct Impl;
  explicit PngSequenceWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace m4face::video
