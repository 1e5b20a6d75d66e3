// Spoken text on the default head, through the driver and the deformation engine: the lips
// meet on p, b and m (inner-lip feature points 2.2 and 2.3), open vowels open the jaw, and
// the first and last frames are the neutral face.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"
#include "m4face/speech/animation.h"
#include "m4face/speech/espeak_synth.h"

namespace m4face::speech {
namespace {

class SpokenOnDefaultHead : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto f = face::load_default_face();
    ASSERT_TRUE(f.ok()) << f.error().to_string();
    face_ = new face::FaceModel(std::move(*f));
    drive::DriverSettings ds;
    ds.deform.cache_dir = deform::cache_dir_next_to(*face_);
    auto d = drive::Driver::create(*face_, ds);
    ASSERT_TRUE(d.ok()) << d.error().to_string();
    driver_ = d->release();
  }
  static void TearDownTestSuite() {
    delete driver_;
    delete face_;
  }

  // Positions of the face for one frame.
  std::vector<float> pose(const codec::FapFrame& frame) {
    std::vector<float> p(face_->positions.size());
    drive::FapValues v;
    for (int f = 3; f <= 68; ++f)
      if (frame.has(f)) v.at(f) = frame.get(f);
    driver_->apply(v, p, {});
    return p;
  }
  // Distance of two feature points in millimetres.
  double distance_mm(const std::vector<float>& p, const char* a, const char* b) const {
    const int va = face_->feature_point(a)->vertex, vb = face_->feature_point(b)->vertex;
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = p[3 * static_cast<size_t>(va) + k] - p[3 * static_cast<size_t>(vb) + k];
      d2 += d * d;
    }
    return std::sqrt(d2) * face_->unit_mm;
  }
  double y_mm(const std::vector<float>& p, const char* a) const {
    return p[3 * static_cast<size_t>(face_->feature_point(a)->vertex) + 1] * face_->unit_mm;
  }

  static face::FaceModel* face_;
  static drive::Driver* driver_;
};
face::FaceModel* SpokenOnDefaultHead::face_ = nullptr;
drive::Driver* SpokenOnDefaultHead::driver_ = nullptr;

TEST_F(SpokenOnDefaultHead, BilabialsCloseTheLipsAndOpenVowelsOpenTheJaw) {
  auto sp = synthesize("Bob bought a big map. Papa, mama, I am a palm.");
  ASSERT_TRUE(sp.ok()) << sp.error().to_string();
  AnimationSettings a;
  a.alive = false;
  auto frames = animate(sp->phonemes, sp->duration_s(), a);
  ASSERT_TRUE(frames.ok());
  const std::vector<float> neutral = face_->positions;
  const double neutral_gap = distance_mm(neutral, "2.2", "2.3");
  const double neutral_chin = y_mm(neutral, "2.1");
  int bilabials = 0, open_vowels = 0;
  double worst_closure = 0, least_opening = 1e9;
  for (const PhonemeSegment& p : sp->phonemes) {
    const double t = 0.5 * (p.start_s + p.end_s);
    const auto k = static_cast<size_t>(std::lround(t * a.fps));
    if (k >= frames->size()) continue;
    const std::vector<float> pos = pose((*frames)[k]);
    const double gap = distance_mm(pos, "2.2", "2.3");
    if (p.visemes.first == 1) {
      ++bilabials;
      worst_closure = std::max(worst_closure, gap);
      // Met: the inner lips within 1 mm (the neutral mouth of the default head is closed:
      // the gap at rest is printed for reference).
      EXPECT_LT(gap, 1.0) << p.phoneme << " at " << t << " s (neutral gap " << neutral_gap
                          << " mm)";
    }
    if (p.visemes.first == 10 && p.end_s - p.start_s > 0.08) {
      ++open_vowels;
      least_opening = std::min(least_opening, gap);
      EXPECT_GT(gap, neutral_gap + 4.0) << p.phoneme << " at " << t << " s";
      EXPECT_LT(y_mm(pos, "2.1"), neutral_chin - 3.0) << p.phoneme << " at " << t << " s";
    }
  }
  std::printf(
      "inner lips 2.2-2.3: %.2f mm at rest, at most %.2f mm on %d bilabials, at least "
      "%.2f mm on %d open vowels\n",
      neutral_gap, worst_closure, bilabials, least_opening, open_vowels);
  EXPECT_GE(bilabials, 12);
  EXPECT_GE(open_vowels, 4);
}

TEST_F(SpokenOnDefaultHead, FirstAndLastFramesAreTheNeutralFace) {
  auto sp = synthesize("Hello there, how are you?");
  ASSERT_TRUE(sp.ok());
  AnimationSettings a;  // alive, and with an expression: both ease in and out
  a.expression = 1;
  a.expression_weight = 0.6;
  auto frames = animate(sp->phonemes, sp->duration_s(), a);
  ASSERT_TRUE(frames.ok());
  for (const codec::FapFrame* f : {&frames->front(), &frames->back()}) {
    const std::vector<float> pos = pose(*f);
    double worst = 0;
    for (size_t i = 0; i < pos.size(); ++i)
      worst = std::max(worst, static_cast<double>(std::abs(pos[i] - face_->positions[i])));
    EXPECT_LT(worst * face_->unit_mm, 1e-3);
  }
}

}  // namespace
}  // namespace m4face::speech
