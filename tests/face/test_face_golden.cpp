// Golden images of the procedural head and the default head, drawn headless (OSMesa or
// EGL on llvmpipe) and compared per pixel with a tolerance. M4FACE_UPDATE_GOLDEN=1 rewrites
// the PNGs under tests/face/golden/ instead of comparing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "golden.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"

namespace m4face::face {
namespace {

constexpr int kW = 320, kH = 240;
constexpr int kTolerance = 12;            // per channel, for rasteriser differences
constexpr double kMaxPixelsOver = 0.002;  // fraction of pixels allowed beyond the tolerance

void check(const FaceModel& f, const render::DrawOptions& opt, const std::string& name) {
  auto img = render::render_still(f, {}, opt, kW, kH);
  if (!img.ok()) GTEST_SKIP() << "no headless GL: " << img.error().to_string();
  test::expect_matches_golden(img.value(), name, kTolerance, kMaxPixelsOver);
}

std::vector<uint8_t> region_colors(const FaceModel& f) {
  std::vector<uint8_t> c(f.vertex_count() * 4);
  for (size_t v = 0; v < f.vertex_count(); ++v) {
    const int r = static_cast<int>(f.vertex_region[v]);
    c[4 * v] = static_cast<uint8_t>(60 + (r * 67) % 190);
    c[4 * v + 1] = static_cast<uint8_t>(60 + (r * 131) % 190);
    c[4 * v + 2] = static_cast<uint8_t>(60 + (r * 29) % 190);
    c[4 * v + 3] = 255;
  }
  return c;
}

TEST(FaceGolden, ProceduralHeadFront) {
  render::DrawOptions o;
  check(make_procedural_head(), o, "procedural_front");
}

TEST(FaceGolden, ProceduralHeadRegionsThreeQuarter) {
  const FaceModel f = make_procedural_head();
  const auto colors = region_colors(f);
  render::DrawOptions o;
  o.camera.view = render::View::kThreeQuarter;
  o.vertex_colors = colors;
  check(f, o, "procedural_regions_tq");
}

TEST(FaceGolden, DefaultHeadFront) {
  auto f = load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  render::DrawOptions o;
  check(f.value(), o, "default_front");
}

TEST(FaceGolden, DefaultHeadSide) {
  auto f = load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  render::DrawOptions o;
  o.camera.view = render::View::kSide;
  check(f.value(), o, "default_side");
}

}  // namespace
}  // namespace m4face::face
