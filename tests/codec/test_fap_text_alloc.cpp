// The reader's per-frame loop allocates nothing, in lenient mode too once each tolerated
// deviation has been warned about. Its own binary: the shared allocation counter
// (tests/alloc_counter) replaces the global operator new.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "alloc_counter.h"
#include "fap_test_util.h"

namespace m4face::codec::test {
namespace {

// Frames 0..n-1, each line with every tolerated deviation at once.
std::string deviating_file(int n) {
  std::string s = "2.1 AU Interpolation 25 " + std::to_string(n) + "\r\n";
  std::string mask = mask_line({1, 2, 3, 4, 19});
  mask.pop_back();
  mask.replace(mask.find("1 1 1 1"), 1, "2");  // a mask value of 2
  for (int i = 0; i < n; ++i) {
    s += mask + " 0 \r\n";  // 69 entries, trailing blank, CRLF
    s += std::to_string(i) + "\t5\t3\t" + std::to_string(i % 100) + ".4 -7 2.6 # comment\r\n";
  }
  return s;
}

long allocations_while_reading(FapStream& s, int warmup) {
  FapFrame f;
  for (int i = 0; i < warmup; ++i) {
    auto got = s.next(f);
    EXPECT_TRUE(got.ok() && got.value());
  }
  const long before = alloc_counter::allocations();
  long frames = 0;
  for (;;) {
    auto got = s.next(f);
    if (!got.ok() || !*got) break;
    ++frames;
  }
  const long allocations = alloc_counter::allocations() - before;
  EXPECT_GT(frames, 100);
  return allocations;
}

TEST(FapTextAllocations, LenientLoopOverDeviatingLines) {
  const std::string text = deviating_file(500);
  auto s = open_fap_text_memory(text, "t.fap");
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  EXPECT_EQ(allocations_while_reading(**s, 2), 0);
  EXPECT_EQ((*s)->warnings().size(), 10u);  // every kind, once
}

// The logger callback hears each kind of deviation once, as it is read (on the first
// line that has it, not at the end of the stream), with the text warnings() keeps.
TEST(FapTextWarnings, CallbackHearsEachKindOnceAsItIsRead) {
  const std::string text = deviating_file(50);
  std::vector<std::string> heard;
  FapFrame f;
  ReadSettings settings;
  settings.warn = [&](const std::string& m) { heard.push_back(m); };
  auto s = open_fap_text_memory(text, "t.fap", settings);
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  auto got = (*s)->next(f);
  ASSERT_TRUE(got.ok() && *got);
  EXPECT_FALSE(heard.empty());
  EXPECT_EQ(heard, (*s)->warnings());  // told at once, not at the end
  for (;;) {
    auto more = (*s)->next(f);
    ASSERT_TRUE(more.ok()) << more.error().to_string();
    if (!*more) break;
  }
  EXPECT_EQ(heard.size(), 10u);  // every kind, once
  EXPECT_EQ(heard, (*s)->warnings());
}

TEST(FapTextAllocations, CanonicalFileFromDisk) {
  auto path = std::filesystem::temp_directory_path() /
              ("m4face_alloc_" + std::to_string(getpid()) + ".fap");
  {
    std::ofstream out(path, std::ios::binary);
    out << "2.1 talk 25 2000\n";
    for (int i = 0; i < 2000; ++i)
      out << mask_line({3, 19, 48}) << i << " " << i % 300 << " -20 " << -i << "\n";
  }
  auto s = open_fap_text(path.string());
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  EXPECT_EQ(allocations_while_reading(**s, 1), 0);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace m4face::codec::test
