// The on-screen overlay of `m4face play`'s window: a status line (time and frame of total,
// drawing rate, paused or playing, looping), a scrub bar that seeks, and a key help panel.
// Only the player draws it, into its window after the face: `m4face render`'s video and
// `m4face face --png` never contain it (the Renderer knows nothing of it).
//
// The logic is plain functions (layout, hit-testing, the frame under the cursor, the
// status text, the key table), tested without GL; Overlay draws what they describe, 2-D
// and alpha-blended, in the same GL context. Text is DejaVu Sans (Debian's fonts-dejavu-
// core) rasterised by stb_truetype (libstb-dev), or the built-in 5x7 bitmap font when the
// font file cannot be read.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/fapu/result.h"
#include "m4face/render/context.h"

namespace m4face::render {

// A rectangle in framebuffer pixels, y down from the top left; x1 and y1 are exclusive.
struct Rect {
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(double x, double y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
  float width() const { return x1 - x0; }
  float height() const { return y1 - y0; }
};

// Where the overlay's pieces go in a width x height framebuffer: a translucent panel along
// the bottom holding the status line and, under it, the scrub bar.
struct OverlayLayout {
  int font_px = 0;  // text height (the font's em) in pixels
  float margin = 0;
  Rect panel;     // the whole bottom strip
  Rect text;      // the status line's box (its top is the text's top)
  Rect bar;       // the scrub bar's track as drawn
  Rect bar_hit;   // where a click or a drag seeks: the track, widened for the hand
  Rect help_box;  // the key help panel, centred (its height fits `help_lines` lines)
};
OverlayLayout overlay_layout(int width, int height, int help_lines = 0);

// The frame of a stream of `frames` frames (0 .. frames - 1) under window x on the bar:
// the bar's left end is frame 0, its right end the last frame, clamped outside. 0 when
// frames < 1.
int64_t frame_at_x(const OverlayLayout& layout, double x, int64_t frames);
// How much of the bar is filled when `frame` of `frames` is shown (0 .. 1): the inverse of
// frame_at_x, so that a click fills the bar up to where it was.
float bar_fraction(int64_t frame, int64_t frames);

// What the status line says.
struct PlayerStatus {
  double time_s = 0;      // the media time shown
  double duration_s = 0;  // the stream's length
  int64_t frame = 0;      // the stream frame shown, 0-based
  int64_t frames = 0;     // frames in the stream
  double draw_fps = 0;    // frames drawn per second, measured (0: not yet known)
  bool paused = false;
  bool looping = false;
};
// "0:01.24 / 0:04.00  frame 32/100  25.0 fps  playing  loop off", into `out` (its capacity
// is reused: no allocation once it has grown to a line). Frames are counted from 1 here.
void format_status_line(const PlayerStatus& status, std::string& out);
// m:ss.cc, or h:mm:ss.cc from an hour; negative and NaN times are 0.
void format_media_time(double seconds, std::string& out);

// What a key of the player does. The player dispatches by this table and the help panel
// lists it, so that every key the player takes is listed.
enum class PlayerAction : uint8_t {
  kPlayPause,
  kSeekBack,        // 2 s
  kSeekForward,     // 2 s
  kSeekBackFar,     // 10 s (shift)
  kSeekForwardFar,  // 10 s (shift)
  kFrameBack,       // one frame, pausing
  kFrameForward,
  kToStart,
  kToEnd,
  kToggleLoop,
  kResetCamera,
  kToggleOverlay,
  kToggleHelp,
  kQuit,
};
struct KeyBinding {
  int key = 0;         // a WindowEvent key code (window.h), or 0 for a typed character
  int shift = -1;      // -1: either; 0: without shift; 1: with shift
  char32_t typed = 0;  // for key 0: the character typed (layout independent, e.g. '?')
  PlayerAction action = PlayerAction::kQuit;
  std::string_view keys;  // how the help names the key
  std::string_view what;
};
std::span<const KeyBinding> player_key_bindings();
// The action of a key press or repeat (key, GLFW mods), or of a typed character.
std::optional<PlayerAction> action_for_key(int key, int mods);
std::optional<PlayerAction> action_for_char(char32_t typed);
// The help panel's lines: a title, every binding as "keys" + "what" (several keys of one
// action joined), then the mouse's.
struct HelpLine {
  std::string keys;
  std::string what;
};
std::vector<HelpLine> key_help_lines();

// A font for the overlay: a coverage atlas (R8) and per-character quads for ASCII 32..126.
struct OverlayFont {
  struct Glyph {
    float x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // the quad from the pen (on the baseline), pixels
    float s0 = 0, t0 = 0, s1 = 0, t1 = 0;  // its atlas coordinates, 0..1
    float advance = 0;
  };
  int atlas_width = 0, atlas_height = 0;
  std::vector<uint8_t> atlas;  // atlas_width * atlas_height coverage, rows top to bottom
  std::array<Glyph, 95> glyphs{};
  float ascent = 0;                // baseline below the text's top
  float line_height = 0;           // baseline to baseline
  float solid_s = 0, solid_t = 0;  // a fully covered texel, for filled rectangles
  bool truetype = false;           // false: the 5x7 bitmap font
  const Glyph& glyph(char c) const;
  float text_width(std::string_view text) const;
};
// Rasterises a TrueType font at px pixels per em (kIo when unreadable, kInvalid when it is
// not a font stb_truetype reads).
Result<OverlayFont> truetype_overlay_font(const std::string& path, int px);
// The built-in 5x7 font at the integer scale that makes its capitals about px * 0.7 high.
OverlayFont bitmap_overlay_font(int px);
// The font file the overlay uses (the build's M4FACE_OVERLAY_FONT).
std::string_view overlay_font_path();

// What to draw this frame.
struct OverlayContent {
  bool show_status = true;  // the status line and the scrub bar (H)
  bool show_help = false;   // the key help panel (?)
  PlayerStatus status;
};

// Draws the overlay with GL, 2-D over whatever is in the target. Create it with the
// context current, after the Renderer; use it on that context only. It allocates nothing
// per frame once its buffers have grown, except when the target's height changes (the
// font is rasterised anew for the new size).
class Overlay {
 public:
  static Result<Overlay> create(GetProcAddressFn get_proc);
  Overlay(Overlay&&) noexcept;
  Overlay& operator=(Overlay&&) noexcept;
  ~Overlay();

  Status draw(const OverlayContent& content, const Target& target);
  bool uses_truetype() const;  // false when it fell back to the bitmap font

  struct Impl;

 private:
  explicit Overlay(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace m4face::render
