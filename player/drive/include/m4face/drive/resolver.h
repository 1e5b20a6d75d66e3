// From a stream's FapFrame to the resolved low-level values the driver moves the face by:
// untransmitted FAPs, interpolation from counterparts, and FAP 1 / FAP 2 expansion.
#pragma once

#include <array>
#include <bitset>
#include <cstdint>

#include "m4face/codec/fap_frame.h"
#include "m4face/drive/fap_values.h"
#include "m4face/drive/high_level.h"

namespace m4face::drive {

// What a FAP that a frame does not transmit (FapMask::kAbsent) is worth.
enum class Untransmitted : uint8_t {
  kHold,     // the last value transmitted for it (0 before the first): the default, and
             // what the reference decoder and Xface do
  kNeutral,  // 0: the face returns to neutral wherever the stream stops sending
};

struct ResolveSettings {
  Untransmitted untransmitted = Untransmitted::kHold;
  // Also fill FAPs the frame does not transmit at all (kAbsent) from a transmitted
  // counterpart (rule 2) before rule 3, as the reference decoder does for left/right pairs
  // and Xface for inner/outer lips: a stream that sends only the outer lips (VREng's) then
  // moves the inner lips with them. Off: only kInterpolate FAPs are filled.
  bool fill_absent = true;
  const HighLevelTable* table = &HighLevelTable::standard();  // not owned; must outlive
};

// Stateful (it remembers the last transmitted values): feed the stream's frames in order.
// The rules, applied in this order for each frame:
// 1. FAPs 3-68 marked kPresent take the frame's value.
// 2. FAPs marked kInterpolate (fap_mask_type 2, spec §7.1) are filled from a counterpart
//    transmitted in this frame by codec::interpolate_faps with its default settings:
//    the left/right counterpart first (the pairs' positive directions mirror, so the
//    value is copied), then the inner/outer lip counterpart (both ways, the lip-corner
//    raises 12/59 and 13/60 included, as the standard recommends; Xface copies those
//    two inner to outer only), repeated until nothing changes; with `fill_absent`, kAbsent FAPs
//    too. A filled FAP counts as transmitted. With no transmitted counterpart it is untransmitted.
// 3. Untransmitted FAPs follow the setting: hold the last transmitted (or interpolated)
//    value, or 0.
// 4. FAP 1 and FAP 2 follow the same rule (a frame without FAP 1 holds the last viseme, or
//    drops it); present ones are expanded with add_viseme / add_expression.
// 5. Combination: the high-level values come first and the low-level values of rule 1-3
//    are added on top (final = viseme + expression + low-level), so a stream can refine a
//    viseme with, say, a little extra jaw. Unidirectional limits are applied later, by the
//    router, to the sum.
// Allocates nothing.
class FapResolver {
 public:
  explicit FapResolver(const ResolveSettings& settings = {}) : settings_(settings) {}

  // Resolves `frame` into `out` and updates the held state.
  void resolve(const codec::FapFrame& frame, FapValues& out);
  // Forgets every held value (back to neutral), as after a seek.
  void reset();
  // True once a frame carried an out-of-range viseme/expression select or blend (they are
  // clamped; see add_viseme). The caller reports it once.
  bool clamped_high_level() const { return clamped_; }

 private:
  ResolveSettings settings_;
  FapValues held_{};  // last transmitted low-level values
  codec::Viseme viseme_{};
  codec::Expression expression_{};
  bool has_viseme_ = false;
  bool has_expression_ = false;
  bool clamped_ = false;
};

// Linear interpolation a + (b - a) * t of every value (t in 0..1).
void lerp(const FapValues& a, const FapValues& b, double t, FapValues& out);

}  // namespace m4face::drive
