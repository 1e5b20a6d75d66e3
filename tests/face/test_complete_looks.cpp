// Golden images of completed faces (complete_face on faces that come as skin alone: the
// procedural head's skin and the coarse ~100-vertex face), neutral and with the mouth open
// (viseme 10 "A:"), front, driven through the FAP driver. M4FACE_UPDATE_GOLDEN=1 rewrites
// the PNGs under tests/face/golden/ instead of comparing; M4FACE_LOOK_DIR=DIR also writes
// 1280x960 pictures there to look at (front and three-quarter). LOOK at them before committing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "../conformance/coarse_face.h"
#include "golden.h"
#include "m4face/codec/fap_frame.h"
#include "m4face/drive/driver.h"
#include "m4face/face/complete.h"
#include "m4face/face/geometry.h"
#include "m4face/face/procedural_head.h"
#include "m4face/face/regions.h"
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"

namespace m4face::face {
namespace {

constexpr int kW = 160, kH = 120;
constexpr int kTolerance = 12;            // per channel, for rasteriser differences
constexpr double kMaxPixelsOver = 0.004;  // fraction of pixels allowed beyond the tolerance

// The face's first part (its skin) alone, as a loader would make it: regions, normals and
// FAPUs; feature points on the other parts become positions only.
FaceModel skin_alone(const FaceModel& f) {
  FaceModel out;
  out.name = f.name + " skin";
  out.unit_mm = f.unit_mm;
  const Part& skin = f.parts[0];
  const size_t nv = skin.vertex_count;
  out.positions.assign(f.positions.begin(), f.positions.begin() + static_cast<long>(3 * nv));
  out.triangles.assign(
      f.triangles.begin() + static_cast<long>(3 * skin.first_triangle),
      f.triangles.begin() + static_cast<long>(3 * (skin.first_triangle + skin.triangle_count)));
  out.parts.push_back(skin);
  out.feature_points = f.feature_points;
  for (FeaturePoint& p : out.feature_points)
    if (p.vertex >= static_cast<int32_t>(nv)) p.vertex = -1;
  return out;
}

FaceModel made_whole(FaceModel f) {
  const size_t nv = f.vertex_count();
  f.vertex_part.assign(nv, 0);
  if (f.colors.size() != 4 * nv) f.colors.assign(4 * nv, 1.0f);
  f.uvs.assign(2 * nv, 0.0f);
  f.parts.resize(1);
  f.parts[0].first_vertex = 0;
  f.parts[0].first_triangle = 0;
  f.parts[0].vertex_count = static_cast<uint32_t>(nv);
  f.parts[0].triangle_count = static_cast<uint32_t>(f.triangle_count());
  update_feature_point_positions(f);
  compute_normals(f);
  EXPECT_TRUE(compute_regions(f).ok());
  auto fapus = fapu::compute_fapus(feature_point_set(f));
  EXPECT_TRUE(fapus.ok());
  if (fapus.ok()) f.fapus = fapus.value();
  return f;
}

struct Case {
  const char* name;
  bool coarse;
  int viseme;  // 0: neutral
};

class CompletedLooks : public ::testing::TestWithParam<Case> {};

TEST_P(CompletedLooks, MatchesGolden) {
  const Case c = GetParam();
  FaceModel f;
  if (c.coarse) {
    FaceModel k = conformance::testing::coarse_head(100);
    f = made_whole(std::move(k));
  } else {
    const FaceModel head = make_procedural_head();
    FaceModel s = skin_alone(head);
    s.colors.assign(head.colors.begin(),
                    head.colors.begin() + static_cast<long>(4 * s.vertex_count()));
    f = made_whole(std::move(s));
  }
  auto added = complete_face(f);
  ASSERT_TRUE(added.ok()) << added.error().to_string();
  ASSERT_EQ(added->size(), 6u);  // eyes, teeth, tongue, cavity
  auto driver = drive::Driver::create(f);
  ASSERT_TRUE(driver.ok()) << driver.error().to_string();
  codec::FapFrame frame;
  if (c.viseme > 0) {
    frame.mask[0] = codec::FapMask::kPresent;
    frame.viseme.select1 = c.viseme;
    frame.viseme.select2 = c.viseme;
    frame.viseme.blend = 63;
  }
  std::vector<float> positions(f.positions.size());
  (*driver)->apply(frame, positions, {});
  render::DrawOptions o;
  if (const char* dir = std::getenv("M4FACE_LOOK_DIR")) {
    for (auto [view, suffix] :
         {std::pair{render::View::kFront, ""}, std::pair{render::View::kThreeQuarter, "_tq"}}) {
      render::DrawOptions look;
      look.camera.view = view;
      auto big = render::render_still(f, positions, look, 1280, 960);
      if (big.ok()) {
        ASSERT_TRUE(render::write_png(std::string(dir) + "/completed_" + c.name + suffix + ".png",
                                      big.value())
                        .ok());
      }
    }
  }
  auto img = render::render_still(f, positions, o, kW, kH);
  if (!img.ok()) GTEST_SKIP() << "no headless GL: " << img.error().to_string();
  test::expect_matches_golden(img.value(), std::string("completed_") + c.name, kTolerance,
                              kMaxPixelsOver);
}

INSTANTIATE_TEST_SUITE_P(Faces, CompletedLooks,
                         ::testing::Values(Case{"procedural_neutral", false, 0},
                                           Case{"procedural_viseme_aa", false, 10},
                                           Case{"coarse_neutral", true, 0},
                                           Case{"coarse_viseme_aa", true, 10}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

}  // namespace
}  // namespace m4face::face
