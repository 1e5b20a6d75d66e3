// Helpers shared by the FBA codec tests: the round-trip check (synthetic streams are in
// fba_frames.h).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "fba_frames.h"

namespace m4face::codec::fba_test {

// decode(encode(x)) == fba_decoded_frame(x) (x with the coded mask and its kInterpolate
// FAPs filled by the §7.1 rules) within +-QP * fap_quant / 2 (exactly for fap_quant 0):
// every FAP it transmits comes back kPresent, FAP 1/2 selects and flags exactly, frame
// numbers relative to the first frame. An untransmitted FAP comes back untransmitted with
// value 0, kInterpolate where it is kInterpolate; where it is kAbsent it may come back
// kInterpolate only with `exact_masks` false (a group carrying an interpolated pair,
// FbaEncoderSettings::interpolate_pairs).
inline void expect_round_trip(const std::vector<FapFrame>& in, const std::vector<FapFrame>& out,
                              int fap_quant, double fps, const std::string& what,
                              bool exact_masks = false) {
  ASSERT_EQ(in.size(), out.size()) << what;
  const int64_t first = in.empty() ? 0 : in[0].frame_number;
  const int32_t hl_tol = fap_quant / 2;
  for (size_t k = 0; k < in.size(); ++k) {
    const FapFrame a = fba_decoded_frame(in[k]);
    const FapFrame& b = out[k];
    SCOPED_TRACE(what + ", frame index " + std::to_string(k));
    ASSERT_EQ(a.frame_number - first, b.frame_number);
    EXPECT_NEAR(b.time_s, static_cast<double>(b.frame_number) / fps, 1e-9);
    ASSERT_EQ(a.mask[0], b.mask[0]);
    ASSERT_EQ(a.mask[1], b.mask[1]);
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
      const FapMask am = a.mask[static_cast<size_t>(fap - 1)];
      const FapMask bm = b.mask[static_cast<size_t>(fap - 1)];
      if (am != FapMask::kPresent) {
        if (exact_masks || am == FapMask::kInterpolate) {
          ASSERT_EQ(am, bm) << "FAP " << fap;
        } else {
          ASSERT_NE(bm, FapMask::kPresent) << "FAP " << fap;
        }
        EXPECT_EQ(b.get(fap), 0) << "FAP " << fap;
        continue;
      }
      ASSERT_EQ(bm, FapMask::kPresent) << "FAP " << fap;
      const int32_t tol = fba_tolerance(fap, fap_quant);
      ASSERT_LE(std::abs(a.get(fap) - b.get(fap)), tol)
          << "FAP " << fap << ": " << a.get(fap) << " -> " << b.get(fap);
    }
    if (a.has(1)) {
      EXPECT_EQ(a.viseme.select1, b.viseme.select1);
      EXPECT_EQ(a.viseme.select2, b.viseme.select2);
      EXPECT_EQ(a.viseme.def, b.viseme.def);
      EXPECT_LE(std::abs(a.viseme.blend - b.viseme.blend), hl_tol);
    }
    if (a.has(2)) {
      EXPECT_EQ(a.expression.select1, b.expression.select1);
      EXPECT_EQ(a.expression.select2, b.expression.select2);
      EXPECT_EQ(a.expression.init_face, b.expression.init_face);
      EXPECT_EQ(a.expression.def, b.expression.def);
      EXPECT_LE(std::abs(a.expression.intensity1 - b.expression.intensity1), hl_tol);
      EXPECT_LE(std::abs(a.expression.intensity2 - b.expression.intensity2), hl_tol);
    }
  }
}

inline std::vector<FapFrame> encode_decode(const std::vector<FapFrame>& frames,
                                           const FbaEncoderSettings& settings) {
  Result<std::vector<uint8_t>> bytes = encode_fba(frames, settings);
  EXPECT_TRUE(bytes.ok()) << (bytes.ok() ? "" : bytes.error().to_string());
  if (!bytes.ok()) return {};
  FbaDecoderSettings ds;
  ds.strict = true;
  Result<std::vector<FapFrame>> out = decode_fba(*bytes, ds);
  EXPECT_TRUE(out.ok()) << (out.ok() ? "" : out.error().to_string());
  if (!out.ok()) return {};
  return std::move(*out);
}

}  // namespace m4face::codec::fba_test
