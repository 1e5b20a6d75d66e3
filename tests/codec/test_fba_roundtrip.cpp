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
  FbaEncoderSettings s;
  s.fap_quant = fq;
  const std::vector<FapFrame> in = changing_mask_frames();
  expect_round_trip(in, encode_decode(in, s), fq, 25.0, "masks");
}

TEST_P(FbaRoundTrip, RandomWalkWithIntraEvery) {
  const int fq = GetParam();
  for (int every : {1, 7, 250}) {
    FbaEncoderSettings s;
    s.fap_quant = fq;
    s.intra_every = every;
    const std::vector<FapFrame> in = random_walk_frames(300, 17u + static_cast<unsigned>(every), fq);
    expect_round_trip(in, encode_decode(in, s), fq, 25.0,
                      "random walk, intra every " + std::to_string(every));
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
  for (int n = 0; n < 30; ++n) EXPECT_NEAR((*out)[static_cast<size_t>(n)].time_s, 3725.0 + n / 10.0, 1e-9);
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
