#include "m4face/video/frame_sink.h"

#include <algorithm>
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

}  // namespace m4face::video
