// Golden images of the default head as a user sees it (the talking-head camera, small
// pictures): neutral, an open-mouth viseme and three expressions, front and three-quarter,
// driven through the FAP driver. M4FACE_UPDATE_GOLDEN=1 rewrites the PNGs under
// tests/face/golden/ instead of comparing; M4FACE_LOOK_DIR=DIR also writes 1280x960 pictures
// there to look at (front, three-quarter and side). LOOK at them before committing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "golden.h"
#include "m4face/codec/fap_frame.h"
#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"

namespace m4face::face {
namespace {

constexpr int kW = 160, kH = 120;
constexpr int kTolerance = 12;            // per channel, for rasteriser differences
constexpr double kMaxPixelsOver = 0.004;  // fraction of pixels allowed beyond the tolerance

struct Pose {
  const char* name;
  int viseme;      // FAP 1 select1, 0: none
  int expression;  // FAP 2 select1 (1 joy, 3 anger, 6 surprise), 0: none
};

class FaceLooks : public ::testing::TestWithParam<Pose> {};

TEST_P(FaceLooks, DefaultHeadMatchesGolden) {
  auto f = load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  auto driver = drive::Driver::create(*f);
  ASSERT_TRUE(driver.ok()) << driver.error().to_string();
  codec::FapFrame frame;
  const Pose pose = GetParam();
  if (pose.viseme > 0) {
    frame.mask[0] = codec::FapMask::kPresent;
    frame.viseme.select1 = pose.viseme;
    frame.viseme.select2 = pose.viseme;
    frame.viseme.blend = 63;
  }
  if (pose.expression > 0) {
    frame.mask[1] = codec::FapMask::kPresent;
    frame.expression.select1 = pose.expression;
    frame.expression.intensity1 = 63;
    frame.expression.select2 = pose.expression;
    frame.expression.intensity2 = 63;
  }
  std::vector<float> positions(f->positions.size());
  (*driver)->apply(frame, positions, {});
  if (const char* dir = std::getenv("M4FACE_LOOK_DIR")) {
    for (auto [view, suffix] :
         {std::pair{render::View::kFront, "_front"}, std::pair{render::View::kThreeQuarter, "_tq"},
          std::pair{render::View::kSide, "_side"}}) {
      render::DrawOptions o;
      o.camera.view = view;
      auto big = render::render_still(*f, positions, o, 1280, 960);
      if (big.ok()) {
        ASSERT_TRUE(render::write_png(std::string(dir) + "/looks_" + pose.name + suffix + ".png",
                                      big.value())
                        .ok());
      }
    }
  }
  for (render::View view : {render::View::kFront, render::View::kThreeQuarter}) {
    render::DrawOptions o;
    o.camera.view = view;
    const std::string name =
        std::string("looks_") + pose.name + (view == render::View::kFront ? "_front" : "_tq");
    auto img = render::render_still(*f, positions, o, kW, kH);
    if (!img.ok()) GTEST_SKIP() << "no headless GL: " << img.error().to_string();
    test::expect_matches_golden(img.value(), name, kTolerance, kMaxPixelsOver);
  }
}

// The tongue shows in the open mouth (viseme 10 "A:") in three-quarter view, not only from
// the front: drawn with the tongue green and everything else black, some of its pixels are
// seen (green: not the background, nor a white highlight). (Lying 3 mm under the lower teeth's
// edges, far back, it was hidden by the lower lip from the side.)
TEST(FaceLooksTongue, ShowsInTheOpenMouthInThreeQuarterView) {
  auto f = load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  auto driver = drive::Driver::create(*f);
  ASSERT_TRUE(driver.ok()) << driver.error().to_string();
  codec::FapFrame frame;
  frame.mask[0] = codec::FapMask::kPresent;
  frame.viseme.select1 = frame.viseme.select2 = 10;
  frame.viseme.blend = 63;
  std::vector<float> positions(f->positions.size());
  (*driver)->apply(frame, positions, {});
  const int tongue = f->find_part(PartKind::kTongue);
  ASSERT_GE(tongue, 0);
  std::vector<uint8_t> colors(4 * f->vertex_count(), 0);
  for (size_t v = 0; v < f->vertex_count(); ++v) {
    colors[4 * v + 1] = f->vertex_part[v] == tongue ? 255 : 0;
    colors[4 * v + 3] = 255;
  }
  for (auto [view, at_least] :
       {std::pair{render::View::kFront, 400}, std::pair{render::View::kThreeQuarter, 25}}) {
    render::DrawOptions o;
    o.camera.view = view;
    o.vertex_colors = colors;
    auto img = render::render_still(*f, positions, o, 640, 480);
    if (!img.ok()) GTEST_SKIP() << "no headless GL: " << img.error().to_string();
    int seen = 0;
    for (size_t i = 0; i < img->rgba.size(); i += 4)
      seen += img->rgba[i + 1] > 60 && img->rgba[i + 1] > 2 * img->rgba[i] + 20 &&
              img->rgba[i + 1] > 2 * img->rgba[i + 2] + 20;
    EXPECT_GE(seen, at_least) << (view == render::View::kFront ? "front" : "three-quarter");
    std::cout << "tongue pixels: " << seen << "\n";
  }
}

// Viseme 10 is "A:" (the open vowel of "car").
INSTANTIATE_TEST_SUITE_P(Poses, FaceLooks,
                         ::testing::Values(Pose{"neutral", 0, 0}, Pose{"viseme_aa", 10, 0},
                                           Pose{"joy", 0, 1}, Pose{"anger", 0, 3},
                                           Pose{"surprise", 0, 6}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

}  // namespace
}  // namespace m4face::face
