// The common shape of every frame consumer of `m4face render` (MP4 writer, PNG sequence
// writer): RGBA frames in, a finished output file at the end, nothing left behind on
// failure.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "m4face/fapu/result.h"

namespace m4face::video {

// Order of the rows in a frame buffer. OpenGL's glReadPixels and OSMesa buffers are
// bottom-up (row 0 is the bottom of the picture); most image APIs are top-down.
enum class RowOrder : uint8_t { kTopDown, kBottomUp };

// A frame's pixel layout: `height` rows of `width` RGBA pixels (4 bytes, R first, alpha
// ignored), rows `stride` bytes apart in memory order, `rows` telling which row is the top.
struct FrameFormat {
  int width = 640;
  int height = 480;
  RowOrder rows = RowOrder::kTopDown;
  ptrdiff_t stride() const { return static_cast<ptrdiff_t>(width) * 4; }
  size_t bytes() const { return static_cast<size_t>(width) * static_cast<size_t>(height) * 4; }
};

// Checks that a size can be encoded: both dimensions even and at least 16, and at most
// 1920x1080 (either orientation). Errors are kUsage and name the size.
Status check_frame_size(int width, int height);

// Parses "WxH" (e.g. the CLI's --size 1280x720) and checks it with check_frame_size.
// kSyntax when the text is not two decimal numbers around an 'x'; safe on any text.
Result<FrameFormat> parse_frame_size(const std::string& text);

// A frame consumer. write_frame may be called from any one thread at a time (the frame
// pipeline calls it from its encoder thread). Output is written to a temporary file next
// to the target and renamed only by a successful finish(); destroying a sink without a
// successful finish() removes everything it wrote.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  // `rgba` points at the first row in memory order (FrameFormat::stride() bytes apart).
  // The sink copies what it needs before returning.
  virtual Status write_frame(const uint8_t* rgba) = 0;
  // Completes the output and moves it into place. No write_frame after it.
  virtual Status finish() = 0;
  virtual const FrameFormat& format() const = 0;
  virtual int64_t frames_written() const = 0;
};

}  // namespace m4face::video
