#include "mipmap.h"

#include <algorithm>
#include <cstddef>

namespace m4face::render::detail {

void halve_rgba8(const std::vector<uint8_t>& src, int w, int h, std::vector<uint8_t>& dst) {
  const int dw = std::max(w / 2, 1);
  const int dh = std::max(h / 2, 1);
  dst.resize(size_t(dw) * size_t(dh) * 4);
  for (int y = 0; y < dh; ++y) {
    const size_t row0 = size_t(std::min(2 * y, h - 1)) * size_t(w);
    const size_t row1 = size_t(std::min(2 * y + 1, h - 1)) * size_t(w);
    for (int x = 0; x < dw; ++x) {
      const size_t col0 = size_t(std::min(2 * x, w - 1));
      const size_t col1 = size_t(std::min(2 * x + 1, w - 1));
      for (size_t c = 0; c < 4; ++c) {
        const int sum = src[(row0 + col0) * 4 + c] + src[(row0 + col1) * 4 + c] +
                        src[(row1 + col0) * 4 + c] + src[(row1 + col1) * 4 + c];
        dst[(size_t(y) * size_t(dw) + size_t(x)) * 4 + c] = uint8_t((sum + 2) / 4);
      }
    }
  }
}

}  // namespace m4face::render::detail
