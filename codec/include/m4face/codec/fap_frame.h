// One frame of FAPs: which FAPs are present, their values, the high-level FAP 1/FAP 2
// sub-fields and the frame's time. The common currency of the .fap reader/writer, the
// binary FBA codec and the player's driver.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "m4face/fapu/tables.h"

namespace m4face::codec {

// FAP 1 sub-fields (spec §4.3). blend 0..63: 63 = viseme 1 fully applied.
struct Viseme {
  int32_t select1 = 0;  // 0..14
  int32_t select2 = 0;  // 0..14
  int32_t blend = 0;    // 0..63
  bool def = false;     // viseme_def
  friend bool operator==(const Viseme&, const Viseme&) = default;
};

// FAP 2 sub-fields (spec §4.3), in bitstream and text order.
struct Expression {
  int32_t select1 = 0;     // 0..6
  int32_t intensity1 = 0;  // 0..63
  int32_t select2 = 0;     // 0..6
  int32_t intensity2 = 0;  // 0..63
  bool init_face = false;
  bool def = false;  // expression_def
  friend bool operator==(const Expression&, const Expression&) = default;
};

// Per-FAP presence in a frame.
enum class FapMask : uint8_t {
  kAbsent = 0,       // not transmitted: the player holds or resets it (a setting)
  kPresent = 1,      // transmitted in this frame
  kInterpolate = 2,  // not transmitted, and the stream asks the decoder to interpolate it
                     // (fap_mask_type 2, spec §6.2 and §7)
};

struct FapFrame {
  // Index fap - 1. mask[0]/mask[1] are FAP 1/FAP 2 (their values live in viseme/expression).
  std::array<FapMask, fapu::kNumFaps> mask{};
  // Low-level values in FAP units (value[i] for FAP i + 1); meaningful where present.
  std::array<int32_t, fapu::kNumFaps> value{};
  Viseme viseme;
  Expression expression;
  int64_t frame_number = 0;  // as written in the stream (may start at 1, may be sparse)
  double time_s = 0;         // presentation time in seconds

  bool has(int fap) const { return mask[fap - 1] == FapMask::kPresent; }
  int32_t get(int fap) const { return value[fap - 1]; }
  void set(int fap, int32_t v) {
    mask[fap - 1] = FapMask::kPresent;
    value[fap - 1] = v;
  }
  friend bool operator==(const FapFrame&, const FapFrame&) = default;
};

// Stream-level facts, from a .fap header or an FBA object's first plane header.
struct StreamInfo {
  std::string format = "fap";  // "fap" (text) or "fba" (binary bitstream)
  std::string version;         // .fap: "2.0", "2.1", "2.2" as written; fba: ""
  std::string name;            // .fap header name; fba: ""
  double fps = 25.0;
  int64_t declared_frames = -1;  // frame count the header declares, -1 if none
  int64_t byte_size = -1;        // size of the input in bytes when known (for bitrates)
};

}  // namespace m4face::codec
