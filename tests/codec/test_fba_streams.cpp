// FBA streams: golden bytes, the four adversarial tests, headers written by hand (BAP,
// DCT), streaming in chunks, flush, and the shared samples.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "fba_test_util.h"
#include "m4face/codec/bit_reader.h"
#include "m4face/codec/stream.h"

namespace m4face::codec {
namespace {

using namespace fba_test;

std::vector<FapFrame> golden1_frames() {
  FapFrame f = frame_with(0);
  f.set(3, 100);
  f.set(48, -340);
  return {f};
}

std::vector<FapFrame> golden2_frames() {
  std::vector<FapFrame> v;
  const int64_t numbers[] = {0, 1, 20};
  for (int i = 0; i < 3; ++i) {
    FapFrame f = frame_with(numbers[i], 30000.0 / 1001);
    f.mask[0] = FapMask::kPresent;
    f.viseme = {i * 5, 14 - i, 20 * i + 3, i == 1};
    f.mask[1] = FapMask::kPresent;
    f.expression = {i, 60 - i * 7, 6 - i, i * 9, i == 2, i == 0};
    f.set(19, 100 * i - 50);
    v.push_back(f);
  }
  return v;
}

std::vector<FapFrame> golden3_frames() {
  std::vector<FapFrame> v;
  for (int i = 0; i < 4; ++i) {
    FapFrame f = frame_with(i, 10);
    f.time_s = 61 + i / 10.0;
    f.set(31, 10 * i);
    f.set(32, -10 * i);
    if (i >= 2) f.mask[33 - 1] = FapMask::kInterpolate;
    f.set(65, 900 - i);
    v.push_back(f);
  }
  return v;
}

// Interpolated pairs: FAP 20 equals FAP 19 and outer lip 51 equals inner 4, so both are
// sent as "interpolate" (fap_mask_type 2).
std::vector<FapFrame> golden4_frames() {
  std::vector<FapFrame> v;
  for (int i = 0; i < 3; ++i) {
    FapFrame f = frame_with(i);
    f.set(4, 30 * i - 20);
    f.set(19, 200 * i);
    f.set(20, 200 * i);
    f.set(51, 30 * i - 20);
    v.push_back(f);
  }
  return v;
}

FbaEncoderSettings golden2_settings() {
  FbaEncoderSettings s;
  s.fap_quant = 2;
  s.fps = 30000.0 / 1001;
  return s;
}

FbaEncoderSettings golden3_settings() {
  FbaEncoderSettings s;
  s.fap_quant = 0;
  s.intra_every = 2;
  s.fps = 10;
  s.time_codes = true;
  s.seek_points = true;  // kGolden3 has the plane start code of --seek-points
  return s;
}

// kGolden4 leaves out an inner/outer lip FAP: opt-in since reference decoders do not
// fill those (issue 13).
FbaEncoderSettings golden4_settings() {
  FbaEncoderSettings s;
  s.interpolate_inner_outer = true;
  return s;
}

// One intra plane (no plane start code: it is the first), FAPs 3 and 48, fap_quant 1, 25 fps.
const std::vector<uint8_t> kGolden1 = {0x00, 0x00, 0x01, 0xBA, 0xB1, 0x90, 0x01, 0x96, 0x00,
                                       0x02, 0x49, 0x2C, 0x92, 0x1F, 0x0F, 0xFF, 0x83, 0xF0,
                                       0x7F, 0xF8, 0x7F, 0x07, 0xFF, 0x83, 0xF0, 0x7F, 0xF8,
                                       0x3F, 0x26, 0x17, 0x00, 0x00, 0x01, 0xB1};
// FAP 1, FAP 2 and FAP 19 over three frames (one intra, two predictive, the last after
// 18 skipped frames), fap_quant 2, 29.97 fps (frequency_offset).
const std::vector<uint8_t> kGolden2 = {
    0x00, 0x00, 0x01, 0xBA, 0xB1, 0xE0, 0x82, 0xF2, 0xC0, 0x04, 0x92, 0x49, 0x0F, 0xF8, 0x3F, 0xFF,
    0xF0, 0xFF, 0xFF, 0xE2, 0xFF, 0xFF, 0xC1, 0xFF, 0xFE, 0xFF, 0x9B, 0xB9, 0x87, 0x43, 0xF3, 0x54,
    0x1D, 0xDB, 0x62, 0x86, 0x15, 0x25, 0x5B, 0x8D, 0xE4, 0x42, 0x2D, 0x00, 0x00, 0x01, 0xB1};
// Four frames, intra every 2, a mask change with fap_mask_type 2 (kInterpolate),
// fap_quant 0, 10 fps, time codes, seek points (the plane start code 00 00 01 BB).
const std::vector<uint8_t> kGolden3 = {
    0x00, 0x00, 0x01, 0xBA, 0xB0, 0xA0, 0x40, 0x0C, 0x10, 0x24, 0x97, 0x02, 0x49, 0x25, 0x83, 0xFF,
    0xC0, 0x0F, 0xFD, 0xFF, 0xE0, 0x07, 0xFE, 0x0F, 0xF0, 0x83, 0xFF, 0x07, 0xF8, 0x03, 0xFF, 0x84,
    0x00, 0x96, 0x94, 0x33, 0x7F, 0x00, 0x00, 0x01, 0xBB, 0xB0, 0xA0, 0x40, 0x0C, 0x10, 0x24, 0x9B,
    0x02, 0x49, 0x25, 0x83, 0xFF, 0xC2, 0x0F, 0xFD, 0xFF, 0xE0, 0x0F, 0xFE, 0x0F, 0xF0, 0x83, 0xFF,
    0x07, 0xF8, 0x03, 0xFF, 0x86, 0xA4, 0xF8, 0xA9, 0x69, 0x43, 0x37, 0x00, 0x00, 0x01, 0xB1};

// Three frames, FAPs 4 and 19 coded, 20 and 51 sent as "interpolate" (groups 2, 3 and 8
// with fap_mask_type 2), fap_quant 1, 25 fps, interpolate_inner_outer.
const std::vector<uint8_t> kGolden4 = {0x00, 0x00, 0x01, 0xBA, 0xB1, 0x90, 0x01, 0x95, 0x00, 0x03,
                                       0x40, 0x04, 0x92, 0x60, 0x02, 0x43, 0xE0, 0xF0, 0x7F, 0xFE,
                                       0x1F, 0x07, 0xFF, 0xE1, 0xF2, 0x7F, 0xFE, 0x0F, 0x07, 0xFF,
                                       0xCA, 0x95, 0xEC, 0x72, 0xBB, 0x33, 0x00, 0x00, 0x01, 0xB1};

// The default encoder's output for the same frames (issue 13's interop defaults): golden 3
// without the plane start code (kGolden3 less its 7F 00 00 01 BB), golden 4 with the
// outer lip FAP 51 coded (reference decoders would not fill it from FAP 4); FAP 20 is
// still sent as "interpolate" from its left/right pair 19.
const std::vector<uint8_t> kGolden3Default = {
    0x00, 0x00, 0x01, 0xBA, 0xB0, 0xA0, 0x40, 0x0C, 0x10, 0x24, 0x97, 0x02, 0x49, 0x25, 0x83,
    0xFF, 0xC0, 0x0F, 0xFD, 0xFF, 0xE0, 0x07, 0xFE, 0x0F, 0xF0, 0x83, 0xFF, 0x07, 0xF8, 0x03,
    0xFF, 0x84, 0x00, 0x96, 0x94, 0x33, 0xB0, 0xA0, 0x40, 0x0C, 0x10, 0x24, 0x9B, 0x02, 0x49,
    0x25, 0x83, 0xFF, 0xC2, 0x0F, 0xFD, 0xFF, 0xE0, 0x0F, 0xFE, 0x0F, 0xF0, 0x83, 0xFF, 0x07,
    0xF8, 0x03, 0xFF, 0x86, 0xA4, 0xF8, 0xA9, 0x69, 0x43, 0x37, 0x00, 0x00, 0x01, 0xB1};
const std::vector<uint8_t> kGolden4Default = {
    0x00, 0x00, 0x01, 0xBA, 0xB1, 0x90, 0x01, 0x95, 0x00, 0x03, 0x40, 0x04, 0x92, 0x58, 0x02,
    0x43, 0xE0, 0xF0, 0x7F, 0xC1, 0xF0, 0xF8, 0x3F, 0xE1, 0xF8, 0x7C, 0x9F, 0xF0, 0xFC, 0x1E,
    0x0F, 0xF8, 0x3C, 0xAA, 0xA5, 0x7B, 0x1F, 0x12, 0xBB, 0x38, 0x5F, 0x00, 0x00, 0x01, 0xB1};

FbaDecoderSettings strict_settings() {
  FbaDecoderSettings s;
  s.strict = true;
  s.file_name = "t.fba";
  return s;
}

TEST(FbaGolden, EncoderOutputIsPinned) {
  EXPECT_EQ(encode_fba(golden1_frames(), {}).value(), kGolden1);
  EXPECT_EQ(encode_fba(golden2_frames(), golden2_settings()).value(), kGolden2);
  EXPECT_EQ(encode_fba(golden3_frames(), golden3_settings()).value(), kGolden3);
  EXPECT_EQ(encode_fba(golden4_frames(), golden4_settings()).value(), kGolden4);
  FbaEncoderSettings g3 = golden3_settings();
  g3.seek_points = false;
  EXPECT_EQ(encode_fba(golden3_frames(), g3).value(), kGolden3Default);
  EXPECT_EQ(encode_fba(golden4_frames(), {}).value(), kGolden4Default);
}

TEST(FbaGolden, DefaultGoldensDecodeLikeTheOptInOnes) {
  EXPECT_EQ(decode_fba(kGolden3Default, strict_settings()).value(),
            decode_fba(kGolden3, strict_settings()).value());
  Result<std::vector<FapFrame>> d = decode_fba(kGolden4Default, strict_settings());
  ASSERT_TRUE(d.ok()) << d.error().to_string();
  expect_round_trip(golden4_frames(), *d, 1, 25.0, "golden 4 default");
  FbaDecoderSettings raw = strict_settings();
  raw.interpolate = false;
  Result<std::vector<FapFrame>> r = decode_fba(kGolden4Default, raw);
  ASSERT_TRUE(r.ok());
  for (const FapFrame& f : *r) {
    EXPECT_EQ(f.mask[51 - 1], FapMask::kPresent);
    EXPECT_EQ(f.mask[20 - 1], FapMask::kInterpolate);
  }
}

TEST(FbaGolden, DecoderReadsThePinnedBytes) {
  Result<std::vector<FapFrame>> a = decode_fba(kGolden1, strict_settings());
  ASSERT_TRUE(a.ok()) << a.error().to_string();
  expect_round_trip(golden1_frames(), *a, 1, 25.0, "golden 1");
  EXPECT_EQ((*a)[0].get(3), 100);
  EXPECT_EQ((*a)[0].get(48), -340);
  Result<std::vector<FapFrame>> b = decode_fba(kGolden2, strict_settings());
  ASSERT_TRUE(b.ok()) << b.error().to_string();
  expect_round_trip(golden2_frames(), *b, 2, 30000.0 / 1001, "golden 2");
  EXPECT_EQ((*b)[2].frame_number, 20);
  Result<std::vector<FapFrame>> c = decode_fba(kGolden3, strict_settings());
  ASSERT_TRUE(c.ok()) << c.error().to_string();
  ASSERT_EQ(c->size(), 4u);
  EXPECT_EQ((*c)[2].mask[32], FapMask::kInterpolate);
  EXPECT_EQ((*c)[3].get(65), 897);
  EXPECT_NEAR((*c)[2].time_s, 61.0, 1e-9);  // time code: whole seconds
  EXPECT_NEAR((*c)[3].time_s, 61.1, 1e-9);
  Result<std::vector<FapFrame>> d = decode_fba(kGolden4, strict_settings());
  ASSERT_TRUE(d.ok()) << d.error().to_string();
  expect_round_trip(golden4_frames(), *d, 1, 25.0, "golden 4");
  EXPECT_EQ((*d)[2].get(20), 400);
  EXPECT_EQ((*d)[2].get(51), 40);
  FbaDecoderSettings raw = strict_settings();
  raw.interpolate = false;
  Result<std::vector<FapFrame>> e = decode_fba(kGolden4, raw);
  ASSERT_TRUE(e.ok()) << e.error().to_string();
  for (const FapFrame& f : *e) {
    EXPECT_EQ(f.mask[20 - 1], FapMask::kInterpolate);
    EXPECT_EQ(f.mask[51 - 1], FapMask::kInterpolate);
    EXPECT_EQ(f.mask[21 - 1], FapMask::kInterpolate);  // untransmitted in a type 2 group
    EXPECT_EQ(f.mask[31 - 1], FapMask::kAbsent);       // group 4: type 0
    EXPECT_EQ(f.get(20), 0);
  }
}

std::vector<uint8_t> adversarial_stream(bool seek_points = false) {
  std::vector<FapFrame> frames = high_level_frames();
  frames.resize(12);
  std::vector<FapFrame> more = changing_mask_frames();
  for (FapFrame& f : more) {
    f.frame_number += 20;
    frames.push_back(f);
  }
  FbaEncoderSettings s;
  s.fap_quant = 2;
  s.intra_every = 5;
  s.seek_points = seek_points;
  return encode_fba(frames, s).value();
}
struct Decoded {
  std::vector<FapFrame> frames;
  std::optional<Error> error;
  std::vector<std::string> warnings;
};

Decoded decode_all(std::span<const uint8_t> bytes, const FbaDecoderSettings& settings) {
  Decoded d;
  std::unique_ptr<InputSource> src = memory_input(bytes);
  auto dec = FbaDecoder::create(*src, settings);
  if (!dec.ok()) {
    d.error = dec.error();
    return d;
  }
  FapFrame f;
  for (;;) {
    Result<bool> more = (*dec)->decode(f);
    if (!more.ok()) {
      d.error = more.error();
      break;
    }
    if (!more.value()) break;
    d.frames.push_back(f);
  }
  d.warnings = (*dec)->warnings();
  return d;
}

// Every cut of the stream fails in strict mode, and neither mode returns a frame that
// differs from the whole stream's. Without seek points the prefix of 964 bytes ends one
// bit before the end of frame 17's FAP segment: the look-ahead's zeros past the end made
// the decoder take another last symbol whose flush bits end exactly at the cut (FAP 26
// one quant step off, no error) until segments near the end were checked against ones.
void expect_every_prefix_fails_cleanly(const std::vector<uint8_t>& full, bool some_past_end) {
  const Decoded whole = decode_all(full, strict_settings());
  ASSERT_FALSE(whole.error) << whole.error->to_string();
  FbaDecoderSettings lenient;
  int past_end = 0;
  for (size_t n = 0; n < full.size(); ++n) {
    SCOPED_TRACE("prefix of " + std::to_string(n) + " bytes");
    const std::span<const uint8_t> prefix(full.data(), n);
    const Decoded s = decode_all(prefix, strict_settings());
    ASSERT_TRUE(s.error.has_value());
    EXPECT_TRUE(s.error->kind == ErrorKind::kTruncated || s.error->kind == ErrorKind::kBadHeader)
        << s.error->to_string();
    EXPECT_GE(s.error->where.bit, 0);
    if (s.error->message.find("bits past the end of the data") != std::string::npos) ++past_end;
    ASSERT_LE(s.frames.size(), whole.frames.size());
    for (size_t k = 0; k < s.frames.size(); ++k) ASSERT_EQ(s.frames[k], whole.frames[k]);
    // Lenient: the same frames; it may end cleanly with a warning when the cut falls
    // between planes.
    const Decoded l = decode_all(prefix, lenient);
    if (!l.error) {
      EXPECT_FALSE(l.warnings.empty());
    }
    ASSERT_LE(l.frames.size(), whole.frames.size());
    for (size_t k = 0; k < l.frames.size(); ++k) ASSERT_EQ(l.frames[k], whole.frames[k]);
  }
  // Cuts just after a segment's last bits: the second decode says so.
  if (some_past_end) {
    EXPECT_GT(past_end, 0);
  }
}

TEST(FbaAdversarial, EveryPrefix) {
  expect_every_prefix_fails_cleanly(adversarial_stream(), true);
}

TEST(FbaAdversarial, EveryPrefixWithSeekPoints) {
  expect_every_prefix_fails_cleanly(adversarial_stream(true), false);
}

// The settings' logger callback hears each warning as the decoder tolerates it, the same
// text warnings() keeps, before the stream has ended.
TEST(FbaAdversarial, WarnCallbackHearsEachWarningAsItHappens) {
  std::vector<uint8_t> bytes = adversarial_stream();
  bytes.push_back(0x00);
  std::vector<std::string> heard;
  FbaDecoderSettings settings;
  settings.warn = [&](const std::string& m) { heard.push_back(m); };
  const Decoded l = decode_all(bytes, settings);
  EXPECT_FALSE(l.error.has_value());
  EXPECT_EQ(heard, l.warnings);
  ASSERT_EQ(heard.size(), 1u);
}

TEST(FbaAdversarial, ExtraByteInStrictMode) {
  std::vector<uint8_t> bytes = adversarial_stream();
  const size_t frames = decode_all(bytes, strict_settings()).frames.size();
  bytes.push_back(0x00);
  const Decoded s = decode_all(bytes, strict_settings());
  ASSERT_TRUE(s.error.has_value());
  EXPECT_EQ(s.error->kind, ErrorKind::kTrailingData);
  EXPECT_EQ(s.error->where.bit, static_cast<int64_t>(bytes.size() - 1) * 8);
  EXPECT_EQ(s.frames.size(), frames);
  const Decoded l = decode_all(bytes, {});
  EXPECT_FALSE(l.error.has_value());
  EXPECT_EQ(l.frames.size(), frames);
  ASSERT_EQ(l.warnings.size(), 1u);
  EXPECT_NE(l.warnings[0].find("after the end code"), std::string::npos) << l.warnings[0];
}

TEST(FbaAdversarial, CorruptedHeader) {
  // Not an fba_object start code.
  std::vector<uint8_t> bytes = kGolden1;
  bytes[3] = 0xB6;
  Decoded d = decode_all(bytes, {});
  ASSERT_TRUE(d.error.has_value());
  EXPECT_EQ(d.error->kind, ErrorKind::kBadHeader);
  EXPECT_EQ(d.error->where.bit, 0);
  // The marker bit of group 1's mask cleared: bit 56 (after the 32-bit start code, 19
  // header bits and the 5-bit fap_quant).
  bytes = kGolden1;
  bytes[7] &= 0x7F;
  d = decode_all(bytes, strict_settings());
  ASSERT_TRUE(d.error.has_value());
  EXPECT_EQ(d.error->kind, ErrorKind::kSyntax);
  EXPECT_EQ(d.error->where.bit, 56);
  EXPECT_NE(d.error->to_string().find("t.fba: byte 7 (bit 56): marker bit"), std::string::npos)
      << d.error->to_string();
  // The predictive-before-intra case: is_intra cleared in the first plane.
  bytes = kGolden1;
  bytes[4] &= 0x7F;
  d = decode_all(bytes, {});
  ASSERT_TRUE(d.error.has_value());
  EXPECT_EQ(d.error->kind, ErrorKind::kSyntax);
}

// A hand-written intra plane header, up to fba_object_coding_type.
std::vector<uint8_t> hand_header(uint32_t paramset, bool dct) {
  BitWriter w;
  w.put_bits(kFbaObjectStartCode, 32);
  w.put_bits(1, 1);         // is_intra
  w.put_bits(paramset, 2);  // fba_paramset_mask
  if (paramset & 1) {
    w.put_bits(0, 1);                                   // is_frame_rate
    w.put_bits(0, 1);                                   // is_time_code
    w.put_bits(0, 1);                                   // skip_frames
    w.put_bits(1, 5);                                   // fap_quant
    for (int g = 0; g < 10; ++g) w.put_bits(0b100, 3);  // marker, fap_mask_type 0
    w.put_bits(0, 1);                                   // gender
    w.put_bits(dct ? 1 : 0, 1);                         // fba_object_coding_type
  }
  for (int i = 0; i < 64; ++i) w.put_bit(i % 3 == 0);
  while (!w.byte_aligned()) w.put_bit(false);
  return w.bytes();
}

TEST(FbaAdversarial, UnsupportedCodingTypeAndBap) {
  Decoded d = decode_all(hand_header(1, true), {});
  ASSERT_TRUE(d.error.has_value());
  EXPECT_EQ(d.error->kind, ErrorKind::kUnsupported);
  EXPECT_NE(d.error->message.find("DCT"), std::string::npos);
  EXPECT_EQ(d.error->where.bit, 32 + 3 + 3 + 5 + 30 + 1);
  for (uint32_t mask : {2u, 3u}) {
    d = decode_all(hand_header(mask, false), {});
    ASSERT_TRUE(d.error.has_value());
    EXPECT_EQ(d.error->kind, ErrorKind::kUnsupported);
    EXPECT_NE(d.error->message.find("BAP"), std::string::npos);
    EXPECT_EQ(d.error->where.bit, 33);
  }
}

class ChunkedInput final : public InputSource {
 public:
  explicit ChunkedInput(std::span<const uint8_t> b) : b_(b) {}
  Result<size_t> read(std::span<uint8_t> out) override {
    const size_t n = std::min({out.size(), b_.size() - pos_, size_t{7}});
    std::copy_n(b_.begin() + static_cast<std::ptrdiff_t>(pos_), n, out.begin());
    pos_ += n;
    return n;
  }
  size_t pos_ = 0;

 private:
  std::span<const uint8_t> b_;
};

TEST(FbaDecoder, StreamsLongInputInChunksAndFlushResyncs) {
  // About 400 KB of stream: more than the decoder's 64 KiB window.
  FbaEncoderSettings s;
  s.fap_quant = 0;
  s.intra_every = 50;
  s.seek_points = true;  // flush() resumes at a plane start code
  const std::vector<FapFrame> in = random_walk_frames(6000, 9, 0);
  const std::vector<uint8_t> bytes = encode_fba(in, s).value();
  ASSERT_GT(bytes.size(), 200000u);
  ChunkedInput src(bytes);
  auto dec = FbaDecoder::create(src, strict_settings());
  ASSERT_TRUE(dec.ok()) << dec.error().to_string();
  FapFrame f;
  for (int n = 0; n < 1234; ++n) {
    Result<bool> got = (*dec)->decode(f);
    ASSERT_TRUE(got.ok() && *got) << n;
    ASSERT_EQ(f.value, in[static_cast<size_t>(n)].value) << n;
  }
  // flush(): drops state and buffered input (the window read ahead of frame 1234), then
  // resumes at the next intra plane; from there every value is exact again.
  (*dec)->flush();
  Result<bool> got = (*dec)->decode(f);
  ASSERT_TRUE(got.ok() && *got) << (got.ok() ? "" : got.error().to_string());
  size_t m = 1234;
  while (m < in.size() && in[m].value != f.value) ++m;
  ASSERT_LT(m, in.size()) << "resumed frame not found";
  for (++m; m < in.size(); ++m) {
    got = (*dec)->decode(f);
    ASSERT_TRUE(got.ok() && *got) << m;
    ASSERT_EQ(f.value, in[m].value) << m;
  }
  got = (*dec)->decode(f);
  ASSERT_TRUE(got.ok());
  EXPECT_FALSE(*got);
}

// Every sample file: round trip at fap_quant 1, 2, 4, 8, 31 (and 0 where every value is
// codable unquantised), with and without interpolated pairs, and the bitstream at
// fap_quant 1 (default settings) is smaller than xz -9 of the text.
std::vector<std::filesystem::path> sample_files() {
  std::vector<std::filesystem::path> files;
  const std::filesystem::path dir = std::filesystem::path(M4FACE_SHARED_DIR) / "samples";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.path().extension() == ".fap") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<FapFrame> read_frames(const std::string& path, StreamInfo& info) {
  auto stream = open_fap_stream(path);
  EXPECT_TRUE(stream.ok()) << (stream.ok() ? "" : stream.error().to_string());
  if (!stream.ok()) return {};
  info = (*stream)->info();
  std::vector<FapFrame> frames;
  FapFrame f;
  for (;;) {
    Result<bool> more = (*stream)->next(f);
    EXPECT_TRUE(more.ok()) << (more.ok() ? "" : more.error().to_string());
    if (!more.ok() || !more.value()) break;
    frames.push_back(f);
  }
  return frames;
}

TEST(FbaSamples, RoundTripEverySample) {
  const auto files = sample_files();
  if (files.empty()) GTEST_SKIP() << "no ../shared/samples";
  for (const auto& path : files) {
    StreamInfo info;
    const std::vector<FapFrame> in = read_frames(path.string(), info);
    ASSERT_FALSE(in.empty()) << path;
    for (int fq : {0, 1, 2, 4, 8, 31}) {
      for (bool pairs : {true, false}) {
        FbaEncoderSettings s;
        s.fap_quant = fq;
        s.fps = info.fps;
        s.interpolate_pairs = pairs;
        Result<std::vector<uint8_t>> bytes = encode_fba(in, s);
        if (fq == 0 && !bytes.ok()) {
          // Unquantised values above 1860 cannot be coded (5-bit min/max, spec §6.3).
          EXPECT_EQ(bytes.error().kind, ErrorKind::kOutOfRange) << bytes.error().to_string();
          bool big = false;
          for (const FapFrame& f : in)
            for (int fap = 3; fap <= 68; ++fap)
              big = big || (f.has(fap) && std::abs(f.get(fap)) > 1860);
          EXPECT_TRUE(big) << path;
          continue;
        }
        ASSERT_TRUE(bytes.ok()) << path << " fq " << fq << ": " << bytes.error().to_string();
        Result<std::vector<FapFrame>> out = decode_fba(*bytes, strict_settings());
        ASSERT_TRUE(out.ok()) << out.error().to_string();
        expect_round_trip(in, *out, fq, info.fps,
                          path.filename().string() + " fq " + std::to_string(fq) +
                              (pairs ? "" : ", no interpolated pairs"),
                          !pairs);
      }
    }
  }
}

TEST(FbaSamples, OpenFapStreamReadsFba) {
  const auto files = sample_files();
  if (files.empty()) GTEST_SKIP() << "no ../shared/samples";
  StreamInfo info;
  const std::vector<FapFrame> in = read_frames(files[0].string(), info);
  FbaEncoderSettings s;
  s.fps = info.fps;
  const std::vector<uint8_t> bytes = encode_fba(in, s).value();
  const std::filesystem::path tmp =
      std::filesystem::path(M4FACE_BINARY_DIR) / "test_fba_open_fap_stream.fba";
  {
    std::ofstream o(tmp, std::ios::binary);
    o.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  }
  StreamInfo fba_info;
  const std::vector<FapFrame> out = read_frames(tmp.string(), fba_info);
  EXPECT_EQ(fba_info.format, "fba");
  EXPECT_EQ(fba_info.byte_size, static_cast<int64_t>(bytes.size()));
  EXPECT_DOUBLE_EQ(fba_info.fps, info.fps);
  expect_round_trip(in, out, 1, info.fps, "open_fap_stream");
  std::filesystem::remove(tmp);
}

int64_t command_output_size(const std::string& cmd) {
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  int64_t n = 0;
  char buf[4096];
  size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, p)) > 0) n += static_cast<int64_t>(got);
  return pclose(p) == 0 ? n : -1;
}

TEST(FbaSamples, SmallerThanXzOfTheText) {
  const auto files = sample_files();
  if (files.empty()) GTEST_SKIP() << "no ../shared/samples";
  if (command_output_size("xz -9 -c /dev/null") < 0) GTEST_SKIP() << "no xz";
  for (const auto& path : files) {
    StreamInfo info;
    const std::vector<FapFrame> in = read_frames(path.string(), info);
    FbaEncoderSettings s;
    s.fap_quant = 1;
    s.fps = info.fps;
    const size_t fba = encode_fba(in, s)->size();
    const int64_t xz = command_output_size("xz -9 -c '" + path.string() + "'");
    ASSERT_GT(xz, 0);
    EXPECT_LT(static_cast<int64_t>(fba), xz) << path;
    // Interpolated pairs never cost bits.
    s.interpolate_pairs = false;
    EXPECT_LE(fba, encode_fba(in, s)->size()) << path;
  }
}

}  // namespace
}  // namespace m4face::codec
