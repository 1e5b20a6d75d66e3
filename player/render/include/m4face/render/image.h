// RGBA8 images, PNG files (libpng) and the comparison the golden-image tests use.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "m4face/fapu/result.h"

namespace m4face::render {

// An RGBA8 picture, rows top to bottom, no padding: rgba.size() == width * height * 4.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<size_t>(w) * h * 4, 0) {}
  const uint8_t* pixel(int x, int y) const {
    return &rgba[(static_cast<size_t>(y) * width + x) * 4];
  }
};

// Writes an 8-bit RGBA PNG. The file is written to "<path>.tmp-<pid>" in the same folder
// and renamed, so a failure never leaves a partial file at `path`. kUsage for an image whose
// size does not match its pixels, kIo when the file cannot be written.
Status write_png(const std::string& path, const Image& image);

// Largest width or height read_png/decode_png accept (a limit, so that a hostile header
// cannot make them allocate gigabytes).
inline constexpr int kMaxPngSide = 16384;

// Largest PNG file read_png reads (the face's texture limit, MeshReadOptions).
inline constexpr uint64_t kMaxPngBytes = uint64_t{256} << 20;

// Reads a PNG of any colour type and bit depth, converted to RGBA8. Safe on untrusted
// input: kIo when the file cannot be read (a directory or a device such as /dev/zero is
// refused unread), kBadHeader/kSyntax for a corrupt PNG (the message is libpng's),
// kLimitExceeded for a file over max_bytes (a regular file's size is checked before
// reading, a pipe stops there; m4face/base/read_file.h) or a side over max_side.
Result<Image> read_png(const std::string& path, int max_side = kMaxPngSide,
                       uint64_t max_bytes = kMaxPngBytes);
// The same from bytes in memory; `name` only labels errors.
Result<Image> decode_png(std::span<const uint8_t> bytes, const std::string& name = "<memory>",
                         int max_side = kMaxPngSide);

// How two images of the same size differ, channel by channel (alpha included).
struct ImageDiff {
  bool same_size = false;
  int max_abs_diff = 0;      // largest |a - b| over all channels of all pixels, 0..255
  int64_t pixels_over = 0;   // pixels with some channel differing by more than tolerance
  double mean_abs_diff = 0;  // mean |a - b| over all channels
};
ImageDiff compare_images(const Image& a, const Image& b, int tolerance);

}  // namespace m4face::render
