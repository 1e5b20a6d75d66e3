// Untransmitted FAPs, counterpart interpolation and high-level expansion (spec §4.3, §7.1).
#include "m4face/drive/resolver.h"

#include "m4face/codec/interpolate.h"

namespace m4face::drive {

void FapResolver::resolve(const codec::FapFrame& input, FapValues& out) {
  // Rule 2 is the codec's interpolation (filled FAPs become kPresent). The copy lives on
  // the stack.
  codec::FapFrame frame = input;
  codec::InterpolationSettings fill;
  fill.fill_absent = settings_.fill_absent;
  codec::interpolate_faps(frame, fill);
  const bool hold = settings_.untransmitted == Untransmitted::kHold;
  std::array<double, fapu::kNumFaps> low{};
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    const size_t i = static_cast<size_t>(f - 1);
    switch (frame.mask[i]) {
      case codec::FapMask::kPresent:
        held_.value[i] = frame.value[i];
        low[i] = frame.value[i];
        continue;
      case codec::FapMask::kInterpolate:  // no transmitted counterpart
      case codec::FapMask::kAbsent:
        break;
    }
    low[i] = hold ? held_.value[i] : 0;
  }

  if (frame.mask[0] == codec::FapMask::kPresent) {
    viseme_ = frame.viseme;
    has_viseme_ = true;
  } else if (!hold) {
    has_viseme_ = false;
  }
  if (frame.mask[1] == codec::FapMask::kPresent) {
    expression_ = frame.expression;
    has_expression_ = true;
  } else if (!hold) {
    has_expression_ = false;
  }

  out = FapValues{};
  if (has_viseme_ && !add_viseme(*settings_.table, viseme_, out)) clamped_ = true;
  if (has_expression_ && !add_expression(*settings_.table, expression_, out)) clamped_ = true;
  for (size_t i = 2; i < low.size(); ++i) out.value[i] += low[i];
  out.value[0] = out.value[1] = 0;
}

void FapResolver::reset() {
  held_ = FapValues{};
  has_viseme_ = has_expression_ = false;
}

void lerp(const FapValues& a, const FapValues& b, double t, FapValues& out) {
  for (size_t i = 0; i < out.value.size(); ++i)
    out.value[i] = a.value[i] + (b.value[i] - a.value[i]) * t;
}

}  // namespace m4face::drive
