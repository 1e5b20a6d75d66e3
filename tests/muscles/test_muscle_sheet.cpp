// The contact sheet: the six built-in expressions by muscles (top row, the paper's
// control-point mode) beside the same expressions from FAP 2 at full intensity (bottom
// row), on the default head, written to M4FACE_SHEET_PATH in the build folder for a
// person to look at. The test checks that every picture was drawn and that each muscle
// expression visibly differs from neutral.
#include <gtest/gtest.h>

#include "m4face/drive/high_level.h"
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"
#include "muscle_fixture.h"

namespace m4face::drive {
namespace {

using testing::MuscleFace;

TEST(MuscleSheet, SixExpressionsByMusclesAndByFap2) {
  M4FACE_NEED_DEFAULT_HEAD(h);
  constexpr int kW = 360, kH = 400;
  const MuscleExpressions& ex = builtin_expressions();
  const size_t n = ex.expressions.size();
  render::Image sheet(static_cast<int>(n) * kW, 2 * kH);
  render::DrawOptions opt;
  // Frame the face: the box between the chin and the brows' hairline.
  render::Box box;
  const auto* chin = h->face.feature_point("2.1");
  const auto* hair = h->face.feature_point("11.1");
  const auto* l = h->face.feature_point("10.9");
  const auto* r = h->face.feature_point("10.10");
  box.min = {static_cast<float>(r->position.x), static_cast<float>(chin->position.y),
             static_cast<float>(l->position.z)};
  box.max = {static_cast<float>(l->position.x), static_cast<float>(hair->position.y),
             static_cast<float>(chin->position.z)};
  opt.camera.frame = box;
  opt.camera.zoom = 1.0f;
  auto neutral = render::render_still(h->face, {}, opt, kW, kH);
  ASSERT_TRUE(neutral.ok()) << neutral.error().to_string();
  DriverSettings ds;  // the muscle drivers' coefficients and shapes, read back
  ds.deform.cache_dir = shared_test_cache_dir();
  auto created = Driver::create(h->face, ds);
  ASSERT_TRUE(created.ok()) << created.error().to_string();
  std::unique_ptr<Driver> fap = std::move(*created);
  for (size_t i = 0; i < n; ++i) {
    const MuscleExpression& e = ex.expressions[i];
    std::vector<double> c = h->zero();
    ASSERT_TRUE(add_muscle_expression(h->set, e, 1, c).ok());
    std::vector<float> pos(h->face.positions.size());
    h->cp->apply(c, FapValues{}, pos, {});
    FapValues v;
    codec::Expression x;
    x.select1 = fap_expression_number(e.name);
    x.intensity1 = 63;
    add_expression(HighLevelTable::standard(), x, v);
    std::vector<float> fpos(pos.size());
    fap->apply(v, fpos, {});
    for (int row = 0; row < 2; ++row) {
      auto img = render::render_still(h->face, row == 0 ? pos : fpos, opt, kW, kH);
      ASSERT_TRUE(img.ok()) << img.error().to_string();
      if (row == 0) {
        const render::ImageDiff d = render::compare_images(*img, *neutral, 8);
        EXPECT_GT(d.pixels_over, 200) << e.name << " by muscles looks like neutral";
      }
      for (int y = 0; y < kH; ++y)
        std::copy_n(img->pixel(0, y), kW * 4,
                    &sheet.rgba[(static_cast<size_t>(row * kH + y) * sheet.width + i * kW) * 4]);
    }
  }
  ASSERT_TRUE(render::write_png(M4FACE_SHEET_PATH, sheet).ok());
  std::printf("contact sheet: %s (top: muscles; bottom: FAP 2; %s)\n", M4FACE_SHEET_PATH,
              "happiness, anger, surprise, sadness, fear, disgust");
}

}  // namespace
}  // namespace m4face::drive
