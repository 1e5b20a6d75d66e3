// Golden images of the default head as a user sees it (the talking-head camera, small
// pictures): neutral, an open-mouth viseme and three expressions, front and three-quarter,
// driven through the FAP driver. M4FACE_UPDATE_GOLDEN=1 rewrites the PNGs under
// tests/face/golden/ instead of comparing; M4FACE_LOOK_DIR=DIR also writes 1280x960 pictures
// there to look at (front, three-quarter and side). LOOK at them before committing.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <span>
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
  int expression;  // FAP 2 select1 at full intensity (1 joy, 3 anger, 6 surprise), 0: none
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
    // Full intensity: the standard's expression is expr1 * intensity1 / 63 + expr2 *
    // intensity2 / 63 (spec §4.3), so the same expression in both selects at 63 is twice
    // it (as these pictures were drawn until issue 16's third look: anger's crease over the
    // nose, joy's mouth too wide and folded at the corners, surprise's brows thin arcs
    // were partly the doubling's).
    frame.mask[1] = codec::FapMask::kPresent;
    frame.expression.select1 = pose.expression;
    frame.expression.intensity1 = 63;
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

// The default head at viseme 10 ("A:", the open vowel of "car") at full blend.
void open_mouth(const FaceModel& f, std::vector<float>& positions) {
  auto driver = drive::Driver::create(f);
  ASSERT_TRUE(driver.ok()) << driver.error().to_string();
  codec::FapFrame frame;
  frame.mask[0] = codec::FapMask::kPresent;
  frame.viseme.select1 = frame.viseme.select2 = 10;
  frame.viseme.blend = 63;
  positions.assign(f.positions.size(), 0.0f);
  (*driver)->apply(frame, positions, {});
}

// The pixels the tongue shows in, in `view` at 640x480: the frame drawn twice with every
// other part black, the tongue green once and black once; a pixel differs between the two
// where some sample of it sees the tongue and nothing nearer hides it. The other parts'
// colour and shading are the same in both pictures, so they do not change the count, nor
// does the tongue's own shading, as long as it is lit at all.
Result<int> tongue_pixels(const FaceModel& f, std::span<const float> positions, int tongue,
                          render::View view) {
  std::vector<uint8_t> colors(4 * f.vertex_count(), 0);
  for (size_t v = 0; v < f.vertex_count(); ++v) colors[4 * v + 3] = 255;
  render::DrawOptions o;
  o.camera.view = view;
  o.vertex_colors = colors;
  auto without = render::render_still(f, positions, o, 640, 480);
  if (!without.ok()) return without.error();
  for (size_t v = 0; v < f.vertex_count(); ++v)
    if (f.vertex_part[v] == tongue) colors[4 * v + 1] = 255;
  auto with = render::render_still(f, positions, o, 640, 480);
  if (!with.ok()) return with.error();
  int seen = 0;
  for (size_t i = 0; i < with->rgba.size(); i += 4)
    seen += with->rgba[i] != without->rgba[i] || with->rgba[i + 1] != without->rgba[i + 1] ||
            with->rgba[i + 2] != without->rgba[i + 2];
  return seen;
}

// The tongue shows in the open mouth (viseme 10 "A:") in three-quarter view, not only from
// the front (tongue_pixels). Lying 3 mm lower, under the lower teeth's edges, it was hidden
// by the lower lip from the side: the same tongue moved 3 mm down must count fewer than
// the bound, so that the test tells the two apart. Seen: 493 front and 31 three-quarter,
// 234 and 0 moved down; the bounds, 400 and 20, lie between.
TEST(FaceLooksTongue, ShowsInTheOpenMouthInThreeQuarterView) {
  auto f = load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  std::vector<float> positions;
  ASSERT_NO_FATAL_FAILURE(open_mouth(*f, positions));
  const int tongue = f->find_part(PartKind::kTongue);
  ASSERT_GE(tongue, 0);
  std::vector<float> sunk = positions;
  for (size_t v = 0; v < f->vertex_count(); ++v)
    if (f->vertex_part[v] == tongue) sunk[3 * v + 1] -= static_cast<float>(3 / f->unit_mm);
  for (auto [view, at_least] :
       {std::pair{render::View::kFront, 400}, std::pair{render::View::kThreeQuarter, 20}}) {
    const char* name = view == render::View::kFront ? "front" : "three-quarter";
    auto seen = tongue_pixels(*f, positions, tongue, view);
    if (!seen.ok()) GTEST_SKIP() << "no headless GL: " << seen.error().to_string();
    auto seen_sunk = tongue_pixels(*f, sunk, tongue, view);
    ASSERT_TRUE(seen_sunk.ok()) << seen_sunk.error().to_string();
    EXPECT_GE(*seen, at_least) << name;
    EXPECT_LT(*seen_sunk, at_least) << name << ": the measure no longer tells a sunk tongue";
    std::cout << name << " tongue pixels: " << *seen << ", 3 mm lower: " << *seen_sunk << "\n";
  }
}

// The lower incisors show over the lower lip in the open mouth (viseme 10 "A:"): drawn with
// the lower teeth's near half (x > 0, the side the three-quarter camera is on) green, the
// far half blue and everything else black, both halves are seen from the front, and in
// three-quarter view the far half and the near half's front teeth (the near lower lip,
// whose rim rises toward the corner, hides the rest: measured 288 + 292 front, 76 + 351
// three-quarter; 139 + 142 and 15 + 385 before viseme aa dropped the lower lip's sides off
// the teeth, when the near bound was 10). (With their edges 0.8 mm under the slit, level
// with the lower lip's rim when the jaw opened, the front showed only the canines.)
TEST(FaceLooksTeeth, LowerIncisorsShowInTheOpenMouth) {
  auto f = load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  std::vector<float> positions;
  ASSERT_NO_FATAL_FAILURE(open_mouth(*f, positions));
  const int lower = f->find_part(PartKind::kTeethLower);
  ASSERT_GE(lower, 0);
  std::vector<uint8_t> colors(4 * f->vertex_count(), 0);
  for (size_t v = 0; v < f->vertex_count(); ++v) {
    const bool teeth = f->vertex_part[v] == lower;
    colors[4 * v + 1] = teeth && f->positions[3 * v] > 0 ? 255 : 0;
    colors[4 * v + 2] = teeth && f->positions[3 * v] <= 0 ? 255 : 0;
    colors[4 * v + 3] = 255;
  }
  struct Want {
    render::View view;
    int near, far;
  };
  for (const Want w :
       {Want{render::View::kFront, 200, 200}, Want{render::View::kThreeQuarter, 50, 250}}) {
    render::DrawOptions o;
    o.camera.view = w.view;
    o.vertex_colors = colors;
    auto img = render::render_still(*f, positions, o, 640, 480);
    if (!img.ok()) GTEST_SKIP() << "no headless GL: " << img.error().to_string();
    int near = 0, far = 0;
    for (size_t i = 0; i < img->rgba.size(); i += 4) {
      const int r = img->rgba[i], g = img->rgba[i + 1], b = img->rgba[i + 2];
      near += g > 60 && g > 2 * r + 20 && g > 2 * b + 20;
      far += b > 60 && b > 2 * r + 20 && b > 2 * g + 20;
    }
    const char* name = w.view == render::View::kFront ? "front" : "three-quarter";
    EXPECT_GE(near, w.near) << name;
    EXPECT_GE(far, w.far) << name;
    std::cout << name << " lower teeth pixels: near half " << near << ", far half " << far << "\n";
  }
}

// The brows raised alike along their length (surprise: FAP 31-36 at 280, 280, 260 ENS) rise
// alike along their length: every column of each brow ribbon between its middle and its
// outer end (UV u from 0.5 to 1, about 4.3/4.4 to 4.5/4.6) rises on average at least 0.85 of
// the lesser of its two points' rise. Seen on the default head, left brow: 0.76 at u = 0.8
// (9.5 mm against 4.5's 12.6 mm: the tail drooping under its own outer point, the
// forehead's fixed border points pulling the skin between the brow points) before the brow
// lines' dependent points; 0.90 at u = 0.7 after.
TEST(FaceLooksBrows, RaisedBrowsRiseAlikeToTheirOuterEnds) {
  auto f = load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  auto driver = drive::Driver::create(*f);
  ASSERT_TRUE(driver.ok()) << driver.error().to_string();
  int brows = -1;
  for (size_t i = 0; i < f->parts.size(); ++i)
    if (f->parts[i].name == "eyebrows") brows = static_cast<int>(i);
  ASSERT_GE(brows, 0);
  codec::FapFrame frame;
  frame.mask[1] = codec::FapMask::kPresent;
  frame.expression.select1 = 6;  // surprise
  frame.expression.intensity1 = 63;
  std::vector<float> pos(f->positions.size());
  (*driver)->apply(frame, pos, {});
  const auto rise = [&](size_t v) {
    return (pos[3 * v + 1] - f->positions[3 * v + 1]) * f->unit_mm;
  };
  const auto fp_rise = [&](const char* name) {
    return rise(static_cast<size_t>(f->feature_point(name)->vertex));
  };
  for (int side = 0; side < 2; ++side) {
    const double least = side == 0 ? std::min(fp_rise("4.3"), fp_rise("4.5"))
                                   : std::min(fp_rise("4.4"), fp_rise("4.6"));
    ASSERT_GT(least, 5.0) << "surprise no longer raises the brows";
    constexpr int kColumns = 10;
    std::array<double, kColumns + 1> sum{};
    std::array<int, kColumns + 1> count{};
    for (size_t v = 0; v < f->vertex_count(); ++v) {
      if (f->vertex_part[v] != brows || (f->positions[3 * v] > 0) != (side == 0)) continue;
      const auto c = static_cast<size_t>(std::lround(f->uvs[2 * v] * kColumns));
      sum[c] += rise(v);
      ++count[c];
    }
    for (size_t c = kColumns / 2; c <= kColumns; ++c) {
      ASSERT_GT(count[c], 0);
      const double ratio = sum[c] / count[c] / least;
      EXPECT_GE(ratio, 0.85) << (side == 0 ? "left" : "right")
                             << " brow at u = " << static_cast<double>(c) / kColumns;
    }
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
