// Stream and bitstream checks (conformance/stream.h): each check fails for the right
// reason on a stream broken on purpose, passes on clean ones, and says where; the frame
// hashes; every shared sample, as .fap and encoded to .fba.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "m4face/codec/fap_text.h"
#include "m4face/codec/fba.h"
#include "m4face/codec/stream.h"
#include "m4face/conformance/hash.h"
#include "m4face/conformance/report.h"
#include "m4face/conformance/stream.h"

namespace m4face::conformance {
namespace {

using codec::FapFrame;
using codec::FapMask;

std::span<const uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

std::string mask_line(std::initializer_list<int> faps) {
  std::string s;
  for (int f = 1; f <= 68; ++f) {
    bool on = std::find(faps.begin(), faps.end(), f) != faps.end();
    s += on ? '1' : '0';
    s += f < 68 ? ' ' : '\n';
  }
  return s;
}

// Three clean frames at 25 fps: FAPs 3, 19, 20 and 48.
std::string clean_fap() {
  std::string s = "2.1 clean 25 3\n";
  for (int n = 0; n < 3; ++n)
    s += mask_line({3, 19, 20, 48}) + std::to_string(n) + " " + std::to_string(100 * n) + " " +
         std::to_string(-50 * n) + " " + std::to_string(-50 * n) + " " + std::to_string(700 * n) +
         "\n";
  return s;
}

struct Checked {
  Report report;
  StreamFacts facts;
};

Checked check(const std::string& text, const StreamCheckSettings& s = {},
              std::string name = "t.fap") {
  Checked r;
  r.facts = check_stream(bytes_of(text), name, s, r.report);
  return r;
}

Checked check_bytes(const std::vector<uint8_t>& b, const StreamCheckSettings& s = {},
                    std::string name = "t.fba") {
  Checked r;
  r.facts = check_stream(b, name, s, r.report);
  return r;
}

std::vector<const Check*> failures(const Report& r, const std::string& id = "") {
  std::vector<const Check*> out;
  for (const Check& c : r.checks)
    if (c.applicable && !c.pass && (id.empty() || c.id == id)) out.push_back(&c);
  return out;
}

std::string describe(const Report& r) {
  std::string s;
  for (const Check* c : failures(r))
    s += c->id + " " + c->location + " " + c->item + ": " + c->message + "\n";
  return s;
}

bool has_check(const Report& r, const std::string& id) {
  return std::any_of(r.checks.begin(), r.checks.end(), [&](const Check& c) { return c.id == id; });
}

TEST(FrameHash, KnownVectors) {
  const std::string digits = "123456789";
  EXPECT_EQ(crc32(bytes_of(digits)), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
  Md5 empty;
  EXPECT_EQ(empty.hex(), "d41d8cd98f00b204e9800998ecf8427e");
  Md5 abc;
  abc.update(bytes_of("a"));
  abc.update(bytes_of("bc"));
  EXPECT_EQ(abc.hex(), "900150983cd24fb0d6963f7d28e17f72");
  EXPECT_TRUE(is_md5_hex("900150983CD24FB0D6963F7D28E17F72"));
  EXPECT_FALSE(is_md5_hex("900150983cd24fb0d6963f7d28e17f7"));
  EXPECT_FALSE(is_md5_hex("900150983cd24fb0d6963f7d28e17f7g"));
}

TEST(FrameHash, RecordLayout) {
  FapFrame f;
  f.frame_number = 0x0102030405LL;
  f.set(3, -2);
  f.set(68, 0x01020304);
  f.mask[20 - 1] = FapMask::kInterpolate;
  f.mask[0] = FapMask::kPresent;
  f.viseme = {14, 2, 63, true};
  f.expression.select1 = 5;  // FAP 2 absent: written as 0
  const FrameRecord r = frame_record(f);
  EXPECT_EQ(r[0], 0x05);
  EXPECT_EQ(r[4], 0x01);
  EXPECT_EQ(r[7], 0x00);
  EXPECT_EQ(r[8 + 0], 1);   // FAP 1 present
  EXPECT_EQ(r[8 + 1], 0);   // FAP 2 absent
  EXPECT_EQ(r[8 + 2], 1);   // FAP 3
  EXPECT_EQ(r[8 + 19], 2);  // FAP 20 interpolate
  EXPECT_EQ(r[76], 14);
  EXPECT_EQ(r[84], 63);
  EXPECT_EQ(r[88], 1);
  EXPECT_EQ(r[89], 0);      // expression select1 of an absent FAP 2
  EXPECT_EQ(r[107], 0xFE);  // FAP 3 = -2
  EXPECT_EQ(r[110], 0xFF);
  EXPECT_EQ(r[107 + 65 * 4], 0x04);  // FAP 68
  EXPECT_EQ(r[107 + 65 * 4 + 3], 0x01);
  // Absent FAPs' stale values do not change the record.
  FapFrame g = f;
  g.value[40] = 77;
  EXPECT_EQ(frame_record(g), r);
  g.set(41, 77);
  EXPECT_NE(frame_record(g), r);
}

TEST(StreamCheck, CleanTextPasses) {
  Checked r = check(clean_fap());
  EXPECT_TRUE(r.report.ok()) << describe(r.report);
  EXPECT_EQ(r.report.kind, "stream");
  EXPECT_EQ(r.facts.format, "fap");
  EXPECT_EQ(r.facts.frames, 3);
  EXPECT_TRUE(r.facts.read_to_end);
  EXPECT_EQ(r.facts.md5.size(), 32u);
  for (const char* id :
       {"syntax.deviation", "decode.complete", "mask.values", "fap.range", "fap.unidirectional",
        "high_level.range", "frames.increasing", "frames.declared", "frame_rate.sane"})
    EXPECT_TRUE(has_check(r.report, id)) << id;
  // Text streams have no stability or portability checks.
  EXPECT_FALSE(has_check(r.report, "stability.reencode"));
  EXPECT_FALSE(has_check(r.report, "portability.start_codes"));
}

TEST(StreamCheck, ValueOutOfRangeFailsWithLineAndColumn) {
  // open_jaw: 1080 x QP 4 = 4320 is the limit; 4321 on line 5 (frame 1), FAP 3's column.
  std::string s =
      "2.1 t 25 2\n" + mask_line({3, 14}) + "0 4320 10\n" + mask_line({3, 14}) + "1 4321 10\n";
  Checked r = check(s);
  const auto f = failures(r.report, "fap.range");
  ASSERT_EQ(f.size(), 1u) << describe(r.report);
  EXPECT_EQ(f[0]->fap, 3);
  EXPECT_EQ(f[0]->location, "t.fap:5:3");
  EXPECT_EQ(f[0]->expected, 4320);
  EXPECT_EQ(f[0]->measured, 4321);
  EXPECT_EQ(f[0]->unit, "MNS");  // as the face checks' "mm": no leading blank in the JSON
  EXPECT_NE(f[0]->message.find("frame 1 value 4321"), std::string::npos) << f[0]->message;
  EXPECT_EQ(failures(r.report).size(), 1u) << describe(r.report);
  // Head yaw uses its QP: 1860 x 170 = 316200 passes.
  Checked ok = check("2.1 t 25 1\n" + mask_line({49}) + "0 -316200\n");
  EXPECT_TRUE(ok.report.ok()) << describe(ok.report);
}

TEST(StreamCheck, NegativeUnidirectionalFapFails) {
  Checked r = check("2.1 t 25 1\n" + mask_line({3, 41}) + "0 -5 7\n");
  const auto f = failures(r.report, "fap.unidirectional");
  ASSERT_EQ(f.size(), 1u) << describe(r.report);
  EXPECT_EQ(f[0]->fap, 3);
  EXPECT_EQ(f[0]->location, "t.fap:3:3");
  EXPECT_TRUE(failures(r.report, "fap.range").empty());
}

TEST(StreamCheck, EveryToleratedDeviationIsAFindingWithItsPlace) {
  // CRLF on every line, a tab on line 3, a float value on line 5.
  std::string s =
      "2.1 t 25 2\r\n" + mask_line({3, 19}) + "0\t10 20\r\n" + mask_line({3, 19}) + "1 10.5 20\r\n";
  for (size_t p = 0; (p = s.find('\n', p)) != std::string::npos; p += 2)
    if (p == 0 || s[p - 1] != '\r') s.insert(p, "\r");
  Checked r = check(s);
  std::vector<std::string> crlf, other;
  for (const Check* c : failures(r.report, "syntax.deviation"))
    (c->item == "crlf" ? crlf : other).push_back(c->item + "@" + c->location);
  EXPECT_EQ(crlf.size(), 5u) << describe(r.report);  // one per line, not once per kind
  ASSERT_EQ(other.size(), 2u) << describe(r.report);
  EXPECT_EQ(other[0], "tab@t.fap:3:2");
  EXPECT_EQ(other[1], "float-value@t.fap:5:3");
  EXPECT_TRUE(r.facts.read_to_end);
}

TEST(StreamCheck, FrameNumbersThatDoNotIncreaseFail) {
  std::string s = "2.1 t 25 2\n" + mask_line({3}) + "4 10\n" + mask_line({3}) + "4 20\n";
  Checked r = check(s);
  const auto f = failures(r.report, "frames.increasing");
  ASSERT_EQ(f.size(), 1u) << describe(r.report);
  EXPECT_EQ(f[0]->location, "t.fap:5:1");
  EXPECT_EQ(failures(r.report, "decode.complete").size(), 1u);
  EXPECT_TRUE(r.facts.md5.empty());
}

TEST(StreamCheck, HighLevelFieldsOutOfRangeFail) {
  std::string s = "2.1 t 25 1\n" + mask_line({1}) + "0 15 0 63 0\n";
  Checked r = check(s);
  const auto f = failures(r.report, "high_level.range");
  ASSERT_EQ(f.size(), 1u) << describe(r.report);
  EXPECT_EQ(f[0]->location, "t.fap:3:3");
  // In range: every field gets its check.
  Checked ok = check("2.1 t 25 1\n" + mask_line({1, 2}) + "0 14 0 63 1 6 63 0 0 1 0\n");
  EXPECT_TRUE(ok.report.ok()) << describe(ok.report);
  int fields = 0;
  for (const Check& c : ok.report.checks) fields += c.id == "high_level.range" && c.applicable;
  EXPECT_EQ(fields, 7);
}

TEST(StreamCheck, DeclaredFrameCountAndFrameRate) {
  Checked r = check("2.1 t 500 3\n" + mask_line({3}) + "0 10\n");
  const auto count = failures(r.report, "frames.declared");
  ASSERT_EQ(count.size(), 1u) << describe(r.report);
  EXPECT_EQ(count[0]->expected, 3);
  EXPECT_EQ(count[0]->measured, 1);
  EXPECT_EQ(count[0]->location, "t.fap:1:11");
  const auto rate = failures(r.report, "frame_rate.sane");
  ASSERT_EQ(rate.size(), 1u);
  EXPECT_EQ(rate[0]->measured, 500);
  // The frame-count deviation is "frame numbering"'s, not also a syntax finding.
  EXPECT_TRUE(failures(r.report, "syntax.deviation").empty()) << describe(r.report);
}

TEST(StreamCheck, MaskAndValueCountMismatchFailsInMasks) {
  Checked r = check("2.1 t 25 1\n" + mask_line({3, 4}) + "0 10\n");
  const auto f = failures(r.report, "mask.values");
  ASSERT_EQ(f.size(), 1u) << describe(r.report);
  EXPECT_EQ(f[0]->location.rfind("t.fap:3:", 0), 0u) << f[0]->location;
}

TEST(StreamCheck, GarbageFailsCleanly) {
  Checked r = check("hello world\n");
  EXPECT_FALSE(r.report.ok());
  EXPECT_EQ(failures(r.report, "decode.complete").size(), 1u) << describe(r.report);
  Checked e = check("");
  EXPECT_FALSE(e.report.ok());
}

// ---- FBA ----

std::vector<FapFrame> frames_of(const std::string& text) {
  auto s = codec::open_fap_text_memory(text, "x.fap");
  EXPECT_TRUE(s.ok());
  std::vector<FapFrame> out;
  FapFrame f;
  while (s.ok() && (*s)->next(f).value()) out.push_back(f);
  return out;
}

// 30 frames, symmetric eyelids and outer lips equal to the inner ones, so both kinds of
// interpolated pairs are available to the encoder.
std::vector<FapFrame> symmetric_frames() {
  std::vector<FapFrame> v;
  for (int n = 0; n < 30; ++n) {
    FapFrame f;
    f.frame_number = n;
    f.time_s = n / 25.0;
    f.set(3, 40 * (n % 7));
    f.set(4, 10 * (n % 5) - 20);
    f.set(51, 10 * (n % 5) - 20);
    f.set(19, 30 * (n % 4));
    f.set(20, 30 * (n % 4));
    f.set(48, 500 * (n % 3));
    v.push_back(f);
  }
  return v;
}

std::vector<uint8_t> encode(const std::vector<FapFrame>& in, codec::FbaEncoderSettings s = {}) {
  Result<std::vector<uint8_t>> b = codec::encode_fba(in, s);
  EXPECT_TRUE(b.ok()) << (b.ok() ? "" : b.error().to_string());
  return b.ok() ? *b : std::vector<uint8_t>{};
}

TEST(BitstreamCheck, DefaultEncodedStreamPassesEverything) {
  codec::FbaEncoderSettings s;
  s.intra_every = 8;
  s.fap_quant = 2;
  Checked r = check_bytes(encode(symmetric_frames(), s));
  EXPECT_TRUE(r.report.ok()) << describe(r.report);
  EXPECT_EQ(r.report.kind, "bitstream");
  EXPECT_EQ(r.facts.frames, 30);
  for (const char* id : {"stability.reencode", "portability.start_codes", "portability.inner_outer",
                         "portability.absent_pairs", "mask.group_type", "decode.complete"})
    EXPECT_TRUE(has_check(r.report, id)) << id;
  for (const Check& c : r.report.checks)
    if (c.id == "stability.reencode") {
      EXPECT_EQ(c.measured, 0);
    }
}

// A failure's figures say only what is true: a bound without an expected value (as
// fap.continuity's) is "at most", never "expected -".
TEST(Summary, FiguresOfAFailureWithAndWithoutAnExpectedValue) {
  Report r;
  r.subject = "face";
  r.kind = "face";
  Check bound;
  bound.id = "fap.continuity";
  bound.group = "continuity";
  bound.item = "FAP 3 open_jaw";
  bound.measured = 4.5;
  bound.tolerance = 3;
  bound.unit = "x mean step";
  bound.pass = false;
  Check value = bound;
  value.id = "fap.motion";
  value.expected = 2;
  value.measured = 1;
  value.tolerance = 0.04;
  value.unit = "mm";
  Check bare = bound;
  bare.id = "frames.count";
  bare.tolerance = kNone;
  bare.unit = "";
  Check none = bare;
  none.id = "decode.complete";
  none.measured = kNone;
  r.checks = {bound, value, bare, none};
  std::ostringstream out;
  print_summary(r, out, 0);
  const std::string s = out.str();
  EXPECT_EQ(s.find("expected -"), std::string::npos) << s;
  EXPECT_NE(s.find("FAIL fap.continuity: FAP 3 open_jaw (at most 3x mean step, measured "
                   "4.5x mean step)\n"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("FAIL fap.motion: FAP 3 open_jaw (expected 2 mm +- 0.04 mm, measured 1 mm)\n"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("FAIL frames.count: FAP 3 open_jaw (measured 4.5)\n"), std::string::npos) << s;
  EXPECT_NE(s.find("FAIL decode.complete: FAP 3 open_jaw\n"), std::string::npos) << s;
}

// A bounded list shows every failing check id: 200 syntax findings (a blank at the end of
// every line) used to push the stream's 3 range failures out of the summary.
TEST(Summary, ABoundShowsEveryFailingCheckId) {
  Report r;
  r.subject = "s.fap";
  r.kind = "stream";
  Check syntax;
  syntax.id = "syntax.deviation";
  syntax.group = "syntax";
  syntax.pass = false;
  for (int k = 0; k < 200; ++k) {
    syntax.item = "line " + std::to_string(k + 2);
    r.checks.push_back(syntax);
  }
  Check range = syntax;
  range.id = "fap.range";
  range.group = "FAP ranges";
  for (int f : {3, 41, 42}) {
    range.item = "FAP " + std::to_string(f);
    r.checks.push_back(range);
  }
  Check ok = range;
  ok.id = "masks.consistent";
  ok.pass = true;
  r.checks.push_back(ok);
  std::ostringstream out;
  print_summary(r, out, 50);
  const std::string s = out.str();
  for (const char* item : {"FAP 3\n", "FAP 41\n", "FAP 42\n"})
    EXPECT_NE(s.find(std::string("FAIL fap.range: ") + item), std::string::npos) << s;
  size_t lines = 0;
  for (size_t at = s.find("\nFAIL "); at != std::string::npos; at = s.find("\nFAIL ", at + 1))
    ++lines;
  EXPECT_EQ(lines, 50u) << s;
  EXPECT_NE(s.find("FAIL syntax.deviation: line 48\n"), std::string::npos) << s;  // 47 of them
  EXPECT_EQ(s.find("FAIL syntax.deviation: line 49\n"), std::string::npos) << s;
  EXPECT_NE(s.find("  ... and 153 more failures (syntax.deviation 153; --json lists them all)\n"),
            std::string::npos)
      << s;
  std::ostringstream all;
  print_summary(r, all, 0);
  EXPECT_EQ(all.str().find("more failures"), std::string::npos);
  EXPECT_NE(all.str().find("FAIL syntax.deviation: line 201\n"), std::string::npos);
}

TEST(BitstreamCheck, OptInFlagsAreReportedAsPortabilityFindings) {
  codec::FbaEncoderSettings s;
  s.intra_every = 8;
  s.seek_points = true;
  s.interpolate_inner_outer = true;
  Checked r = check_bytes(encode(symmetric_frames(), s));
  const auto sc = failures(r.report, "portability.start_codes");
  ASSERT_EQ(sc.size(), 1u) << describe(r.report);
  EXPECT_EQ(sc[0]->measured, 3);  // intra planes 2, 3 and 4 of 30 frames
  EXPECT_NE(sc[0]->location.find("t.fba: byte "), std::string::npos) << sc[0]->location;
  const auto lips = failures(r.report, "portability.inner_outer");
  ASSERT_EQ(lips.size(), 1u) << describe(r.report);
  EXPECT_EQ(lips[0]->fap, 51);
  // Nothing else fails: the stream is valid, and stable at its own settings.
  EXPECT_EQ(failures(r.report).size(), 2u) << describe(r.report);
}

TEST(BitstreamCheck, AnAbsentPairReferenceDecodersFillIsReported) {
  std::vector<FapFrame> in = symmetric_frames();
  for (FapFrame& f : in) f.mask[20 - 1] = FapMask::kAbsent;  // FAP 19 alone
  Checked r = check_bytes(encode(in));
  const auto f = failures(r.report, "portability.absent_pairs");
  ASSERT_EQ(f.size(), 1u) << describe(r.report);
  EXPECT_EQ(f[0]->fap, 20);
}

TEST(BitstreamCheck, CorruptedMarkerBitFailsWithByteAndBitOffset) {
  std::vector<FapFrame> one(1);
  one[0].set(3, 100);
  one[0].set(48, -340);
  std::vector<uint8_t> b = encode(one);
  // The first group mask's marker bit: after the 32-bit start code, 19 header bits (intra,
  // paramset, frame rate, time code, skip) and the 5-bit fap_quant: bit 56, byte 7's MSB.
  ASSERT_EQ(b[7] & 0x80, 0x80);
  b[7] &= 0x7F;
  Checked r = check_bytes(b);
  const auto f = failures(r.report, "syntax.deviation");
  ASSERT_EQ(f.size(), 1u) << describe(r.report);
  EXPECT_EQ(f[0]->item, "marker-bit");
  EXPECT_EQ(f[0]->location, "t.fba: byte 7 (bit 56)");
  // The fba_paramset_mask's BAP bit: bit 33. Decoding stops there.
  b = encode(one);
  b[4] |= 0x40;
  Checked bap = check_bytes(b);
  const auto d = failures(bap.report, "decode.complete");
  ASSERT_EQ(d.size(), 1u) << describe(bap.report);
  EXPECT_EQ(d[0]->location, "t.fba: byte 4 (bit 33)");
  EXPECT_TRUE(bap.facts.md5.empty());
}

TEST(BitstreamCheck, TruncatedStreamFailsDecoding) {
  std::vector<uint8_t> b = encode(symmetric_frames());
  const std::vector<uint8_t> full = b;
  // Every cut fails: inside a plane decoding stops (with where), between planes the end
  // code is missing (a syntax deviation the lenient decoder tolerates).
  int stopped = 0;
  for (size_t n = 5; n < full.size(); ++n) {
    b.assign(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
    Checked r = check_bytes(b);
    EXPECT_FALSE(r.report.ok()) << n;
    if (!failures(r.report, "decode.complete").empty()) {
      ++stopped;
      EXPECT_FALSE(r.facts.read_to_end);
      EXPECT_NE(failures(r.report, "decode.complete")[0]->location.find("t.fba: byte "),
                std::string::npos);
    } else {
      EXPECT_EQ(failures(r.report, "syntax.deviation").at(0)->item, "missing-end-code") << n;
    }
  }
  EXPECT_GT(stopped, static_cast<int>(full.size() / 2));
}

TEST(BitstreamCheck, EveryCorruptionIsCheckedSafely) {
  // Each single-byte change: the check runs to its end, and whatever it reports as failed
  // with a location names a byte inside the stream.
  const std::vector<uint8_t> good = encode(symmetric_frames());
  const std::string md5 = check_bytes(good).facts.md5;
  int noticed = 0;
  for (size_t i = 0; i < good.size(); ++i) {
    std::vector<uint8_t> b = good;
    b[i] ^= static_cast<uint8_t>(0x5A);
    StreamCheckSettings s;
    s.verify_md5 = md5;
    Checked r = check_bytes(b, s);
    noticed += !r.report.ok();
    for (const Check* c : failures(r.report)) {
      const size_t at = c->location.find("byte ");
      if (at == std::string::npos) continue;
      EXPECT_LE(std::stoul(c->location.substr(at + 5)), good.size()) << i << " " << c->location;
    }
  }
  // Bits after an arithmetic coder's flush can be don't-care; nearly every change shows.
  EXPECT_GE(noticed, static_cast<int>(good.size() * 9 / 10)) << noticed << " of " << good.size();
}

TEST(BitstreamCheck, VerifyPassesOnTheRightHashAndFailsOnAWrongOne) {
  const std::vector<uint8_t> b = encode(symmetric_frames());
  const std::string md5 = check_bytes(b).facts.md5;
  ASSERT_EQ(md5.size(), 32u);
  StreamCheckSettings s;
  s.verify_md5 = md5;
  std::transform(s.verify_md5.begin(), s.verify_md5.end(), s.verify_md5.begin(), ::toupper);
  Checked right = check_bytes(b, s);
  EXPECT_TRUE(right.report.ok()) << describe(right.report);
  EXPECT_TRUE(has_check(right.report, "hash.verify"));
  s.verify_md5 = std::string(32, '0');
  Checked wrong = check_bytes(b, s);
  const auto f = failures(wrong.report, "hash.verify");
  ASSERT_EQ(f.size(), 1u);
  EXPECT_NE(f[0]->message.find(md5), std::string::npos);
  EXPECT_EQ(failures(wrong.report).size(), 1u);
}

TEST(BitstreamCheck, LosslessFbaHashesLikeItsFap) {
  // fap_quant 0, every FAP coded: the decoded frames are the read frames, so the MD5 and
  // the per-frame CRCs agree between the .fap and the .fba.
  const std::string text = clean_fap();
  codec::FbaEncoderSettings s;
  s.fap_quant = 0;
  s.interpolate_pairs = false;
  StreamCheckSettings cs;
  cs.frame_crcs = true;
  Checked a = check(text, cs);
  Checked b = check_bytes(encode(frames_of(text), s), cs);
  EXPECT_EQ(a.facts.md5, b.facts.md5);
  ASSERT_EQ(a.facts.frame_crcs.size(), 3u);
  ASSERT_EQ(b.facts.frame_crcs.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(a.facts.frame_crcs[k].crc32, b.facts.frame_crcs[k].crc32) << k;
    EXPECT_EQ(a.facts.frame_crcs[k].frame_number, static_cast<int64_t>(k));
  }
  // And a change of one value changes that frame's CRC only.
  std::string other = text;
  other.replace(other.rfind("200 "), 4, "201 ");
  Checked c = check(other, cs);
  EXPECT_NE(c.facts.md5, a.facts.md5);
  EXPECT_EQ(c.facts.frame_crcs[0].crc32, a.facts.frame_crcs[0].crc32);
  EXPECT_NE(c.facts.frame_crcs[2].crc32, a.facts.frame_crcs[2].crc32);
}

TEST(BitstreamCheck, JsonCarriesTheHashes) {
  StreamCheckSettings cs;
  cs.frame_crcs = true;
  Checked r = check(clean_fap(), cs);
  const std::string j = to_json(r.report);
  EXPECT_NE(j.find("\"md5\": \"" + r.facts.md5 + "\""), std::string::npos) << j.substr(0, 400);
  EXPECT_NE(j.find("\"framecrc\": ["), std::string::npos);
  EXPECT_NE(j.find("\"format\": \"fap\""), std::string::npos);
}

// ---- the shared samples ----

std::vector<std::filesystem::path> samples() {
  std::vector<std::filesystem::path> files;
  const std::filesystem::path dir = std::filesystem::path(M4FACE_SHARED_DIR) / "samples";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.path().extension() == ".fap") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::string sample_name(const std::filesystem::path& p) {
  return p.parent_path().filename().string() + "/" + p.filename().string();
}

// What the samples are known to hold (see ../shared/samples/README.md; found by these
// checks): every line of every sample but vreng/jag.fap ends in a blank (a strict-syntax
// deviation); jag.fap has CRLF and tabs, values of FAPs 14 and 18 beyond their range and
// negative thrust_jaw/open_jaw; most xface files send negative open_jaw / lift_cheek. The
// vreng files but jag.fap pass everything else.
bool known_clean(const std::string& name) {
  return name.rfind("vreng/", 0) == 0 && name != "vreng/jag.fap";
}

std::vector<std::string> deviation_kinds(const Report& r) {
  std::vector<std::string> kinds;
  for (const Check* c : failures(r, "syntax.deviation"))
    if (std::find(kinds.begin(), kinds.end(), c->item) == kinds.end()) kinds.push_back(c->item);
  std::sort(kinds.begin(), kinds.end());
  return kinds;
}

TEST(SampleCheck, EverySampleAsText) {
  const auto files = samples();
  if (files.empty()) GTEST_SKIP() << "no ../shared/samples";
  for (const auto& path : files) {
    const std::string name = sample_name(path);
    Checked r = check(slurp(path), {}, name);
    // Every sample reads to its end, with frames numbered upwards and sane frame rates.
    for (const char* id : {"decode.complete", "frames.increasing", "frame_rate.sane",
                           "high_level.range", "mask.values", "frames.declared"})
      EXPECT_TRUE(failures(r.report, id).empty()) << name << ": " << describe(r.report);
    if (known_clean(name)) {
      EXPECT_EQ(failures(r.report).size(), failures(r.report, "syntax.deviation").size())
          << name << ": " << describe(r.report);
    }
    if (name != "vreng/jag.fap") {
      EXPECT_EQ(deviation_kinds(r.report), std::vector<std::string>{"trailing-blank"}) << name;
    }
    if (name == "vreng/jag.fap") {
      EXPECT_EQ(deviation_kinds(r.report),
                (std::vector<std::string>{"crlf", "tab", "trailing-blank"}));
      std::vector<int> out;
      for (const Check* c : failures(r.report, "fap.range")) out.push_back(c->fap);
      EXPECT_EQ(out, (std::vector<int>{14, 18})) << describe(r.report);
    }
    if (name.rfind("xface/", 0) == 0) {
      // Every value within the magnitude range.
      EXPECT_TRUE(failures(r.report, "fap.range").empty()) << name << describe(r.report);
    }
  }
}

TEST(SampleCheck, EverySampleEncodedToFba) {
  const auto files = samples();
  if (files.empty()) GTEST_SKIP() << "no ../shared/samples";
  for (const auto& path : files) {
    const std::string name = sample_name(path);
    const std::string text = slurp(path);
    auto stream = codec::open_fap_text_memory(text, name);
    ASSERT_TRUE(stream.ok());
    codec::FbaEncoderSettings s;
    s.fps = (*stream)->info().fps;
    const std::vector<uint8_t> b = encode(frames_of(text), s);
    Checked r = check_bytes(b, {}, name + ".fba");
    // What m4face writes by default is valid, decodes to the end, is stable and portable.
    for (const char* id :
         {"syntax.deviation", "decode.complete", "mask.group_type", "stability.reencode",
          "portability.start_codes", "portability.inner_outer", "portability.absent_pairs",
          "frames.increasing", "frame_rate.sane"})
      EXPECT_TRUE(failures(r.report, id).empty()) << name << ": " << describe(r.report);
    if (known_clean(name)) {
      EXPECT_TRUE(r.report.ok()) << name << ": " << describe(r.report);
    }
    // The seek-point and inner/outer variants are reported where they apply.
    s.seek_points = true;
    s.intra_every = 10;
    Checked seek = check_bytes(encode(frames_of(text), s), {}, name + ".fba");
    EXPECT_EQ(failures(seek.report, "portability.start_codes").size(), 1u) << name;
  }
}

}  // namespace
}  // namespace m4face::conformance
