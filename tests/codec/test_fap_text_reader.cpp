// The .fap text reader: one test per rule of m4face/codec/fap_text.h, in both modes.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include "fap_test_util.h"

namespace m4face::codec::test {
namespace {

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
    s.replace(p, from.size(), to);
  return s;
}

// The canonical file's frames, checked field by field.
void expect_canonical_frames(const std::vector<FapFrame>& f) {
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0].frame_number, 0);
  EXPECT_EQ(f[0].time_s, 0.0);
  EXPECT_TRUE(f[0].has(1));
  EXPECT_EQ(f[0].viseme, (Viseme{3, 7, 40, true}));
  EXPECT_TRUE(f[0].has(2));
  EXPECT_EQ(f[0].expression, (Expression{2, 50, 4, 10, false, true}));
  EXPECT_TRUE(f[0].has(3));
  EXPECT_EQ(f[0].get(3), 120);
  EXPECT_TRUE(f[0].has(48));
  EXPECT_EQ(f[0].get(48), -300);
  EXPECT_FALSE(f[0].has(4));
  EXPECT_EQ(f[0].mask[3], FapMask::kAbsent);

  EXPECT_EQ(f[1].frame_number, 1);
  EXPECT_DOUBLE_EQ(f[1].time_s, 1.0 / 25);
  EXPECT_FALSE(f[1].has(1));
  EXPECT_EQ(f[1].viseme, Viseme{});
  EXPECT_EQ(f[1].get(3), 130);
  EXPECT_EQ(f[1].get(19), -1024);
  EXPECT_EQ(f[1].get(20), -1024);
  EXPECT_FALSE(f[1].has(48));
  EXPECT_EQ(f[1].get(48), 0);  // absent values are 0, not the previous frame's

  EXPECT_EQ(f[2].frame_number, 2);
  for (int i = 1; i <= 68; ++i) EXPECT_FALSE(f[2].has(i));
}

TEST(FapTextReader, CanonicalFileInBothModes) {
  for (bool strict : {false, true}) {
    auto r = read_all(canonical_file(), strict);
    ASSERT_FALSE(r.error) << r.error->to_string();
    EXPECT_TRUE(r.warnings.empty());
    EXPECT_EQ(r.info.format, "fap");
    EXPECT_EQ(r.info.version, "2.1");
    EXPECT_EQ(r.info.name, "talk");
    EXPECT_EQ(r.info.fps, 25.0);
    EXPECT_EQ(r.info.declared_frames, 3);
    EXPECT_EQ(r.info.byte_size, static_cast<int64_t>(canonical_file().size()));
    expect_canonical_frames(r.frames);
  }
}

TEST(FapTextReader, Versions20And22AreAcceptedAsWritten) {
  for (const char* v : {"2.0", "2.2"}) {
    std::string text = canonical_file();
    text.replace(0, 3, v);
    auto r = read_all(text, true);
    ASSERT_FALSE(r.error) << r.error->to_string();
    EXPECT_EQ(r.info.version, v);
    expect_canonical_frames(r.frames);  // no version-dependent scaling
  }
}

TEST(FapTextReader, UnknownVersionIsUnsupported) {
  for (const char* v : {"2.3", "3.0", "1.0", "9", "2.10"}) {
    std::string text = canonical_file();
    text.replace(0, 3, v);
    for (bool strict : {false, true}) {
      auto r = read_all(text, strict);
      ASSERT_TRUE(r.error) << v;
      EXPECT_EQ(r.error->kind, ErrorKind::kUnsupported) << v;
      EXPECT_EQ(r.error->where.line, 1);
      EXPECT_EQ(r.error->where.column, 1);
      EXPECT_NE(r.error->message.find("expected 2.0, 2.1 or 2.2"), std::string::npos);
    }
  }
}

TEST(FapTextReader, WholeLineCommentsAndBlankLinesAnywhereInBothModes) {
  std::string text = canonical_file();
  std::string with = "# reconstructed fap file\n\n" + text;
  with = replace_all(with, "\n0 3 7", "\n  # between mask and data\n\n0 3 7");
  with += "# at the end\n";
  for (bool strict : {false, true}) {
    auto r = read_all(with, strict);
    ASSERT_FALSE(r.error) << r.error->to_string();
    EXPECT_TRUE(r.warnings.empty());
    expect_canonical_frames(r.frames);
  }
}

// Deviations: lenient reads the same frames with one warning; strict rejects at the
// given line and column.
struct DeviationCase {
  const char* what;
  std::string text;
  int64_t line, column;
  const char* warning;  // a fragment of the warning
};

std::vector<DeviationCase> deviation_cases() {
  const std::string c = canonical_file();
  std::vector<DeviationCase> v;
  v.push_back({"CRLF", replace_all(c, "\n", "\r\n"), 1, 14, "CRLF"});
  v.push_back({"tabs", replace_all(c, "1 130 -1024", "1\t130\t-1024"), 5, 2, "tab"});
  v.push_back({"trailing blanks", replace_all(c, "\n", " \n"), 1, 14, "blank at the end"});
  v.push_back({"no final newline", c.substr(0, c.size() - 1), 7, 2, "no newline"});
  v.push_back({"name with spaces",
               replace_all(c, "2.1 talk 25", "2.1 AU Interpolation_1111.fap 25"), 1, 5,
               "name contains spaces"});
  v.push_back({"trailing comment", replace_all(c, "1 130 -1024 -1024", "1 130 -1024 -1024 # blink"),
               5, 19, "comment after"});
  v.push_back(
      {"float value", replace_all(c, "1 130 -1024", "1 129.6 -1024"), 5, 3, "not an integer"});
  return v;
}

TEST(FapTextReader, LenientToleratesEachDeviationWithOneWarning) {
  for (const DeviationCase& d : deviation_cases()) {
    auto r = read_all(d.text, false);
    ASSERT_FALSE(r.error) << d.what << ": " << r.error->to_string();
    expect_canonical_frames(r.frames);
    ASSERT_EQ(r.warnings.size(), 1u) << d.what;
    EXPECT_NE(r.warnings[0].find(d.warning), std::string::npos) << r.warnings[0];
    EXPECT_EQ(r.warnings[0].rfind("t.fap:" + std::to_string(d.line) + ":", 0), 0u) << r.warnings[0];
  }
}

TEST(FapTextReader, StrictRejectsEachDeviationAtItsPlace) {
  for (const DeviationCase& d : deviation_cases()) {
    auto r = read_all(d.text, true);
    ASSERT_TRUE(r.error) << d.what;
    EXPECT_EQ(r.error->where.file, "t.fap");
    EXPECT_EQ(r.error->where.line, d.line) << d.what << ": " << r.error->to_string();
    EXPECT_EQ(r.error->where.column, d.column) << d.what << ": " << r.error->to_string();
    EXPECT_NE(r.error->message.find("strict"), std::string::npos) << r.error->message;
  }
}

TEST(FapTextReader, NameWithSpacesKeepsItsSpaces) {
  auto r =
      read_all(replace_all(canonical_file(), "2.1 talk 25", "2.1 AU  Interpolation_1111.fap 25"));
  ASSERT_FALSE(r.error);
  EXPECT_EQ(r.info.name, "AU  Interpolation_1111.fap");
  EXPECT_EQ(r.info.fps, 25.0);
  EXPECT_EQ(r.info.declared_frames, 3);
}

TEST(FapTextReader, WarningsAreReportedOncePerKind) {
  std::string text = replace_all(canonical_file(), "\n", " \r\n");  // every line: CRLF + blank
  text = replace_all(text, "1 130 -1024 -1024", "1\t130.2\t-1024.4\t-1024");
  auto r = read_all(text);
  ASSERT_FALSE(r.error) << r.error->to_string();
  expect_canonical_frames(r.frames);
  ASSERT_EQ(r.warnings.size(), 4u);  // CRLF, trailing blank, tab, float: once each
  int crlf = 0;
  for (const auto& w : r.warnings) crlf += w.find("CRLF") != std::string::npos;
  EXPECT_EQ(crlf, 1);
}

TEST(FapTextReader, Mask69Entries) {
  std::string c = canonical_file();
  std::string text =
      replace_all(c, mask_line({3, 19, 20}), mask_line({3, 19, 20}).substr(0, 135) + " 0\n");
  auto r = read_all(text);
  ASSERT_FALSE(r.error) << r.error->to_string();
  expect_canonical_frames(r.frames);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("69 entries"), std::string::npos);

  auto s = read_all(text, true);
  ASSERT_TRUE(s.error);
  EXPECT_EQ(s.error->where.line, 4);
  EXPECT_EQ(s.error->where.column, 137);

  // A 69th entry of 1 would announce a FAP 69: an error in both modes.
  std::string one =
      replace_all(c, mask_line({3, 19, 20}), mask_line({3, 19, 20}).substr(0, 135) + " 1\n");
  auto e = read_all(one);
  ASSERT_TRUE(e.error);
  EXPECT_EQ(e.error->kind, ErrorKind::kSyntax);
  EXPECT_NE(e.error->message.find("no FAP 69"), std::string::npos);
}

TEST(FapTextReader, Fap1AndFap2AsSingleValues) {
  std::string text = "2.1 greta 25 1\n" + mask_line({1, 2, 3}) + "0 5 3 77\n";
  auto r = read_all(text);
  ASSERT_FALSE(r.error) << r.error->to_string();
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0].viseme, (Viseme{5, 0, 63, false}));
  EXPECT_EQ(r.frames[0].expression, (Expression{3, 63, 0, 0, false, false}));
  EXPECT_EQ(r.frames[0].get(3), 77);
  EXPECT_EQ(r.warnings.size(), 2u);  // FAP 1 and FAP 2 are two kinds

  // Only FAP 2 single, FAP 1 with its 4 sub-values.
  auto r2 = read_all("2.1 g 25 1\n" + mask_line({1, 2}) + "0 1 2 30 0 4\n");
  ASSERT_FALSE(r2.error) << r2.error->to_string();
  EXPECT_EQ(r2.frames[0].viseme, (Viseme{1, 2, 30, false}));
  EXPECT_EQ(r2.frames[0].expression.select1, 4);
  EXPECT_EQ(r2.warnings.size(), 1u);

  auto s = read_all(text, true);
  ASSERT_TRUE(s.error);
  EXPECT_EQ(s.error->where.line, 3);
  EXPECT_EQ(s.error->where.column, 3);
}

TEST(FapTextReader, SubFieldRangesAreChecked) {
  struct Case {
    const char* data;
    const char* field;
    int64_t column;
  } cases[] = {{"0 15 0 0 0", "viseme_select1", 3},
               {"0 0 15 0 0", "viseme_select2", 5},
               {"0 0 0 64 0", "viseme_blend", 7},
               {"0 0 0 0 2", "viseme_def", 9},
               {"0 -1 0 0 0", "viseme_select1", 3}};
  for (const Case& c : cases) {
    auto r = read_all("2.1 g 25 1\n" + mask_line({1}) + c.data + "\n");
    ASSERT_TRUE(r.error) << c.data;
    EXPECT_EQ(r.error->kind, ErrorKind::kOutOfRange);
    EXPECT_NE(r.error->message.find(c.field), std::string::npos) << r.error->message;
    EXPECT_EQ(r.error->where.column, c.column) << c.data;
  }
  auto e = read_all("2.1 g 25 1\n" + mask_line({2}) + "0 7 0 0 0 0 0\n");
  ASSERT_TRUE(e.error);
  EXPECT_NE(e.error->message.find("expression_select1 must be 0..6"), std::string::npos);
}

TEST(FapTextReader, FrameNumbersFromOneOrSparse) {
  std::string text = "2.0 eyes 2 3\n" + mask_line({19}) + "1 5\n" + mask_line({19}) + "4 6\n" +
                     mask_line({19}) + "10 7\n";
  auto r = read_all(text, true);
  ASSERT_FALSE(r.error) << r.error->to_string();
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[0].frame_number, 1);
  EXPECT_EQ(r.frames[0].time_s, 0.5);  // frame_number / fps
  EXPECT_EQ(r.frames[1].time_s, 2.0);
  EXPECT_EQ(r.frames[2].time_s, 5.0);
  EXPECT_EQ(r.frames[2].get(19), 7);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(FapTextReader, FrameNumbersMustIncrease) {
  for (const char* second : {"0", "-1", "x", "9223372036854775808", "18446744073709551616"}) {
    std::string text = "2.1 t 25 2\n" + mask_line({}) + "0\n" + mask_line({}) + second + "\n";
    auto r = read_all(text);
    ASSERT_TRUE(r.error) << second;
    EXPECT_EQ(r.error->where.line, 5);
    EXPECT_EQ(r.error->where.column, 1);
    EXPECT_EQ(r.frames.size(), 1u);
  }
}

TEST(FapTextReader, NoHeaderLine) {
  std::string c = canonical_file();
  std::string text = c.substr(c.find('\n') + 1);
  auto r = read_all(text);
  ASSERT_FALSE(r.error) << r.error->to_string();
  expect_canonical_frames(r.frames);
  EXPECT_EQ(r.info.version, "2.1");
  EXPECT_EQ(r.info.fps, 25.0);
  EXPECT_EQ(r.info.declared_frames, -1);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("no header"), std::string::npos);

  auto s = read_all(text, true);
  ASSERT_TRUE(s.error);
  EXPECT_EQ(s.error->kind, ErrorKind::kBadHeader);
  EXPECT_EQ(s.error->where.line, 1);
}

TEST(FapTextReader, SingleNumberFirstLine) {
  // One producer writes a lone number where the header belongs: a warning, then the frames.
  std::string c = canonical_file();
  std::string body = c.substr(c.find('\n') + 1);
  for (const char* first : {"25", "108", "2.1"}) {
    auto r = read_all(std::string(first) + "\n" + body);
    ASSERT_FALSE(r.error) << first << ": " << r.error->to_string();
    expect_canonical_frames(r.frames);
    EXPECT_EQ(r.info.version, "2.1");
    EXPECT_EQ(r.info.fps, 25.0);
    EXPECT_EQ(r.info.declared_frames, -1);
    ASSERT_EQ(r.warnings.size(), 1u);
    EXPECT_NE(r.warnings[0].find(":1:1: first line is the single number '" + std::string(first)),
              std::string::npos)
        << r.warnings[0];

    auto s = read_all(std::string(first) + "\n" + body, true);
    ASSERT_TRUE(s.error) << first;
    EXPECT_EQ(s.error->kind, ErrorKind::kBadHeader);
    EXPECT_EQ(s.error->where.line, 1);
  }
  // A lone number not followed by a mask line is still a bad header, at line 1.
  for (const std::string& bad :
       {std::string("25\n"), std::string("25\n0 1 2\n"), std::string("25")}) {
    auto r = read_all(bad);
    ASSERT_TRUE(r.error) << bad;
    EXPECT_EQ(r.error->kind, ErrorKind::kBadHeader) << bad;
    EXPECT_EQ(r.error->where.line, 1) << bad;
    EXPECT_NE(r.error->message.find("header has 1 token"), std::string::npos) << r.error->message;
  }
}

TEST(FapTextReader, FloatsAreRoundedInLenientMode) {
  auto r = read_all("2.1 t 25 1\n" + mask_line({3, 4, 5}) + "0 12.6 -3.4 1e2\n");
  ASSERT_FALSE(r.error) << r.error->to_string();
  EXPECT_EQ(r.frames[0].get(3), 13);
  EXPECT_EQ(r.frames[0].get(4), -3);
  EXPECT_EQ(r.frames[0].get(5), 100);
  for (const char* bad : {"nan", "inf", "1.5.2", "--3", "12a", "0x10"}) {
    auto e = read_all("2.1 t 25 1\n" + mask_line({3}) + "0 " + bad + "\n");
    ASSERT_TRUE(e.error) << bad;
    EXPECT_EQ(e.error->kind, ErrorKind::kSyntax) << bad;
    EXPECT_EQ(e.error->where.column, 3) << bad;
    EXPECT_NE(e.error->message.find("expected an integer"), std::string::npos);
  }
  for (const char* big : {"2147483648", "-2147483649", "1e12", "99999999999999999999999",
                          "9223372036854775808", "-9223372036854775808", "18446744073709551617"}) {
    auto e = read_all("2.1 t 25 1\n" + mask_line({3}) + "0 " + big + "\n");
    ASSERT_TRUE(e.error) << big;
    EXPECT_EQ(e.error->kind, ErrorKind::kOutOfRange) << big;
  }
}

TEST(FapTextReader, MaskValuesOtherThanZeroOrOne) {
  std::string text = "2.1 t 25 1\n" + replace_all(mask_line({3}), "0 0 1", "0 0 2") + "0 9\n";
  auto r = read_all(text);
  ASSERT_FALSE(r.error) << r.error->to_string();
  EXPECT_EQ(r.frames[0].get(3), 9);
  EXPECT_EQ(r.warnings.size(), 1u);
  auto s = read_all(text, true);
  ASSERT_TRUE(s.error);
  EXPECT_EQ(s.error->where.column, 5);
  auto bad = read_all("2.1 t 25 1\n" + replace_all(mask_line({}), "0 0 0", "0 0 y") + "0\n");
  ASSERT_TRUE(bad.error);
  EXPECT_NE(bad.error->message.find("mask value (0 or 1) for FAP 3"), std::string::npos);
}

TEST(FapTextReader, FrameCountDifferentFromHeader) {
  std::string fewer = replace_all(canonical_file(), "talk 25 3", "talk 25 5");
  auto r = read_all(fewer);
  ASSERT_FALSE(r.error);
  EXPECT_EQ(r.frames.size(), 3u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("declares 5 frames, the file has 3"), std::string::npos);
  auto s = read_all(fewer, true);
  ASSERT_TRUE(s.error);
  EXPECT_EQ(s.error->kind, ErrorKind::kTruncated);
  EXPECT_EQ(s.error->where.line, 1);
  EXPECT_EQ(s.error->where.column, 13);

  std::string more = replace_all(canonical_file(), "talk 25 3", "talk 25 2");
  auto m = read_all(more);
  ASSERT_FALSE(m.error);
  EXPECT_EQ(m.frames.size(), 3u);
  EXPECT_EQ(m.warnings.size(), 1u);
  auto ms = read_all(more, true);
  ASSERT_TRUE(ms.error);
  EXPECT_EQ(ms.error->kind, ErrorKind::kTrailingData);
  EXPECT_EQ(ms.error->where.line, 6);
  EXPECT_EQ(ms.frames.size(), 2u);
}

TEST(FapTextReader, WrongValueCountsNameFrameLineAndColumn) {
  // Too few values on a line that ends with a newline: a syntax error at the line's end.
  auto r = read_all("2.1 t 25 1\n" + mask_line({3, 4, 5}) + "0 1 2\n");
  ASSERT_TRUE(r.error);
  EXPECT_EQ(r.error->kind, ErrorKind::kSyntax);
  EXPECT_EQ(r.error->where.line, 3);
  EXPECT_EQ(r.error->where.column, 6);
  EXPECT_NE(r.error->message.find("expected 3 values"), std::string::npos) << r.error->message;
  EXPECT_NE(r.error->message.find("mask at line 2"), std::string::npos) << r.error->message;
  // Too many: the first extra token.
  auto m = read_all("2.1 t 25 1\n" + mask_line({3}) + "0 1 2 3\n");
  ASSERT_TRUE(m.error);
  EXPECT_EQ(m.error->where.column, 5);
  // A cut last line: truncated.
  auto t = read_all("2.1 t 25 1\n" + mask_line({3, 4, 5}) + "0 1 2");
  ASSERT_TRUE(t.error);
  EXPECT_EQ(t.error->kind, ErrorKind::kTruncated);
}

TEST(FapTextReader, StructuralErrors) {
  auto empty = read_all("");
  ASSERT_TRUE(empty.error);
  EXPECT_EQ(empty.error->kind, ErrorKind::kTruncated);
  auto only_comments = read_all("# nothing\n\n");
  ASSERT_TRUE(only_comments.error);
  EXPECT_EQ(only_comments.error->kind, ErrorKind::kTruncated);

  auto no_data = read_all("2.1 t 25 1\n" + mask_line({3}));
  ASSERT_TRUE(no_data.error);
  EXPECT_EQ(no_data.error->kind, ErrorKind::kTruncated);
  EXPECT_NE(no_data.error->message.find("mask line at line 2"), std::string::npos);

  auto short_mask = read_all("2.1 t 25 1\n0 0 1\n0 5\n");
  ASSERT_TRUE(short_mask.error);
  EXPECT_EQ(short_mask.error->where.line, 2);
  EXPECT_NE(short_mask.error->message.find("68 values"), std::string::npos);

  auto header_only = read_all("2.1 t 25 0\n", true);
  EXPECT_FALSE(header_only.error);
  EXPECT_TRUE(header_only.frames.empty());
}

TEST(FapTextReader, HeaderErrors) {
  struct Case {
    const char* header;
    ErrorKind kind;
    int64_t column;
  } cases[] = {
      {"2.1 t 25", ErrorKind::kBadHeader, 9},     {"2.1 t 0 3", ErrorKind::kBadHeader, 7},
      {"2.1 t -25 3", ErrorKind::kBadHeader, 7},  {"2.1 t abc 3", ErrorKind::kBadHeader, 7},
      {"2.1 t 25 -1", ErrorKind::kBadHeader, 10}, {"2.1 t 25 3.5", ErrorKind::kBadHeader, 10},
      {"v2.1 t 25 3", ErrorKind::kBadHeader, 1},  {"2.1 t 5000 3", ErrorKind::kBadHeader, 7}};
  for (const Case& c : cases) {
    auto r = read_all(std::string(c.header) + "\n" + mask_line({}) + "0\n");
    ASSERT_TRUE(r.error) << c.header;
    EXPECT_EQ(r.error->kind, c.kind) << c.header << ": " << r.error->to_string();
    EXPECT_EQ(r.error->where.line, 1) << c.header;
    EXPECT_EQ(r.error->where.column, c.column) << c.header << ": " << r.error->to_string();
  }
  auto fractional = read_all("2.1 ntsc 29.97 1\n" + mask_line({}) + "3\n", true);
  ASSERT_FALSE(fractional.error) << fractional.error->to_string();
  EXPECT_EQ(fractional.info.fps, 29.97);
  EXPECT_DOUBLE_EQ(fractional.frames[0].time_s, 3 / 29.97);
}

TEST(FapTextReader, Limits) {
  ReadSettings s;
  s.max_line_length = 100;  // mask lines are 135 bytes
  auto r = read_all(canonical_file(), false, s);
  ASSERT_TRUE(r.error);
  EXPECT_EQ(r.error->kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(r.error->where.line, 2);

  ReadSettings f;
  f.max_frames = 2;
  auto m = read_all(canonical_file(), false, f);
  ASSERT_TRUE(m.error);
  EXPECT_EQ(m.error->kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(m.frames.size(), 2u);
}

TEST(FapTextReader, ErrorStringNamesFileLineAndColumn) {
  auto r = read_all("2.1 t 25 1\n" + mask_line({3}) + "0 abc\n");
  ASSERT_TRUE(r.error);
  EXPECT_TRUE(std::regex_search(
      r.error->to_string(), std::regex("^t\\.fap:3:3: expected an integer value, found 'abc'$")))
      << r.error->to_string();
}

TEST(FapTextReader, ReadsFromAFile) {
  auto path = std::filesystem::temp_directory_path() /
              ("m4face_reader_" + std::to_string(getpid()) + ".fap");
  { std::ofstream(path, std::ios::binary) << canonical_file(); }
  auto s = open_fap_text(path.string());
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  EXPECT_EQ((*s)->info().byte_size, static_cast<int64_t>(canonical_file().size()));
  std::vector<FapFrame> frames;
  FapFrame f;
  while (true) {
    auto got = (*s)->next(f);
    ASSERT_TRUE(got.ok()) << got.error().to_string();
    if (!*got) break;
    frames.push_back(f);
  }
  expect_canonical_frames(frames);
  std::filesystem::remove(path);

  auto missing = open_fap_text("/nonexistent/x.fap");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().kind, ErrorKind::kIo);
  EXPECT_EQ(missing.error().where.file, "/nonexistent/x.fap");
}

long max_rss_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// Streaming: a 40 MB file is read with a peak memory growth far below its size.
TEST(FapTextReader, MemoryStaysConstantOnALargeFile) {
  auto path = std::filesystem::temp_directory_path() /
              ("m4face_large_" + std::to_string(getpid()) + ".fap");
  std::string mask =
      mask_line({3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 19, 20, 31, 32, 33, 34, 48, 49, 50});
  const int frames = 100000;
  {
    std::FILE* out = std::fopen(path.c_str(), "wb");
    ASSERT_NE(out, nullptr);
    std::fprintf(out, "2.1 large 25 %d\n", frames);
    for (int i = 0; i < frames; ++i) {
      std::fputs(mask.c_str(), out);
      std::fprintf(out, "%d", i);
      for (int k = 0; k < 20; ++k) std::fprintf(out, " %d", (i * 7 + k * 131) % 20001 - 10000);
      std::fputs("\n", out);
    }
    std::fclose(out);
  }
  const long before = max_rss_kib();
  auto s = open_fap_text(path.string());
  ASSERT_TRUE(s.ok());
  FapFrame f;
  int64_t n = 0;
  while (true) {
    auto got = (*s)->next(f);
    ASSERT_TRUE(got.ok()) << got.error().to_string();
    if (!*got) break;
    ++n;
  }
  EXPECT_EQ(n, frames);
  EXPECT_EQ(f.get(50), ((frames - 1) * 7 + 19 * 131) % 20001 - 10000);
  const auto size = std::filesystem::file_size(path);
  std::filesystem::remove(path);
  EXPECT_GT(size, 20u << 20);
  EXPECT_LT(max_rss_kib() - before, 4 * 1024) << "peak memory grew with the file";
}

}  // namespace
}  // namespace m4face::codec::test
