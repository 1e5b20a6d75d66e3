#include "m4face/video/frame_sink.h"

#include <algorithm>
#include <charconv>
#include <string>

namespace m4face::video {

Status check_frame_size(int width, int height) {
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (width < 16 || height < 16) {
    return make_error(ErrorKind::kUsage, "frame size " + size + " is too small (minimum 16x16)");
  }
  if (std::max(width, height) > 1920 || std::min(width, height) > 1080) {
    return make_error(ErrorKind::kUsage,
                      "frame size " + size + " is too large (at most 1920x1080 or 1080x1920)");
  }
  if (width % 2 != 0 || height % 2 != 0) {
    return make_error(ErrorKind::kUsage,
                      "frame size " + size +
                          " has an odd dimension; H.264 with 4:2:0 chroma needs even width and "
                          "height");
  }
  return {};
}

Result<FrameFormat> parse_frame_size(const std::string& text) {
  const size_t x = text.find_first_of("xX");
  int w = 0;
  int h = 0;
  const char* const begin = text.data();
  const char* const end = begin + text.size();
  bool ok = x != std::string::npos && x > 0 && x + 1 < text.size() && text[0] >= '0' &&
            text[0] <= '9' && text[x + 1] >= '0' && text[x + 1] <= '9';
  if (ok) {
    auto [pw, ew] = std::from_chars(begin, begin + x, w);
    auto [ph, eh] = std::from_chars(begin + x + 1, end, h);
    ok = ew == std::errc() && pw == begin + x && eh == std::errc() && ph == end;
  }
  if (!ok) {
    return make_error(ErrorKind::kSyntax,
                      "frame size '" + text + "' is not WIDTHxHEIGHT (e.g. 640x480)");
  }
  if (Status s = check_frame_size(w, h); !s) return s.error();
  FrameFormat f;
  f.width = w;
  f.height = h;
  return f;
}

}  // namespace m4face::video
