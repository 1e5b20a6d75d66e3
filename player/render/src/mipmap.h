// Mipmap levels of RGBA8 textures, made on the CPU for the renderer.
#pragma once

#include <cstdint>
#include <vector>

namespace m4face::render::detail {

// The next mip level of `src` (w by h RGBA8 pixels, rows in order, w, h >= 1): max(w / 2, 1)
// by max(h / 2, 1) pixels, each the rounded mean of the 2x2 block at twice its coordinates
// (the block clamped to the image, so a side of 1 averages a pixel with itself; the last
// row or column of an odd side is left out, as GL's level sizes floor). `dst` is resized.
void halve_rgba8(const std::vector<uint8_t>& src, int w, int h, std::vector<uint8_t>& dst);

}  // namespace m4face::render::detail
