// The four adversarial tests for the .fap reader (docs/design.md §11): every prefix of a valid
// file, one extra garbage line, a corrupted header, an unknown version.
#include <gtest/gtest.h>

#include <algorithm>

#include "fap_test_util.h"

namespace m4face::codec::test {
namespace {

// The canonical file plus a comment and a fourth frame.
std::string valid_file() {
  std::string body = canonical_file().substr(canonical_file().find('\n') + 1);
  return "# a comment\n2.1 talk 25 4\n" + body + mask_line({3, 4, 50}) + "3 -1 2 -3\n";
}

TEST(FapAdversarial, EveryPrefix) {
  std::string full = valid_file();
  auto whole = read_all(full, true);
  ASSERT_FALSE(whole.error) << whole.error->to_string();
  ASSERT_EQ(whole.frames.size(), 4u);
  for (size_t n = 0; n < full.size(); ++n) {
    const std::string prefix = full.substr(0, n);
    // Strict: a proper prefix is always rejected (cut line, or too few frames).
    auto s = read_all(prefix, true);
    ASSERT_TRUE(s.error) << "strict accepted a prefix of " << n << " bytes";
    EXPECT_GE(s.error->where.line, 1) << n;
    // Lenient: either an error or frames that agree with the full file's, except that a
    // cut inside the last value changes that value.
    auto l = read_all(prefix, false);
    ASSERT_LE(l.frames.size(), whole.frames.size()) << n;
    for (size_t i = 0; i + 1 < l.frames.size(); ++i) EXPECT_EQ(l.frames[i], whole.frames[i]) << n;
    if (l.error) {
      EXPECT_GE(l.error->where.line, 1) << n << ": " << l.error->to_string();
    }
  }
}

TEST(FapAdversarial, OneExtraGarbageLine) {
  const std::string full = valid_file();
  const int64_t lines = static_cast<int64_t>(std::count(full.begin(), full.end(), '\n'));
  for (const char* garbage : {"garbage\n", "x", "0 0 1\n", "\x01\xff\n", "1 2 3 4 5 6 7\n"}) {
    for (bool strict : {false, true}) {
      auto r = read_all(full + garbage, strict);
      ASSERT_TRUE(r.error) << garbage;
      EXPECT_EQ(r.error->where.line, lines + 1) << r.error->to_string();
      EXPECT_EQ(r.frames.size(), 4u);
    }
  }
}

TEST(FapAdversarial, CorruptedHeader) {
  const std::string full = valid_file();
  const size_t begin = full.find('\n') + 1, end = full.find('\n', begin);
  const std::string header = full.substr(begin, end - begin);  // "2.1 talk 25 4"
  for (size_t i = 0; i < header.size(); ++i) {
    for (char c : {'@', ' ', '.', '-', '\0', '9'}) {
      std::string text = full;
      text[begin + i] = c;
      auto r = read_all(text, true);
      if (!r.error) {
        // Only changes that keep a valid header are accepted (the name, or a digit of a
        // number that stays valid); the frames then are the same.
        EXPECT_EQ(r.frames.size(), 4u) << i << " " << c;
        continue;
      }
      EXPECT_GE(r.error->where.line, 2) << i << " " << c;
      EXPECT_FALSE(r.error->message.empty());
    }
  }
  for (const char* bad : {"2.1\n", "2.1 talk\n", "talk 25 4\n", "\n\n\n", "2.1 talk 25 4 5x\n"}) {
    std::string text = full.substr(0, begin) + bad + full.substr(end + 1);
    auto r = read_all(text, true);  // lenient reads a file whose header is gone
    ASSERT_TRUE(r.error) << bad;
  }
}

TEST(FapAdversarial, UnknownVersion) {
  for (const char* v : {"2.3", "3.0", "1.9", "0", "-2.1", "1e3"}) {
    std::string text = canonical_file();
    text.replace(0, 3, v);
    for (bool strict : {false, true}) {
      auto r = read_all(text, strict);
      ASSERT_TRUE(r.error) << v;
      EXPECT_EQ(r.error->kind, ErrorKind::kUnsupported) << v;
      EXPECT_EQ(r.error->to_string(), std::string("t.fap:1:1: unknown .fap version '") + v +
                                          "', expected 2.0, 2.1 or 2.2");
    }
  }
}

}  // namespace
}  // namespace m4face::codec::test
