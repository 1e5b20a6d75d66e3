#include "m4face/codec/interpolate.h"

#include <array>

namespace m4face::codec {
namespace {

struct Counterparts {
  std::array<int, fapu::kNumFaps + 1> lr{};   // by FAP number, 0 = none
  std::array<int, fapu::kNumFaps + 1> lip{};  // source FAP the lip rule copies from
};

const Counterparts& counterparts() {
  static const Counterparts c = [] {
    Counterparts t;
    for (int f = 1; f <= fapu::kNumFaps; ++f) {
      t.lr[static_cast<size_t>(f)] = fapu::lr_counterpart(f);
      // Both directions for every inner/outer pair, as the standard recommends (spec
      // §7.1, [M]); Xface copies 12 -> 59 and 13 -> 60 but not back, which leaves the
      // inner corners behind when a stream sends only the outer lip (vreng's samples).
      t.lip[static_cast<size_t>(f)] = fapu::lip_counterpart(f);
    }
    return t;
  }();
  return c;
}

}  // namespace

int interpolate_faps(FapFrame& frame, const InterpolationSettings& settings) {
  const Counterparts& c = counterparts();
  auto fillable = [&](int f) {
    FapMask m = frame.mask[static_cast<size_t>(f - 1)];
    return m == FapMask::kInterpolate || (settings.fill_absent && m == FapMask::kAbsent);
  };
  int filled = 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int pass = 0; pass < 2; ++pass) {
      const bool lr = pass == 0;
      if (lr ? !settings.left_right : !settings.inner_outer_lips) continue;
      const auto& table = lr ? c.lr : c.lip;
      for (int f = 3; f <= fapu::kNumFaps; ++f) {
        const int src = table[static_cast<size_t>(f)];
        if (src == 0 || !fillable(f) || !frame.has(src)) continue;
        frame.set(f, frame.get(src));
        ++filled;
        changed = true;
      }
    }
  }
  return filled;
}

}  // namespace m4face::codec
