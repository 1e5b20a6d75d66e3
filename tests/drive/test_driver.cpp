#include "m4face/drive/driver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "alloc_counter.h"
#include "engine_fixture.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/timing.h"

namespace m4face::drive {
namespace {

using testing::procedural;

int32_t fp_vertex(const face::FaceModel& f, const char* name) {
  return f.feature_point(name)->vertex;
}

TEST(Driver, NeutralFrameGivesTheNeutralFace) {
  auto& s = procedural();
  ASSERT_TRUE(s.driver);
  std::vector<float> pos(s.face.positions.size()), nrm(pos.size());
  s.driver->reset();
  s.driver->apply(codec::FapFrame{}, pos, nrm);
  for (size_t i = 0; i < pos.size(); ++i) ASSERT_NEAR(pos[i], s.face.positions[i], 1e-4) << i;
}

TEST(Driver, HoldsAndResets) {
  auto& s = procedural();
  ASSERT_TRUE(s.driver);
  std::vector<float> pos(s.face.positions.size());
  const int32_t v = fp_vertex(s.face, "2.2");
  const double y0 = s.face.positions[v * 3 + 1];
  s.driver->reset();
  codec::FapFrame f;
  f.set(4, 200);  // lower_t_midlip: 2.2 down by 200 MNS
  s.driver->apply(f, pos, {});
  EXPECT_NEAR(pos[v * 3 + 1], y0 - 200 * s.face.fapus.mns, 1e-3);
  s.driver->apply(codec::FapFrame{}, pos, {});  // held
  EXPECT_NEAR(pos[v * 3 + 1], y0 - 200 * s.face.fapus.mns, 1e-3);
  s.driver->reset();
  s.driver->apply(codec::FapFrame{}, pos, {});
  EXPECT_NEAR(pos[v * 3 + 1], y0, 1e-4);
}

TEST(Driver, VisemeMovesTheJawAndLowLevelFapsAddOnTop) {
  auto& s = procedural();
  ASSERT_TRUE(s.driver);
  std::vector<float> pos(s.face.positions.size());
  s.driver->reset();
  codec::FapFrame f;
  f.mask[0] = codec::FapMask::kPresent;
  f.viseme = {10, 0, 63, false};  // aa
  s.driver->apply(f, pos, {});
  const double jaw = s.driver->rigid().jaw_open;
  EXPECT_NEAR(jaw, HighLevelTable::standard().visemes[10].get(3) * s.face.fapus.mns, 1e-9);
  f.set(3, 100);
  s.driver->apply(f, pos, {});
  EXPECT_NEAR(s.driver->rigid().jaw_open, jaw + 100 * s.face.fapus.mns, 1e-9);
  s.driver->reset();
}

TEST(Driver, PerFrameApplyAllocatesNothing) {
  auto& s = procedural();
  ASSERT_TRUE(s.driver);
  std::vector<float> pos(s.face.positions.size()), nrm(pos.size());
  codec::FapFrame f;
  f.set(3, 300);
  f.set(48, 20000);
  f.set(19, 500);
  f.set(23, 10000);
  f.set(6, 100);
  f.mask[0] = codec::FapMask::kPresent;
  f.viseme = {4, 7, 30, false};
  s.driver->apply(f, pos, nrm);  // warm-up (first warnings, if any)
  const long before = alloc_counter::allocations();
  for (int i = 0; i < 50; ++i) {
    f.set(3, 10 * i);
    s.driver->apply(f, pos, nrm);
  }
  EXPECT_EQ(alloc_counter::allocations() - before, 0);
  s.driver->reset();
}

// The corrective shapes stand for the FAPs' own motion (Deformer::apply): extra motion
// added on top (the muscle driver's) is not weighed, so a pose of extra motion alone is
// the one the driver without corrective shapes gives. (Weighed by the sum, the shapes
// were added to muscle poses they were not made for: muscle anger at x2 folded 2 skin
// triangles on the default head.)
TEST(Driver, CorrectiveShapesAreWeighedByTheFapsAloneNotByExtraMotion) {
  const face::FaceModel f = face::make_procedural_head();
  DriverSettings with, without;
  with.correctives = true;
  without.correctives = false;
  auto a = Driver::create(f, with);
  auto b = Driver::create(f, without);
  ASSERT_TRUE(a.ok() && b.ok());
  std::vector<float> pa(f.positions.size()), pb(pa.size());
  auto worst = [&] {
    double w = 0;
    for (size_t i = 0; i < pa.size(); ++i) w = std::max(w, double(std::abs(pa[i] - pb[i])));
    return w;
  };
  // stretch_l_cornerlip_o at 0.7 of its range: the shape of 8.3's x adds its part.
  FapValues v;
  v.at(53) = 0.7 * standard_range(53);
  (*a)->apply(v, pa, {});
  (*b)->apply(v, pb, {});
  EXPECT_GT(worst(), 1e-3 * f.fapus.mw) << "no corrective shape acts: the test tests nothing";
  // The same control-point motion as extra motion, no FAP: nothing corrective is added.
  const std::vector<double> extra((*a)->displacements().begin(), (*a)->displacements().end());
  (*a)->apply(FapValues{}, extra, 0.0, pa, {});
  (*b)->apply(FapValues{}, extra, 0.0, pb, {});
  EXPECT_EQ(worst(), 0.0);
}

TEST(Driver, MissingPartIsIgnoredWithOneWarning) {
  face::FaceModel f = face::make_procedural_head();
  for (face::Part& p : f.parts)
    if (p.kind == face::PartKind::kTongue) p.kind = face::PartKind::kOther;
  std::vector<std::string> warnings;
  DriverSettings settings;
  settings.warn = [&](const std::string& w) { warnings.push_back(w); };
  auto d = Driver::create(f, settings);
  ASSERT_TRUE(d.ok()) << d.error().to_string();
  std::vector<float> pos(f.positions.size());
  codec::FapFrame frame;
  frame.set(44, 300);
  frame.set(4, 100);
  for (int i = 0; i < 5; ++i) (*d)->apply(frame, pos, {});
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "FAP 44 raise_tongue_tip ignored: the face has no tongue part");
  // Unidirectional negatives: one warning as well.
  frame.set(3, -100);
  for (int i = 0; i < 3; ++i) (*d)->apply(frame, pos, {});
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[1].find("FAP 3 open_jaw is unidirectional"), std::string::npos);
  EXPECT_EQ((*d)->rigid().jaw_open, 0);
}

TEST(Driver, PlaysEverySampleThroughTheSampler) {
  const std::filesystem::path dir = std::filesystem::path(M4FACE_SHARED_DIR) / "samples";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no " << dir;
  auto& s = procedural();
  ASSERT_TRUE(s.driver);
  std::vector<float> pos(s.face.positions.size());
  int files = 0;
  for (const auto& sub : std::filesystem::recursive_directory_iterator(dir)) {
    if (sub.path().extension() != ".fap") continue;
    auto stream = codec::open_fap_stream(sub.path().string());
    ASSERT_TRUE(stream.ok()) << stream.error().to_string();
    FapSampler sampler(**stream);
    FapValues v;
    int frames = 0;
    for (int k = 0;; ++k) {
      auto r = sampler.sample(k / 30.0, v);  // resampled to 30 fps
      ASSERT_TRUE(r.ok()) << r.error().to_string();
      if (!*r) break;
      s.driver->apply(v, pos, {});
      for (float x : pos) ASSERT_TRUE(std::isfinite(x)) << sub.path();
      ++frames;
    }
    const double duration = sampler.end_time();
    EXPECT_NEAR(frames, std::ceil(duration * 30 - 1e-6), 1.0) << sub.path();
    ++files;
  }
  EXPECT_GE(files, 1);
}

}  // namespace
}  // namespace m4face::drive
