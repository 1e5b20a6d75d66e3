// Reads every .fap file of ../shared/samples (M4FACE_SHARED_DIR) and checks its facts,
// stated here after reading the files; skipped when the folder is absent.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "fap_test_util.h"
#include "m4face/codec/stream.h"

namespace m4face::codec::test {
namespace {

struct Expected {
  int64_t frames;
  double fps;
  const char* version;
  int64_t first_frame;
  size_t warnings;      // distinct tolerated deviations in lenient mode
  int64_t strict_line;  // the line strict mode rejects
};

// Every sample has trailing blanks (from line 2, or 3 in eyes.fap); vreng/jag.fap also
// has CRLF (from line 1) and tabs.
const std::map<std::string, Expected>& expected() {
  static const std::map<std::string, Expected> e = {
      {"vreng/anger.fap", {23, 10, "2.1", 0, 1, 2}},
      {"vreng/eyes.fap", {52, 2, "2.0", 1, 1, 3}},
      {"vreng/fear.fap", {14, 10, "2.1", 0, 1, 2}},
      {"vreng/jag.fap", {169, 5, "2.0", 0, 3, 1}},
      {"vreng/joy.fap", {20, 10, "2.1", 0, 1, 2}},
      {"vreng/sad.fap", {14, 10, "2.1", 0, 1, 2}},
      {"vreng/surp.fap", {15, 10, "2.1", 0, 1, 2}},
      {"xface/anger.fap", {108, 25, "2.1", 0, 1, 2}},
      {"xface/beg.fap", {107, 25, "2.1", 0, 1, 2}},
      {"xface/disgust.fap", {107, 25, "2.1", 0, 1, 2}},
      {"xface/fear.fap", {107, 25, "2.1", 0, 1, 2}},
      {"xface/happy-for.fap", {107, 25, "2.1", 0, 1, 2}},
      {"xface/hate.fap", {107, 25, "2.1", 0, 1, 2}},
      {"xface/joy.fap", {108, 25, "2.1", 0, 1, 2}},
      {"xface/pride.fap", {107, 25, "2.1", 0, 1, 2}},
      {"xface/test.fap", {43, 25, "2.1", 0, 1, 2}},
  };
  return e;
}

std::vector<FapFrame> read_stream(FapStream& s) {
  std::vector<FapFrame> frames;
  FapFrame f;
  for (;;) {
    auto got = s.next(f);
    EXPECT_TRUE(got.ok()) << got.error().to_string();
    if (!got.ok() || !*got) break;
    frames.push_back(f);
  }
  return frames;
}

TEST(FapSamples, EverySharedSampleReads) {
  const std::filesystem::path root = std::filesystem::path(M4FACE_SHARED_DIR) / "samples";
  if (!std::filesystem::is_directory(root)) GTEST_SKIP() << root << " is absent";
  size_t seen = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (!e.is_regular_file() || e.path().extension() != ".fap") continue;
    const std::string rel = std::filesystem::relative(e.path(), root).generic_string();
    SCOPED_TRACE(rel);
    auto it = expected().find(rel);
    ASSERT_NE(it, expected().end()) << "a new sample: state its facts in this test";
    const Expected& x = it->second;
    ++seen;

    auto s = open_fap_stream(e.path().string());
    ASSERT_TRUE(s.ok()) << s.error().to_string();
    std::vector<FapFrame> frames = read_stream(**s);
    const StreamInfo& info = (*s)->info();
    EXPECT_EQ(info.format, "fap");
    EXPECT_EQ(info.version, x.version);
    EXPECT_EQ(info.fps, x.fps);
    EXPECT_EQ(info.declared_frames, x.frames);
    EXPECT_EQ(info.byte_size, static_cast<int64_t>(e.file_size()));
    ASSERT_EQ(static_cast<int64_t>(frames.size()), x.frames);
    EXPECT_EQ(frames.front().frame_number, x.first_frame);
    EXPECT_EQ(frames.back().frame_number, x.first_frame + x.frames - 1);
    EXPECT_DOUBLE_EQ(frames.back().time_s,
                     static_cast<double>(x.first_frame + x.frames - 1) / x.fps);
    EXPECT_EQ((*s)->warnings().size(), x.warnings);

    // Strict mode rejects them, on the first line with a deviation.
    ReadSettings strict;
    strict.strict = true;
    auto st = open_fap_stream(e.path().string(), strict);
    std::optional<Error> err;
    if (!st.ok()) {
      err = st.error();
    } else {
      FapFrame f;
      for (;;) {
        auto got = (*st)->next(f);
        if (!got.ok()) err = got.error();
        if (!got.ok() || !*got) break;
      }
    }
    ASSERT_TRUE(err.has_value());
    EXPECT_EQ(err->where.line, x.strict_line) << err->to_string();

    // Written canonically, they read back identically in strict mode.
    std::string out = fap_text_header(info, static_cast<int64_t>(frames.size()));
    for (const FapFrame& f : frames) ASSERT_TRUE(append_fap_text_frame(f, out).ok());
    auto back = read_all(out, true);
    ASSERT_FALSE(back.error) << back.error->to_string();
    EXPECT_EQ(back.frames, frames);
  }
  EXPECT_EQ(seen, expected().size());
}

}  // namespace
}  // namespace m4face::codec::test
