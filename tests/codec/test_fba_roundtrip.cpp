// Round trips of the FBA codec on synthetic streams (issue 3, "What must be shown").
#include <gtest/gtest.h>

#include "fba_test_util.h"

namespace m4face::codec {
namespace {

using namespace fba_test;

class FbaRoundTrip : public ::testing::TestWithParam<int> {};

TEST_P(FbaRoundTrip, RangeLimits) {
  const int fq = GetParam();
  FbaEncoderSettings s;
  s.fap_quant = fq;
  const std::vector<FapFrame> in = range_limit_frames(fq);
  expect_round_trip(in, encode_decode(in, s), fq, 25.0, "range limits");
}

TEST_P(FbaRoundTrip, HighLevelSelectsAndBlends) {
  const int fq = GetParam();
  FbaEncoderSettings s;
  s.fap_quant = fq;
  const std::vector<FapFrame> in = high_level_frames();
  expect_round_trip(in, encode_decode(in, s), fq, 25.0, "FAP 1/2");
}

TEST_P(FbaRoundTrip, ChangingMasksAndSkippedFrames) {
  const int fq = GetParam();
  for (bool pairs : {true, false}) {
    FbaEncoderSettings s;
    s.fap_quant = fq;
    s.interpolate_pairs = pairs;
    const std::vector<FapFrame> in = changing_mask_frames();
    expect_round_trip(in, encode_decode(in, s), fq, 25.0, "masks", !pairs);
  }
}

TEST_P(FbaRoundTrip, RandomWalkWithIntraEvery) {
  const int fq = GetParam();
  for (int every : {1, 7, 250}) {
    FbaEncoderSettings s;
    s.fap_quant = fq;
    s.intra_every = every;
    const std::vector<FapFrame> in =
        random_walk_frames(300, 17u + static_cast<unsigned>(every), fq);
    expect_round_trip(in, encode_decode(in, s), fq, 25.0,
                      "random walk, intra every " + std::to_string(every));
  }
}

TEST_P(FbaRoundTrip, SymmetricFacesWithInterpolatedPairs) {
  const int fq = GetParam();
  for (int every : {1, 10, 250}) {
    for (int asym : {0, 7}) {
      for (bool pairs : {true, false}) {
        FbaEncoderSettings s;
        s.fap_quant = fq;
        s.intra_every = every;
        s.interpolate_pairs = pairs;
        const std::vector<FapFrame> in =
            symmetric_frames(120, 3u + static_cast<unsigned>(every), fq, asym);
        expect_round_trip(in, encode_decode(in, s), fq, 25.0,
                          "symmetric, intra every " + std::to_string(every) +
                              ", asymmetric every " + std::to_string(asym) +
                              (pairs ? "" : ", no interpolated pairs"),
                          !pairs);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Quant, FbaRoundTrip, ::testing::Values(0, 1, 2, 4, 8, 31));

TEST(FbaRoundTrip, ZeroQuantIsExact) {
  FbaEncoderSettings s;
  s.fap_quant = 0;
  const std::vector<FapFrame> in = random_walk_frames(200, 5, 0);
  const std::vector<FapFrame> out = encode_decode(in, s);
  ASSERT_EQ(in.size(), out.size());
  for (size_t k = 0; k < in.size(); ++k) EXPECT_EQ(in[k].value, out[k].value) << k;
}

TEST(FbaRoundTrip, FrameRates) {
  for (double fps : {25.0, 10.0, 2.0, 30000.0 / 1001.0, 24000.0 / 1001.0, 12.5, 0.0625, 255.9375}) {
    FbaEncoderSettings s;
    s.fps = fps;
    std::vector<FapFrame> in;
    for (int n = 0; n < 3; ++n) {
      FapFrame f = frame_with(n * 2, fps);
      f.set(3, 100 * n);
      in.push_back(f);
    }
    Result<std::vector<uint8_t>> bytes = encode_fba(in, s);
    ASSERT_TRUE(bytes.ok()) << fps;
    std::unique_ptr<InputSource> src = memory_input(*bytes);
    auto dec = FbaDecoder::create(*src);
    ASSERT_TRUE(dec.ok());
    EXPECT_NEAR((*dec)->info().fps, fps, 1e-12) << fps;
    EXPECT_EQ((*dec)->info().format, "fba");
    FapFrame f;
    for (int n = 0; n < 3; ++n) {
      Result<bool> got = (*dec)->decode(f);
      ASSERT_TRUE(got.ok() && got.value());
      EXPECT_EQ(f.frame_number, n * 2);
      EXPECT_NEAR(f.time_s, n * 2 / fps, 1e-9);
    }
    Result<bool> end = (*dec)->decode(f);
    ASSERT_TRUE(end.ok());
    EXPECT_FALSE(end.value());
  }
  FbaEncoderSettings bad;
  bad.fps = 300;
  VectorSink sink;
  EXPECT_FALSE(FbaEncoder::create(bad, sink).ok());
}

TEST(FbaRoundTrip, TimeCodes) {
  FbaEncoderSettings s;
  s.time_codes = true;
  s.intra_every = 10;
  s.fps = 10;
  std::vector<FapFrame> in;
  for (int n = 0; n < 30; ++n) {
    FapFrame f = frame_with(n, 10.0);
    f.time_s = 3725.0 + n / 10.0;  // 1:02:05
    f.set(19, n);
    in.push_back(f);
  }
  Result<std::vector<uint8_t>> bytes = encode_fba(in, s);
  ASSERT_TRUE(bytes.ok());
  Result<std::vector<FapFrame>> out = decode_fba(*bytes);
  ASSERT_TRUE(out.ok()) << out.error().to_string();
  ASSERT_EQ(out->size(), 30u);
  for (int n = 0; n < 30; ++n)
    EXPECT_NEAR((*out)[static_cast<size_t>(n)].time_s, 3725.0 + n / 10.0, 1e-9);
}

TEST(FbaRoundTrip, EmptyStream) {
  Result<std::vector<uint8_t>> bytes = encode_fba({}, {});
  ASSERT_TRUE(bytes.ok());
  FbaDecoderSettings strict;
  strict.strict = true;
  Result<std::vector<FapFrame>> out = decode_fba(*bytes, strict);
  ASSERT_TRUE(out.ok()) << out.error().to_string();
  EXPECT_TRUE(out->empty());
}

// The raw masks (decoder interpolate off) of a stream encoded with default settings.
std::vector<FapFrame> decode_raw(const std::vector<FapFrame>& in, const FbaEncoderSettings& s) {
  Result<std::vector<uint8_t>> bytes = encode_fba(in, s);
  EXPECT_TRUE(bytes.ok());
  if (!bytes.ok()) return {};
  FbaDecoderSettings ds;
  ds.strict = true;
  ds.interpolate = false;
  Result<std::vector<FapFrame>> out = decode_fba(*bytes, ds);
  EXPECT_TRUE(out.ok()) << (out.ok() ? "" : out.error().to_string());
  return out.ok() ? *out : std::vector<FapFrame>{};
}

FapMask raw_mask(const FapFrame& f, int fap) {
  return f.mask[static_cast<size_t>(fap - 1)];
}

TEST(FbaPairs, EqualCounterpartsAreLeftOutAndFilledBack) {
  FbaEncoderSettings s;
  s.fap_quant = 1;
  const std::vector<FapFrame> in = symmetric_frames(60, 11, 1, 0);
  const std::vector<FapFrame> raw = decode_raw(in, s);
  ASSERT_EQ(raw.size(), in.size());
  // Exact copies (QP 1 eyelids) are left out as "interpolate", value 0 in the raw output.
  for (int fap : {20, 22}) {
    EXPECT_EQ(raw_mask(raw[5], fap), FapMask::kInterpolate) << fap;
    EXPECT_EQ(raw[5].get(fap), 0) << fap;
  }
  // FAP 7 is absent while 6 is present: nothing of group 2 may be left out, or the
  // decoder would fill FAP 7.
  for (int fap = 3; fap <= 18; ++fap)
    EXPECT_EQ(raw_mask(raw[5], fap), fap == 7 ? FapMask::kAbsent : FapMask::kPresent) << fap;
  // By default only left/right pairs are left out (reference decoders fill only those):
  // every FAP sent as "interpolate" has its left/right counterpart transmitted, and the
  // outer lips 51 and 52 (equal to the inner 4 and 5, no left/right pair) are coded.
  for (int fap = 3; fap <= 68; ++fap) {
    if (raw_mask(raw[5], fap) != FapMask::kInterpolate || !in[5].has(fap)) continue;
    ASSERT_NE(fapu::lr_counterpart(fap), 0) << fap;
    EXPECT_EQ(raw_mask(raw[5], fapu::lr_counterpart(fap)), FapMask::kPresent) << fap;
  }
  for (int fap : {51, 52}) EXPECT_EQ(raw_mask(raw[5], fap), FapMask::kPresent) << fap;
  EXPECT_EQ(raw_mask(raw[5], 54), FapMask::kInterpolate);  // equal to its pair 53
  // With interpolate_inner_outer, the outer lips equal to the inner ones go too.
  FbaEncoderSettings lips = s;
  lips.interpolate_inner_outer = true;
  const std::vector<FapFrame> raw_lips = decode_raw(in, lips);
  ASSERT_EQ(raw_lips.size(), in.size());
  for (int fap : {51, 52, 55, 56, 57, 58})
    EXPECT_EQ(raw_mask(raw_lips[5], fap), FapMask::kInterpolate) << fap;
  EXPECT_LT(encode_fba(in, lips)->size(), encode_fba(in, s)->size());
  // The default decoder gives every input FAP back, present, with its value.
  Result<std::vector<FapFrame>> full = decode_fba(encode_fba(in, s).value());
  ASSERT_TRUE(full.ok());
  for (size_t k = 0; k < in.size(); ++k) {
    for (int fap : {20, 22, 51, 56}) {
      ASSERT_TRUE((*full)[k].has(fap)) << k << " " << fap;
      ASSERT_EQ((*full)[k].get(fap), in[k].get(fap)) << k << " " << fap;
    }
    ASSERT_FALSE((*full)[k].has(7)) << k;
  }
  // And the stream is smaller than with every FAP coded.
  FbaEncoderSettings all = s;
  all.interpolate_pairs = false;
  const size_t with = encode_fba(in, s)->size(), without = encode_fba(in, all)->size();
  EXPECT_LT(with, without * 3 / 4) << with << " vs " << without;
  for (const FapFrame& f : decode_raw(in, all)) EXPECT_EQ(f.mask, fba_coded_mask(in[0].mask));
}

TEST(FbaPairs, ACounterpartThatDiffersOnceIsCoded) {
  FbaEncoderSettings s;
  s.fap_quant = 1;
  s.intra_every = 10;
  std::vector<FapFrame> in = symmetric_frames(40, 5, 1, 0);
  in[13].set(20, in[13].get(19) + 1);  // one frame, one unit off, in the second segment
  const std::vector<FapFrame> raw = decode_raw(in, s);
  ASSERT_EQ(raw.size(), in.size());
  for (size_t k = 0; k < raw.size(); ++k) {
    EXPECT_EQ(raw_mask(raw[k], 20), k >= 10 && k < 20 ? FapMask::kPresent : FapMask::kInterpolate)
        << k;
    if (k >= 10 && k < 20) {
      EXPECT_EQ(raw[k].get(20), in[k].get(20)) << k;
    }
  }
}

TEST(FbaPairs, DecoderFillsInterpolateBitsFromTheInput) {
  // An input FAP marked kInterpolate whose counterpart is present comes back filled.
  std::vector<FapFrame> in;
  for (int n = 0; n < 4; ++n) {
    FapFrame f = frame_with(n);
    f.set(31, 20 * n);
    f.mask[32 - 1] = FapMask::kInterpolate;
    f.mask[33 - 1] = FapMask::kInterpolate;  // its counterpart 34 is absent: stays unfilled
    in.push_back(f);
  }
  for (bool pairs : {true, false}) {
    FbaEncoderSettings s;
    s.fap_quant = 0;
    s.interpolate_pairs = pairs;
    Result<std::vector<FapFrame>> out = decode_fba(encode_fba(in, s).value());
    ASSERT_TRUE(out.ok());
    for (int n = 0; n < 4; ++n) {
      const FapFrame& f = (*out)[static_cast<size_t>(n)];
      EXPECT_TRUE(f.has(32));
      EXPECT_EQ(f.get(32), 20 * n);
      EXPECT_EQ(raw_mask(f, 33), FapMask::kInterpolate);
      EXPECT_EQ(raw_mask(f, 34), FapMask::kInterpolate);
    }
  }
}

TEST(FbaEncoder, RejectsUncodableValuesAndBadFrames) {
  FbaEncoderSettings s;
  s.fap_quant = 0;
  FapFrame f = frame_with(0);
  f.set(3, 1861);
  Result<std::vector<uint8_t>> r = encode_fba(std::vector<FapFrame>{f}, s);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::kOutOfRange);
  EXPECT_NE(r.error().message.find("FAP 3"), std::string::npos) << r.error().message;

  FapFrame v = frame_with(0);
  v.mask[0] = FapMask::kPresent;
  v.viseme.select1 = 15;
  r = encode_fba(std::vector<FapFrame>{v}, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::kOutOfRange);

  r = encode_fba(std::vector<FapFrame>{frame_with(3), frame_with(3)}, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::kInvalid);

  VectorSink sink;
  EXPECT_FALSE(FbaEncoder::create({.fap_quant = 32}, sink).ok());
  EXPECT_FALSE(FbaEncoder::create({.intra_every = 0}, sink).ok());
}

}  // namespace
}  // namespace m4face::codec

namespace m4face::codec {
namespace {

TEST(FbaInterop, FillAbsentPairsIsOptIn) {
  // FAP 19 sent, 20 not (a mask-type-1 group): m4face leaves 20 absent by default; with
  // fill_absent_pairs it copies 19, as reference decoders do after every frame.
  std::vector<FapFrame> in;
  for (int n = 0; n < 5; ++n) {
    FapFrame f;
    f.frame_number = n;
    f.set(19, 100 * n);
    f.set(6, 10 * n);
    in.push_back(f);
  }
  const std::vector<uint8_t> bytes = encode_fba(in, {}).value();
  const std::vector<FapFrame> plain = decode_fba(bytes).value();
  FbaDecoderSettings ref;
  ref.fill_absent_pairs = true;
  const std::vector<FapFrame> filled = decode_fba(bytes, ref).value();
  for (size_t k = 0; k < in.size(); ++k) {
    EXPECT_FALSE(plain[k].has(20));
    EXPECT_FALSE(plain[k].has(7));
    ASSERT_TRUE(filled[k].has(20));
    EXPECT_EQ(filled[k].get(20), in[k].get(19));
    EXPECT_EQ(filled[k].get(7), in[k].get(6));
    EXPECT_FALSE(filled[k].has(53));  // not the inner/outer rule
  }
}

TEST(FbaInterop, InnerOuterNeedsPairsAndSeekPointsAreOptIn) {
  FbaEncoderSettings s;
  s.interpolate_pairs = false;
  s.interpolate_inner_outer = true;
  VectorSink sink;
  auto enc = FbaEncoder::create(s, sink);
  ASSERT_FALSE(enc.ok());
  EXPECT_EQ(enc.error().kind, ErrorKind::kUsage);
  // 30 frames, intra every 10: plane start codes only with seek_points.
  std::vector<FapFrame> in;
  for (int n = 0; n < 30; ++n) {
    FapFrame f;
    f.frame_number = n;
    f.set(3, 7 * n);
    in.push_back(f);
  }
  FbaEncoderSettings d;
  d.intra_every = 10;
  auto count_codes = [](const std::vector<uint8_t>& b) {
    int n = 0;
    for (size_t i = 0; i + 3 < b.size(); ++i)
      n += b[i] == 0 && b[i + 1] == 0 && b[i + 2] == 1 && b[i + 3] == 0xBB;
    return n;
  };
  const std::vector<uint8_t> plain = encode_fba(in, d).value();
  d.seek_points = true;
  const std::vector<uint8_t> seek = encode_fba(in, d).value();
  EXPECT_EQ(count_codes(plain), 0);
  EXPECT_EQ(count_codes(seek), 2);
  EXPECT_EQ(decode_fba(plain).value(), decode_fba(seek).value());
}

}  // namespace
}  // namespace m4face::codec
