// PNG writing and reading, the golden-image comparison and the CPU mip levels.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "m4face/render/image.h"
#include "mipmap.h"

namespace m4face::render {
namespace {

namespace fs = std::filesystem;

class PngTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("m4face-render-image-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

Image gradient(int w, int h) {
  Image im(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      uint8_t* p = &im.rgba[(size_t(y) * w + x) * 4];
      p[0] = uint8_t(x * 255 / std::max(1, w - 1));
      p[1] = uint8_t(y * 255 / std::max(1, h - 1));
      p[2] = uint8_t((x + y) % 256);
      p[3] = uint8_t(255 - (x % 7));
    }
  }
  return im;
}

TEST_F(PngTest, RoundTripIsExact) {
  const Image im = gradient(37, 21);
  ASSERT_TRUE(write_png(path("a.png"), im).ok());
  auto back = read_png(path("a.png"));
  ASSERT_TRUE(back.ok()) << back.error().to_string();
  EXPECT_EQ(back->width, 37);
  EXPECT_EQ(back->height, 21);
  EXPECT_EQ(back->rgba, im.rgba);
  // No temporary file is left beside it.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) {
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST_F(PngTest, RowsAreTopToBottom) {
  Image im(2, 2);
  im.rgba[0] = 255;  // top-left pixel red
  im.rgba[3] = 255;
  ASSERT_TRUE(write_png(path("b.png"), im).ok());
  std::ifstream in(path("b.png"), std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  auto back = decode_png(bytes);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->pixel(0, 0)[0], 255);
  EXPECT_EQ(back->pixel(0, 1)[0], 0);
}

TEST_F(PngTest, WriteErrorsLeaveNoFile) {
  const Image im = gradient(4, 4);
  Status s = write_png(path("missing-dir/x.png"), im);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::kIo);
  EXPECT_FALSE(fs::exists(path("missing-dir")));
  Image bad = im;
  bad.rgba.pop_back();
  s = write_png(path("bad.png"), bad);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::kUsage);
  EXPECT_FALSE(fs::exists(path("bad.png")));
}

// The file's size is checked before it is read (issue 17): past max_bytes it is refused
// unread, naming the file and the limit; a device such as /dev/zero (which a whole-file
// read would take until memory ran out) is refused without a read.
TEST_F(PngTest, SizeLimitIsCheckedBeforeReading) {
  ASSERT_TRUE(write_png(path("d.png"), gradient(16, 16)).ok());
  const uint64_t size = fs::file_size(path("d.png"));
  auto over = read_png(path("d.png"), kMaxPngSide, size - 1);
  ASSERT_FALSE(over.ok());
  EXPECT_EQ(over.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(over.error().to_string(), path("d.png") + ": " + std::to_string(size) +
                                          " bytes, more than the PNG image limit of " +
                                          std::to_string(size - 1) + " bytes");
  auto at = read_png(path("d.png"), kMaxPngSide, size);
  ASSERT_TRUE(at.ok()) << at.error().to_string();
  EXPECT_EQ(at->width, 16);

  auto zero = read_png("/dev/zero");
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().kind, ErrorKind::kIo);
  EXPECT_EQ(zero.error().to_string(), "/dev/zero: not a regular file or a pipe");
  auto dir = read_png(dir_.string());
  ASSERT_FALSE(dir.ok());
  EXPECT_EQ(dir.error().kind, ErrorKind::kIo);
}

TEST_F(PngTest, ReadErrorsAreClear) {
  auto missing = read_png(path("nope.png"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().kind, ErrorKind::kIo);
  EXPECT_EQ(missing.error().where.file, path("nope.png"));

  const std::string text = "this is not a png";
  auto not_png = decode_png({reinterpret_cast<const uint8_t*>(text.data()), text.size()}, "t");
  ASSERT_FALSE(not_png.ok());
  EXPECT_EQ(not_png.error().kind, ErrorKind::kBadHeader);

  ASSERT_TRUE(write_png(path("c.png"), gradient(64, 64)).ok());
  std::ifstream in(path("c.png"), std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  // Every truncation before the end of the image data fails cleanly (libpng tolerates a
  // missing 12-byte IEND chunk), none crashes.
  for (size_t n = 0; n + 12 < bytes.size(); n += 7) {
    auto r = decode_png({bytes.data(), n}, "cut");
    EXPECT_FALSE(r.ok()) << n;
  }
  auto limited = decode_png(bytes, "big", 32);
  ASSERT_FALSE(limited.ok());
  EXPECT_EQ(limited.error().kind, ErrorKind::kLimitExceeded);
}

// The renderer's CPU mip levels: sizes as GL floors them, 2x2 means rounded to nearest,
// a side of 1 averaging a pixel with itself, an odd last row and column left out.
TEST(Mipmap, HalvesWithRoundedBoxMeans) {
  // 3 by 2 pixels; channel c of pixel (x, y) is 10 * (y * 3 + x) + c, except pixel (1, 0).
  std::vector<uint8_t> src;
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      for (int c = 0; c < 4; ++c) {
        src.push_back(uint8_t(10 * (y * 3 + x) + c));
      }
    }
  }
  src[4] = 255;  // pixel (1, 0), red
  std::vector<uint8_t> dst;
  detail::halve_rgba8(src, 3, 2, dst);
  ASSERT_EQ(dst.size(), 4u);  // 1 by 1
  // Pixels (0,0) (1,0) (0,1) (1,1): red 0 + 255 + 30 + 40 = 325 -> 81.25 -> 81.
  EXPECT_EQ(dst[0], 81);
  EXPECT_EQ(dst[1], (1 + 11 + 31 + 41 + 2) / 4);
  EXPECT_EQ(dst[3], (3 + 13 + 33 + 43 + 2) / 4);

  // A column (1 by 4) halves to 1 by 2, each pixel the mean of two.
  const std::vector<uint8_t> column = {0,   0,   0,   0,   1,   1,   1,   1,
                                       100, 100, 100, 100, 200, 201, 202, 203};
  detail::halve_rgba8(column, 1, 4, dst);
  EXPECT_EQ(dst, (std::vector<uint8_t>{1, 1, 1, 1, 150, 151, 151, 152}));

  // A 512 by 512 texture goes down to 1 by 1 in 9 steps, keeping a uniform colour.
  std::vector<uint8_t> level(512 * 512 * 4, 77);
  int w = 512, h = 512, steps = 0;
  while (w > 1 || h > 1) {
    detail::halve_rgba8(level, w, h, dst);
    w = std::max(w / 2, 1);
    h = std::max(h / 2, 1);
    level.swap(dst);
    ++steps;
  }
  EXPECT_EQ(steps, 9);
  EXPECT_EQ(level, std::vector<uint8_t>(4, 77));
}

TEST(CompareImages, CountsPixelsOverTolerance) {
  Image a(4, 2), b(4, 2);
  b.rgba[0] = 10;    // pixel 0 differs by 10 in red
  b.rgba[7] = 3;     // pixel 1 differs by 3 in alpha
  b.rgba[30] = 200;  // pixel 7 differs by 200 in blue
  ImageDiff d = compare_images(a, b, 5);
  EXPECT_TRUE(d.same_size);
  EXPECT_EQ(d.max_abs_diff, 200);
  EXPECT_EQ(d.pixels_over, 2);
  EXPECT_NEAR(d.mean_abs_diff, 213.0 / 32.0, 1e-9);
  EXPECT_EQ(compare_images(a, a, 0).pixels_over, 0);
  EXPECT_FALSE(compare_images(a, Image(2, 4), 0).same_size);
}

}  // namespace
}  // namespace m4face::render
