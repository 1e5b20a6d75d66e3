// Parts whose texture has transparent texels (eyebrow and lash strands) are blended over
// the opaque parts whatever their order in the face, transparent texels leave what is
// behind them, and the picture's alpha stays opaque.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "m4face/render/renderer.h"

namespace m4face::render {
namespace {

constexpr int kSide = 64;

// Adds a square of side 0.2 at depth z as its own part.
void add_square(face::FaceModel& f, float z, std::array<float, 4> color, int texture) {
  const uint32_t first = uint32_t(f.positions.size() / 3);
  const uint32_t first_tri = uint32_t(f.triangles.size() / 3);
  f.positions.insert(f.positions.end(),
                     {-0.1f, -0.1f, z, 0.1f, -0.1f, z, 0.1f, 0.1f, z, -0.1f, 0.1f, z});
  f.colors.insert(f.colors.end(), 16, 1.0f);
  f.uvs.insert(f.uvs.end(), {0, 0, 1, 0, 1, 1, 0, 1});
  f.triangles.insert(f.triangles.end(), {first, first + 1, first + 2, first, first + 2, first + 3});
  face::Part p;
  p.name = "part" + std::to_string(f.parts.size());
  p.kind = face::PartKind::kOther;
  p.first_vertex = first;
  p.vertex_count = 4;
  p.first_triangle = first_tri;
  p.triangle_count = 2;
  p.texture = texture;
  p.color = color;
  f.parts.push_back(p);
  f.vertex_part.insert(f.vertex_part.end(), 4, uint16_t(f.parts.size() - 1));
  f.vertex_region.insert(f.vertex_region.end(), 4, face::Region::kRemainder);
}

// A veil in front (listed first), an opaque green square behind it. The veil's texture:
// its left half `left_alpha`, its right half `right_alpha`, white.
face::FaceModel veiled(uint8_t left_alpha, uint8_t right_alpha, bool with_veil = true) {
  face::FaceModel f;
  f.name = "veil";
  face::Texture t;
  t.width = 8;  // wide enough that the sampled texels are all of one half
  t.height = 1;
  for (int i = 0; i < 8; ++i)
    t.rgba.insert(t.rgba.end(), {255, 255, 255, i < 4 ? left_alpha : right_alpha});
  f.textures.push_back(t);
  if (with_veil) add_square(f, 0.02f, {1, 1, 1, 1}, 0);
  add_square(f, 0.0f, {0.1f, 0.8f, 0.2f, 1}, -1);
  return f;
}

Image draw(const face::FaceModel& f) {
  DrawOptions o;
  o.camera.frame = Box{{-0.1f, -0.1f, 0}, {0.1f, 0.1f, 0.02f}};
  auto img = render_still(f, {}, o, kSide, kSide);
  if (!img.ok()) return {};
  return std::move(*img);
}

TEST(RenderBlend, TransparentTexelsShowWhatIsBehind) {
  const Image behind = draw(veiled(0, 0, false));
  if (behind.width == 0) GTEST_SKIP() << "no headless GL";
  const Image half = draw(veiled(0, 128));
  const Image opaque = draw(veiled(255, 255));
  ASSERT_EQ(half.width, kSide);
  ASSERT_EQ(opaque.width, kSide);
  const int y = kSide / 2, left = kSide / 2 - 14, right = kSide / 2 + 14;
  for (int k = 0; k < 3; ++k) {
    // Left: the veil is fully transparent there, though it is in front and listed first.
    EXPECT_NEAR(half.pixel(left, y)[k], behind.pixel(left, y)[k], 2) << k;
    // Right: half of the white veil over the green.
    const int lo = std::min(behind.pixel(right, y)[k], opaque.pixel(right, y)[k]);
    const int hi = std::max(behind.pixel(right, y)[k], opaque.pixel(right, y)[k]);
    EXPECT_GE(half.pixel(right, y)[k], lo) << k;
    EXPECT_LE(half.pixel(right, y)[k], hi) << k;
  }
  EXPECT_GT(std::abs(half.pixel(right, y)[0] - behind.pixel(right, y)[0]), 30);
  EXPECT_GT(std::abs(half.pixel(right, y)[0] - opaque.pixel(right, y)[0]), 30);
  // An opaque veil hides the green; the picture stays opaque everywhere.
  EXPECT_GT(opaque.pixel(left, y)[0], 150);
  for (const Image* im : {&half, &opaque, &behind})
    for (size_t i = 3; i < im->rgba.size(); i += 4) ASSERT_EQ(im->rgba[i], 255) << i;
}

// Within one part, triangles whose corners all have colour alpha 0 (an eye's cornea over
// its iris) are drawn blended after the opaque ones: listed first and in front, they show
// what is behind them (away from their highlight), and the picture stays opaque.
TEST(RenderBlend, ClearTrianglesOfAPartShowWhatIsBehind) {
  const auto eye = [](bool with_cornea) {
    face::FaceModel f;
    f.name = "eye";
    if (with_cornea) add_square(f, 0.02f, {1, 1, 1, 1}, -1);
    add_square(f, 0.0f, {1, 1, 1, 1}, -1);
    // One part of kind eye (glossy), the clear square's corners alpha 0, the other green.
    const size_t nv = f.positions.size() / 3;
    for (size_t v = 0; v < nv; ++v) {
      const bool clear = with_cornea && v < 4;
      const std::array<float, 4> c =
          clear ? std::array<float, 4>{1, 1, 1, 0} : std::array<float, 4>{0.1f, 0.8f, 0.2f, 1};
      std::copy(c.begin(), c.end(), f.colors.begin() + static_cast<long>(4 * v));
    }
    f.parts.resize(1);
    f.parts[0].kind = face::PartKind::kEyeLeft;
    f.parts[0].vertex_count = static_cast<uint32_t>(nv);
    f.parts[0].triangle_count = static_cast<uint32_t>(f.triangles.size() / 3);
    std::fill(f.vertex_part.begin(), f.vertex_part.end(), uint16_t{0});
    return f;
  };
  const Image behind = draw(eye(false));
  if (behind.width == 0) GTEST_SKIP() << "no headless GL";
  const Image covered = draw(eye(true));
  ASSERT_EQ(covered.width, kSide);
  const int y = kSide / 2;
  for (int x : {kSide / 2 - 14, kSide / 2 + 14})
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(covered.pixel(x, y)[k], behind.pixel(x, y)[k], 3) << k;
  EXPECT_GT(behind.pixel(kSide / 2, y)[1], 100);  // the green is lit
  for (size_t i = 3; i < covered.rgba.size(); i += 4) ASSERT_EQ(covered.rgba[i], 255) << i;
}

}  // namespace
}  // namespace m4face::render
