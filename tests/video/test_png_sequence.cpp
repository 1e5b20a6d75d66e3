// PngSequenceWriter: numbered files that read back (libpng) as the frames given, in
// either row order; nothing left behind without finish().
#include "m4face/video/png_sequence_writer.h"

#include <gtest/gtest.h>

#include <png.h>
#include <filesystem>

#include "media_check.h"

namespace m4face::video {
namespace {

using testing::make_frame;
using testing::TempDir;

std::vector<uint8_t> read_png_rgba(const std::string& path, int* w, int* h) {
  png_image image = {};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) return {};
  image.format = PNG_FORMAT_RGBA;
  *w = static_cast<int>(image.width);
  *h = static_cast<int>(image.height);
  std::vector<uint8_t> px(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, px.data(), 0, nullptr)) return {};
  return px;
}

TEST(PngSequenceWriter, WritesNumberedFramesThatReadBack) {
  for (RowOrder rows : {RowOrder::kTopDown, RowOrder::kBottomUp}) {
    TempDir dir("png_roundtrip");
    PngSequenceSettings s;
    s.frame = {64, 48, rows};
    Result<std::unique_ptr<PngSequenceWriter>> w =
        PngSequenceWriter::open(dir.file("frames/sub"), s);
    ASSERT_TRUE(w.ok()) << w.error().to_string();
    for (int i = 0; i < 3; ++i) {
      std::vector<uint8_t> f = make_frame(s.frame, i);
      ASSERT_TRUE((*w)->write_frame(f.data()).ok());
    }
    ASSERT_TRUE((*w)->finish().ok());
    EXPECT_EQ((*w)->frames_written(), 3);
    EXPECT_EQ((*w)->frame_path(2), dir.file("frames/sub/frame_000002.png"));
    for (int i = 0; i < 3; ++i) {
      int pw = 0, ph = 0;
      std::vector<uint8_t> px = read_png_rgba((*w)->frame_path(i), &pw, &ph);
      ASSERT_EQ(pw, 64);
      ASSERT_EQ(ph, 48);
      FrameFormat top{64, 48, RowOrder::kTopDown};
      EXPECT_EQ(px, make_frame(top, i)) << "frame " << i;
    }
    w->reset();  // finished: the frames stay
    EXPECT_EQ(
        TempDir::entries_of(dir.file("frames/sub")),
        (std::vector<std::string>{"frame_000000.png", "frame_000001.png", "frame_000002.png"}));
  }
}

TEST(PngSequenceWriter, UnfinishedSequenceIsRemoved) {
  TempDir dir("png_unfinished");
  PngSequenceSettings s;
  s.frame = {32, 32, RowOrder::kTopDown};
  {
    Result<std::unique_ptr<PngSequenceWriter>> w = PngSequenceWriter::open(dir.file("f"), s);
    ASSERT_TRUE(w.ok());
    std::vector<uint8_t> f = make_frame(s.frame, 0);
    ASSERT_TRUE((*w)->write_frame(f.data()).ok());
    ASSERT_TRUE((*w)->write_frame(f.data()).ok());
    EXPECT_EQ(testing::TempDir::entries_of(dir.file("f")).size(), 2u);
  }
  // The folder open() created goes with the frames.
  EXPECT_FALSE(std::filesystem::exists(dir.file("f")));
}

TEST(PngSequenceWriter, UnfinishedSequenceKeepsAFolderThatExisted) {
  TempDir dir("png_unfinished_existing");
  std::filesystem::create_directories(dir.file("f"));
  PngSequenceSettings s;
  s.frame = {32, 32, RowOrder::kTopDown};
  {
    Result<std::unique_ptr<PngSequenceWriter>> w = PngSequenceWriter::open(dir.file("f"), s);
    ASSERT_TRUE(w.ok());
    std::vector<uint8_t> f = make_frame(s.frame, 0);
    ASSERT_TRUE((*w)->write_frame(f.data()).ok());
  }
  EXPECT_TRUE(std::filesystem::is_directory(dir.file("f")));
  EXPECT_TRUE(testing::TempDir::entries_of(dir.file("f")).empty());
}

TEST(PngSequenceWriter, BadSettingsAndFolders) {
  PngSequenceSettings s;
  s.compression = 12;
  EXPECT_EQ(PngSequenceWriter::open("/tmp", s).error().kind, ErrorKind::kUsage);
  s = {};
  EXPECT_EQ(PngSequenceWriter::open("/proc/m4face-cannot-exist", s).error().kind, ErrorKind::kIo);
}

}  // namespace
}  // namespace m4face::video
