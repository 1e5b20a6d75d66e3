// Fuzz target: encode -> decode round trip. The input bytes choose the settings
// (fap_quant, intra_every, interpolate_pairs, interpolate_inner_outer, seek_points) and the frames
// (gaps, masks with kInterpolate, values near the codable limits, FAP 1/2 sub-fields, counterparts
// copied so that pairs can be left out). When the encoder accepts the frames, the strict decoder
// must give back fba_decoded_frame of each within +-QP * fap_quant / 2 (with exact masks
// when interpolate_pairs is off); anything else aborts.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "m4face/codec/fba.h"
#include "m4face/fapu/tables.h"

using namespace m4face;
using namespace m4face::codec;

namespace {
struct Bytes {
  const uint8_t* p;
  size_t n;
  uint32_t next(int count) {
    uint32_t v = 0;
    for (int i = 0; i < count; ++i) {
      v = (v << 8) | (n ? *p : 0u);
      if (n) ++p, --n;
    }
    return v;
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Bytes in{data, size};
  FbaEncoderSettings s;
  s.fap_quant = static_cast<int>(in.next(1) % 32);
  const uint32_t flags = in.next(1);
  s.intra_every = 1 + static_cast<int>(flags % 16);
  s.interpolate_pairs = (flags & 16u) == 0;
  s.interpolate_inner_outer = s.interpolate_pairs && (flags & 64u) != 0;
  s.seek_points = (flags & 128u) != 0;
  // Copy each FAP with a counterpart from it (left to right, inner to outer lips) so
  // interpolated pairs are found; the copy may be off by a byte's worth.
  const bool symmetric = (flags & 32u) != 0;
  const int divisor = s.fap_quant == 0 ? 1 : s.fap_quant;
  // The largest codable magnitude of a FAP, (1860 / divisor + 1/2) steps.
  auto limit_of = [&](int fap) {
    const int64_t step = int64_t{fapu::fap(fap).qp} * s.fap_quant;
    return step == 0 ? int64_t{1860} : (1860 / divisor) * step + step / 2;
  };
  std::vector<FapFrame> frames;
  int64_t number = 0;
  while (in.n > 0 && frames.size() < 64) {
    FapFrame f;
    const uint32_t gap = in.next(1);
    number += gap < 200 ? 1 : gap - 198;
    f.frame_number = number;
    f.time_s = static_cast<double>(number) / s.fps;
    for (int fap = 1; fap <= fapu::kNumFaps; ++fap) {
      const uint32_t m = in.next(1) % 4;
      const size_t i = static_cast<size_t>(fap - 1);
      if (m == 0) continue;
      if (m == 1) {
        f.mask[i] = FapMask::kInterpolate;
        continue;
      }
      f.mask[i] = FapMask::kPresent;
      if (fap == 1) {
        f.viseme = {static_cast<int32_t>(in.next(1) % 15), static_cast<int32_t>(in.next(1) % 15),
                    static_cast<int32_t>(in.next(1) % 64), (in.next(1) & 1) != 0};
      } else if (fap == 2) {
        f.expression = {static_cast<int32_t>(in.next(1) % 7),
                        static_cast<int32_t>(in.next(1) % 64),
                        static_cast<int32_t>(in.next(1) % 7),
                        static_cast<int32_t>(in.next(1) % 64),
                        (in.next(1) & 1) != 0,
                        (in.next(1) & 2) != 0};
      } else {
        const int64_t raw = static_cast<int16_t>(in.next(2));
        f.value[i] = static_cast<int32_t>(raw * limit_of(fap) / 32768);
      }
    }
    if (symmetric) {
      for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
        const size_t i = static_cast<size_t>(fap - 1);
        const int lr = fapu::lr_counterpart(fap), lip = fapu::lip_counterpart(fap);
        const int from = lr != 0 && lr < fap ? lr : (lip != 0 && lip < fap ? lip : 0);
        if (from == 0 || f.mask[i] != FapMask::kPresent || !f.has(from)) continue;
        const int64_t lim = limit_of(fap);
        const int64_t v = f.get(from) + static_cast<int8_t>(in.next(1)) / 64;
        f.value[i] = static_cast<int32_t>(std::clamp(v, -lim, lim));
      }
    }
    frames.push_back(f);
  }
  Result<std::vector<uint8_t>> bytes = encode_fba(frames, s);
  if (!bytes.ok()) std::abort();  // every frame built above is codable
  FbaDecoderSettings ds;
  ds.strict = true;
  Result<std::vector<FapFrame>> out = decode_fba(*bytes, ds);
  if (!out.ok() || out->size() != frames.size()) std::abort();
  for (size_t k = 0; k < frames.size(); ++k) {
    const FapFrame a = fba_decoded_frame(frames[k]);
    const FapFrame& b = (*out)[k];
    if (b.frame_number != a.frame_number - frames[0].frame_number) std::abort();
    if (a.mask[0] != b.mask[0] || a.mask[1] != b.mask[1]) std::abort();
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
      const FapMask am = a.mask[static_cast<size_t>(fap - 1)];
      const FapMask bm = b.mask[static_cast<size_t>(fap - 1)];
      if (am != FapMask::kPresent) {
        const bool exact = !s.interpolate_pairs || am == FapMask::kInterpolate;
        if ((exact && bm != am) || bm == FapMask::kPresent || b.get(fap) != 0) std::abort();
        continue;
      }
      if (bm != FapMask::kPresent) std::abort();
      if (std::abs(int64_t{a.get(fap)} - b.get(fap)) > fba_tolerance(fap, s.fap_quant))
        std::abort();
    }
    const int tol = s.fap_quant / 2;
    if (a.has(1) &&
        (a.viseme.select1 != b.viseme.select1 || a.viseme.select2 != b.viseme.select2 ||
         a.viseme.def != b.viseme.def || std::abs(a.viseme.blend - b.viseme.blend) > tol))
      std::abort();
    if (a.has(2) &&
        (a.expression.select1 != b.expression.select1 ||
         a.expression.select2 != b.expression.select2 ||
         a.expression.init_face != b.expression.init_face || a.expression.def != b.expression.def ||
         std::abs(a.expression.intensity1 - b.expression.intensity1) > tol ||
         std::abs(a.expression.intensity2 - b.expression.intensity2) > tol))
      std::abort();
  }
  return 0;
}
