// Fuzz target: decode_png on arbitrary bytes must return an image or a clear error, never
// crash, hang or read out of bounds. Sides are limited so that a header cannot ask for a
// huge allocation.
#include <cstddef>
#include <cstdint>

#include "m4face/render/image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto image = m4face::render::decode_png({data, size}, "fuzz", 256);
  if (image.ok() && image->rgba.size() != size_t(image->width) * size_t(image->height) * 4) {
    __builtin_trap();
  }
  return 0;
}
