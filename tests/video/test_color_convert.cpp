// The RGBA to YUV 4:2:0 conversion of Mp4Writer: libyuv's path against libswscale's, the
// reference, on head-like pictures, both row orders; the fast path is really taken when
// the build has libyuv.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "color_convert.h"
#include "media_check.h"

namespace m4face::video {
namespace {

struct Planes {
  std::vector<uint8_t> y, u, v;
  explicit Planes(const FrameFormat& f)
      : y(size_t(f.width) * f.height), u(size_t(f.width / 2) * (f.height / 2)), v(u.size()) {}
  void fill(const detail::RgbaToYuv420& c, const FrameFormat& f, const uint8_t* rgba) {
    uint8_t* const p[3] = {y.data(), u.data(), v.data()};
    const int ls[3] = {f.width, f.width / 2, f.width / 2};
    c.convert(rgba, p, ls);
  }
};

int max_diff(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  int m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(int(a[i]) - int(b[i])));
  return m;
}

double mean_diff(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += std::abs(int(a[i]) - int(b[i]));
  return s / double(a.size());
}

TEST(ColorConvert, FastPathMatchesTheSwscaleReference) {
  for (RowOrder rows : {RowOrder::kTopDown, RowOrder::kBottomUp}) {
    FrameFormat f;
    f.width = 320;
    f.height = 240;
    f.rows = rows;
    auto fast = detail::RgbaToYuv420::create(f);
    auto ref = detail::RgbaToYuv420::create(f, true);
    ASSERT_TRUE(fast.ok() && ref.ok());
#if M4FACE_HAVE_LIBYUV
    EXPECT_TRUE(fast->uses_libyuv());
#endif
    EXPECT_FALSE(ref->uses_libyuv());
    for (int64_t k : {0, 7, 31}) {
      const std::vector<uint8_t> rgba = [&] {
        std::vector<uint8_t> v(f.bytes());
        testing::make_head_like_frame(f, k, v.data());
        return v;
      }();
      Planes a(f), b(f);
      a.fill(*fast, f, rgba.data());
      b.fill(*ref, f, rgba.data());
      // Luma: the same BT.601 limited-range sums, rounded alike but for a level.
      EXPECT_LE(max_diff(a.y, b.y), 1) << "frame " << k;
      // Chroma: a 2x2 box (libyuv) against swscale's filter, the same on flat areas and
      // a few levels apart at the sharpest edges.
      EXPECT_LE(max_diff(a.u, b.u), 8) << "frame " << k;
      EXPECT_LE(max_diff(a.v, b.v), 8) << "frame " << k;
      EXPECT_LT(mean_diff(a.u, b.u), 0.6) << "frame " << k;
      EXPECT_LT(mean_diff(a.v, b.v), 0.6) << "frame " << k;
    }
  }
}

// Row order: a bottom-up frame converts to the same planes as the same picture top-down.
TEST(ColorConvert, BottomUpRowsGiveTheSamePicture) {
  FrameFormat top;
  top.width = 64;
  top.height = 48;
  FrameFormat bottom = top;
  bottom.rows = RowOrder::kBottomUp;
  std::vector<uint8_t> rgba(top.bytes()), flipped(top.bytes());
  testing::make_head_like_frame(top, 3, rgba.data());
  for (int y = 0; y < top.height; ++y)
    std::copy_n(rgba.data() + y * top.stride(), top.stride(),
                flipped.data() + (top.height - 1 - y) * top.stride());
  for (bool reference : {false, true}) {
    auto a = detail::RgbaToYuv420::create(top, reference);
    auto b = detail::RgbaToYuv420::create(bottom, reference);
    ASSERT_TRUE(a.ok() && b.ok());
    Planes pa(top), pb(top);
    pa.fill(*a, top, rgba.data());
    pb.fill(*b, bottom, flipped.data());
    EXPECT_EQ(pa.y, pb.y) << reference;
    EXPECT_EQ(pa.u, pb.u) << reference;
    EXPECT_EQ(pa.v, pb.v) << reference;
  }
}

}  // namespace
}  // namespace m4face::video
