// Private to codec/: what the FBA encoder and decoder share (spec §6). The syntax itself
// lives in fba_decoder.cpp (parse_*) and fba_encoder.cpp (write_*), which mirror each other.
//
// Choices where the standard's FBA syntax (docs/formats.md §6) is ambiguous ([M]: marked
// uncertain in the notes the codec was rebuilt from; [V-dec], [V-enc], [V-faps]: what the
// reference decoder, encoder and FAP code do; [V]: both):
//  1. fba_object_coding_type is 1 bit ([V-dec] "changed from 2 to 1 -edp"; a 2-bit v1
//     field is [M], spec §6.8 item 1). Value 1 (DCT, §6.7) is rejected as kUnsupported.
//  2. number_of_frames_to_skip in plane k counts the frames skipped after frame k, as the
//     reference decoder's NEXT_PTS rule does ([V-dec], §6.2 "Time stamps").
//  3. End of object: 0x000001B1 ([V]). Any other start code but the plane start code
//     also ends the object ([M] reading, §6.2); lenient accepts it with a warning,
//     strict rejects it. Bytes after the end code: strict kTrailingData, lenient warning.
//  4. Plane start codes are optional before any plane ([V-dec]); the encoder writes one
//     before every intra plane but the first only with seek_points (the reference
//     encoder never writes one, and reference decoders mishandle some).
//  5. next_start_code() stuffing is '0' then '1's to the byte boundary, 0x7F when already
//     aligned ([V-enc]). The decoder also accepts an aligned start code without stuffing;
//     lenient also accepts all-zero stuffing bits.
//  6. fap_mask_type 2 parses like 1; a '0' bit marks the FAP FapMask::kInterpolate ([M]
//     meaning, [V-dec] parsing). Type 0: absent; type 3: all present.
//  7. is_*_new_max/min = 0 selects the default range: Table C-1 value rounded up to a
//     multiple of 60, divided by fap_quant ([V-dec]); the encoder always sends all four.
//  8. Marker bits must be '1' ([M]): strict rejects a '0', lenient warns.
//  9. A frame rate of 0 cannot time frames: strict rejects it, lenient uses the
//     reference default of 30 fps with a warning.
// 10. Blends and intensities are reconstructed as prev + diff * fap_quant and may leave
//     0..63 by less than fap_quant/2; the decoder clamps its output to 0..63 and keeps the
//     unclamped value as the prediction (closed loop, as the encoder).
// 11. Time codes carry whole seconds (hours 5, minutes 6, marker, seconds 6 bits).
// 12. A '0' mask bit in a type 2 group ("interpolate", choice 6) is filled by the §7.1
//     default rules (fill_interpolated below) when a counterpart is transmitted; the
//     encoder relies on exactly this fill when it leaves out an interpolated pair FAP
//     (by default only left/right pairs, the ones reference decoders fill too).
// 13. A '0' mask bit in a type 1 group is "not transmitted": the FAP stays kAbsent even
//     when its left/right counterpart is transmitted. Reference decoders fill it from the
//     counterpart; FbaDecoderSettings::fill_absent_pairs does the same (spec §6.8 item 5
//     leaves the rule open; the default and its reason are in fba.h).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "m4face/codec/arith.h"
#include "m4face/codec/fap_frame.h"
#include "m4face/codec/interpolate.h"
#include "m4face/fapu/tables.h"

namespace m4face::codec::fba {

inline constexpr int kRangeDelta = 60;  // RANGE_DELTA [V-com]
inline constexpr int kMaxRangeK = 31;   // 5-bit min/max field
inline constexpr int kMaxQuant = 31;    // 5-bit fap_quant
inline constexpr int kVisemeSelectMax = 14;
inline constexpr int kExpressionSelectMax = 6;
inline constexpr int kHighLevelMax = 63;               // blend and intensities
inline constexpr int kMaxFrameRate16 = 255 * 16 + 15;  // frame_rate 8 bits + seconds/16 4 bits
inline constexpr double kDefaultFrameRate = 30.0;      // DEF_FRAME_RATE [V-com]

// First FAP of groups 1..10, and one past the last FAP (spec §1.1 mask_index).
inline constexpr std::array<int, fapu::kNumGroups + 1> kGroupFirst = {1,  3,  19, 31, 39, 43,
                                                                      48, 51, 61, 65, 69};

// Coding slots, one model pair (intra, predictive) each: the seven FAP 1/2 sub-fields,
// then FAPs 3..68.
inline constexpr int kSlotVisemeSelect1 = 0;
inline constexpr int kSlotVisemeSelect2 = 1;
inline constexpr int kSlotVisemeBlend = 2;
inline constexpr int kSlotExprSelect1 = 3;
inline constexpr int kSlotExprIntensity1 = 4;
inline constexpr int kSlotExprSelect2 = 5;
inline constexpr int kSlotExprIntensity2 = 6;
inline constexpr int kNumSlots = 7 + fapu::kNumFaps - 2;
constexpr int slot_of_fap(int fap) {
  return fap + 4;
}  // FAP 3 -> slot 7

inline int quant_divisor(int fap_quant) {
  return fap_quant == 0 ? 1 : fap_quant;
}
// Range in quantised units coded by a 5-bit min/max value k (spec §6.3).
inline int32_t range_from_k(int k, int fap_quant) {
  return k * kRangeDelta / quant_divisor(fap_quant);
}
// The range used when a new min/max flag is 0 (spec §1.3e, §6.3).
inline int32_t default_range(int table_max, int fap_quant) {
  return (table_max + kRangeDelta - 1) / kRangeDelta * kRangeDelta / quant_divisor(fap_quant);
}
// Fixed range of blends and intensities in quantised units (spec §6.3).
inline int32_t high_level_range(int fap_quant) {
  return fap_quant == 0 ? kHighLevelMax : (kHighLevelMax + fap_quant / 2) / fap_quant;
}
// Quantiser step of a slot; 0 means not quantised.
inline int32_t slot_step(int slot, int fap_quant) {
  if (slot == kSlotVisemeBlend || slot == kSlotExprIntensity1 || slot == kSlotExprIntensity2)
    return fap_quant;
  if (slot < 7) return 0;
  return fapu::fap(slot - 4).qp * fap_quant;
}
// Encoder quantiser [V-enc quant]: round half away from zero, with |x| <= q/2 -> 0.
inline int64_t quantise(int64_t x, int64_t q) {
  if (q == 0) return x;
  const int64_t a = x < 0 ? -x : x;
  const int64_t level = a <= q / 2 ? 0 : (a + q / 2) / q;
  return x < 0 ? -level : level;
}
inline int64_t dequantise(int64_t level, int64_t q) {
  return q == 0 ? level : level * q;
}
// The level for x with step q inside [lo, hi]: the quantiser's level, clamped when that
// still reconstructs x within q/2 (e.g. x = 3720, q = 16, hi = 1860 / 8 = 232). False when
// x cannot be coded within the tolerance.
inline bool quantise_into(int64_t x, int64_t q, int64_t lo, int64_t hi, int64_t& level) {
  level = quantise(x, q);
  if (level > hi) level = hi;
  if (level < lo) level = lo;
  const int64_t err = x - dequantise(level, q);
  return (err < 0 ? -err : err) <= q / 2;
}

// The fixed ranges of the FAP 1/2 sub-field slots: intra [0, max], predictive [-max, max].
inline int32_t sub_field_max(int slot, int fap_quant) {
  switch (slot) {
    case kSlotVisemeSelect1:
    case kSlotVisemeSelect2:
      return kVisemeSelectMax;
    case kSlotExprSelect1:
    case kSlotExprSelect2:
      return kExpressionSelectMax;
    default:
      return high_level_range(fap_quant);
  }
}

// The decoder's fill of kInterpolate FAPs (choice 12); the encoder simulates it.
inline void fill_interpolated(FapFrame& frame) {
  interpolate_faps(frame, InterpolationSettings{});
}

struct Ranges {
  std::array<int32_t, kNumSlots> imin{}, imax{}, pmin{}, pmax{};
};

// The intra and predictive models of all slots, in one arena reserved for the largest
// alphabets at construction, so rebuilding them at an intra plane allocates nothing.
class ModelSet {
 public:
  ModelSet() { arena_.reserve(static_cast<size_t>(2 * kNumSlots * (2 * 1860 + 2))); }
  // Rebuilds every model uniform over the alphabets of `r` (sizes 1..3721).
  void build(const Ranges& r) {
    size_t total = 0;
    for (int s = 0; s < kNumSlots; ++s)
      total += static_cast<size_t>(r.imax[s] - r.imin[s] + 2 + r.pmax[s] - r.pmin[s] + 2);
    arena_.resize(total);
    int32_t* p = arena_.data();
    for (int s = 0; s < kNumSlots; ++s) {
      const int ni = r.imax[s] - r.imin[s] + 1, np = r.pmax[s] - r.pmin[s] + 1;
      intra[static_cast<size_t>(s)].bind(p, ni);
      p += ni + 1;
      pred[static_cast<size_t>(s)].bind(p, np);
      p += np + 1;
    }
  }
  // The predictive model of `slot` as n + 1 cumulative counts, to save and restore it.
  std::span<int32_t> pred_counts(int slot) {
    ArithModel& m = pred[static_cast<size_t>(slot)];
    const auto at = static_cast<size_t>(m.cumul() - arena_.data());
    return std::span<int32_t>(arena_).subspan(at, static_cast<size_t>(m.size()) + 1);
  }
  std::array<ArithModel, kNumSlots> intra, pred;

 private:
  std::vector<int32_t> arena_;
};

}  // namespace m4face::codec::fba
