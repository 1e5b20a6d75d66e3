// A tiny built-in 5x7 bitmap font for marker labels: digits, upper-case letters (lower
// case maps to upper case) and common punctuation. Unknown characters draw as '?'.
#pragma once

#include <cstdint>

namespace m4face::render::detail {

inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 7;
inline constexpr int kFirstGlyph = 32;  // ' '
inline constexpr int kLastGlyph = 126;  // '~'

// Bit (4 - x) of row y (0 = top) is set when pixel (x, y) of the glyph is ink.
struct Glyph {
  uint8_t rows[kGlyphHeight];
};

// The glyph for an ASCII character (never null).
const Glyph& glyph(char c);

}  // namespace m4face::render::detail
