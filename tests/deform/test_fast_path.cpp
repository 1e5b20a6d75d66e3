// The fast path's sparse frames: it skips the DFFD sums of regions none of whose control
// points moved and recomputes only the normals whose sources moved (regions, neck fade,
// pupils, transform classes apart), turning the others' neutral normals. One deformer
// runs a sequence of frames where one region moves, then another, then none, then single
// rigid motions, and must match the scalar reference every frame, positions and normals.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>

#include "../sanitizer_build.h"
#include "m4face/face/face_loader.h"
#include "simd.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

using face::Region;

struct SparseFrame {
  std::string what;
  std::vector<double> disp;
  RigidMotion rigid;
};

// Frames for `f` and `d`: still; each region's active points alone (random, within
// `amp`), with a still frame after every second one; single rigid motions; all at once.
std::vector<SparseFrame> sparse_frames(const face::FaceModel& f, const ControlPointDesign& d,
                                       double amp) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-amp, amp);
  const std::vector<double> zero(3 * d.points.size(), 0.0);
  std::vector<SparseFrame> frames{{"still", zero, {}}};
  std::set<Region> regions;
  for (const ControlPoint& cp : d.points) {
    if (cp.role == CpRole::kActive) regions.insert(cp.region);
  }
  int n = 0;
  for (Region r : regions) {
    SparseFrame fr{std::string("only ") + std::string(face::region_name(r)), zero, {}};
    for (size_t c = 0; c < d.points.size(); ++c) {
      if (d.points[c].role != CpRole::kActive || d.points[c].region != r) continue;
      for (size_t k = 0; k < 3; ++k) fr.disp[3 * c + k] = u(rng);
    }
    frames.push_back(fr);
    if (++n % 2 == 0) frames.push_back({"still again", zero, {}});
  }
  const double unit = f.fapus.mns * 1024;
  RigidMotion m;
  m.head_yaw = 0.3;
  frames.push_back({"head yaw", zero, m});
  m = {};
  m.eye_yaw = {0.2, 0};
  frames.push_back({"left eye yaw", zero, m});
  m = {};
  m.pupil_scale = {1, 1.4};
  frames.push_back({"right pupil", zero, m});
  m = {};
  m.jaw_open = 0.5 * unit;
  frames.push_back({"jaw", zero, m});
  m = {};
  m.upper_lid_close = {0.3 * unit, 0};
  frames.push_back({"left upper lid", zero, m});
  frames.push_back({"still at the end", zero, {}});
  m.head_pitch = -0.2;
  m.eye_pitch = {0.1, -0.1};
  m.pupil_scale = {0.7, 1.2};
  m.jaw_open = 0.3 * unit;
  frames.push_back({"everything", test::random_displacements(d, amp, rng), m});
  return frames;
}

void expect_sequence_matches(const face::FaceModel& f, const ControlPointDesign& d, double amp,
                             bool guard, double tol);

// Without the fold guard the two paths agree to float rounding. With it, where its
// untangler runs (a nonconvex solve whose steps and stops are decisions), float and double
// input, or coefficients that differ in their last bits, can end in nearby but different
// shapes: a looser bound there (1e-3 of the head, 0.05 on normals; seen: 3e-5 and 0.02).
void expect_sequence_matches(const face::FaceModel& f, const ControlPointDesign& d, double amp) {
  for (bool guard : {false, true}) {
    SCOPED_TRACE(guard ? "fold guard on" : "fold guard off");
    expect_sequence_matches(f, d, amp, guard, (guard ? 1e-3 : 1e-5) * test::head_size(f));
  }
}

void expect_sequence_matches(const face::FaceModel& f, const ControlPointDesign& d, double amp,
                             bool guard, double tol) {
  auto fast =
      test::make_deformer(f, d, test::settings([&](DeformSettings& s) { s.fold_guard = guard; }));
  auto ref = test::make_deformer(f, d, test::settings([&](DeformSettings& s) {
                                   s.scalar_reference = true;
                                   s.fold_guard = guard;
                                 }));
  ASSERT_NE(fast, nullptr);
  ASSERT_NE(ref, nullptr);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // The fast path's buffers are reused from frame to frame, and poisoned before each, so
  // an entry it skipped writing shows.
  std::vector<float> p1(f.positions.size()), n1(p1.size()), p2(p1.size()), n2(p1.size());
  for (const SparseFrame& fr : sparse_frames(f, d, amp)) {
    std::fill(p1.begin(), p1.end(), nan);
    std::fill(n1.begin(), n1.end(), nan);
    fast->apply(fr.disp, fr.rigid, p1, n1);
    ref->apply(fr.disp, fr.rigid, p2, n2);
    for (size_t i = 0; i < p1.size(); ++i) {
      ASSERT_NEAR(p1[i], p2[i], tol) << fr.what << ", coordinate " << i;
      // Float normals: the default head's commissure triangles are under a millimetre at
      // coordinates near 1.5 m, so single precision leaves about 1e-3 in their normals.
      ASSERT_NEAR(n1[i], n2[i], guard ? 5e-2 : 2e-3) << fr.what << ", normal coordinate " << i;
    }
    if (fr.what.starts_with("still")) {
      for (size_t i = 0; i < p1.size(); ++i)
        ASSERT_EQ(p1[i], f.positions[i]) << fr.what << ", coordinate " << i;
    }
  }
}

TEST(FastPath, SparseFramesMatchTheReferenceOnTheProceduralHead) {
  const face::FaceModel& f = test::procedural_head();
  expect_sequence_matches(f, test::procedural_design(), 300 * f.fapus.mns);
}

TEST(FastPath, SparseFramesMatchTheReferenceOnTheDefaultHead) {
  auto f = face::load_default_face();
  if (!f.ok() && f.error().kind == ErrorKind::kMissing &&
      f.error().message.find("not built") != std::string::npos) {
    GTEST_SKIP() << f.error().to_string();
  }
  ASSERT_TRUE(f.ok()) << f.error().to_string();
  auto d = design_control_points(f.value());
  ASSERT_TRUE(d.ok()) << d.error().to_string();
  expect_sequence_matches(f.value(), d.value(), 300 * f->fapus.mns);
}

// Motion carried through passive points moves the neighbouring region's vertices and
// normals even though none of that region's own active points moved.
TEST(FastPath, MotionCarriedByPassivePointsIsNotSkipped) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  auto fast = test::make_deformer(f, d);
  auto ref = test::make_deformer(
      f, d, test::settings([](DeformSettings& s) { s.scalar_reference = true; }));
  ASSERT_NE(fast, nullptr);
  ASSERT_NE(ref, nullptr);
  int carried = 0, passive = 0;
  // One frame per passive point, moving its driver region's active points; in the
  // sanitizer build (tests/sanitizer_build.h) every 4th passive point: each frame runs the
  // same fast and reference sums and the same comparison, the frames differing only in
  // which region's points moved and which region is watched.
  const int stride = normal_or_sanitized(1, 4);
  for (const ControlPoint& driver : d.points) {
    if (driver.role != CpRole::kPassive || passive++ % stride != 0) continue;
    std::vector<double> disp(3 * d.points.size(), 0.0);
    for (size_t c = 0; c < d.points.size(); ++c) {
      if (d.points[c].role == CpRole::kActive && d.points[c].region == driver.driver) {
        disp[3 * c] = 0.2 * f.fapus.mw * 1024;
        disp[3 * c + 1] = 0.2 * f.fapus.mns * 1024;
      }
    }
    std::vector<float> p1(f.positions.size()), n1(p1.size()), p2(p1.size()), n2(p1.size());
    fast->apply(disp, {}, p1, n1);
    ref->apply(disp, {}, p2, n2);
    bool moved_there = false;
    for (size_t v = 0; v < f.vertex_count(); ++v) {
      for (size_t k = 0; k < 3; ++k) {
        ASSERT_NEAR(p1[3 * v + k], p2[3 * v + k], 1e-5 * test::head_size(f))
            << driver.name << " vertex " << v;
        ASSERT_NEAR(n1[3 * v + k], n2[3 * v + k], 1e-3) << driver.name << " vertex " << v;
        if (f.vertex_region[v] == driver.region && p1[3 * v + k] != f.positions[3 * v + k])
          moved_there = true;
      }
    }
    carried += moved_there;
  }
  EXPECT_GT(carried, 0);
}

// A triangle whose corners move with different rigid transforms (here one that joins a
// lower tooth to two forehead vertices) changes the forehead normals when the jaw opens,
// though no forehead point moved.
TEST(FastPath, TrianglesAcrossTransformClassesAreRecomputed) {
  face::FaceModel f = test::procedural_head();
  uint32_t tooth = UINT32_MAX;
  std::vector<uint32_t> brow;
  for (uint32_t v = 0; v < f.vertex_count(); ++v) {
    if (f.vertex_region[v] == Region::kTeethLower && tooth == UINT32_MAX) tooth = v;
    if (f.vertex_region[v] == Region::kForehead && brow.size() < 2) brow.push_back(v);
  }
  ASSERT_NE(tooth, UINT32_MAX);
  ASSERT_EQ(brow.size(), 2u);
  f.triangles.insert(f.triangles.end(), {tooth, brow[0], brow[1]});
  auto d = design_control_points(f);
  ASSERT_TRUE(d.ok()) << d.error().to_string();
  expect_sequence_matches(f, d.value(), 300 * f.fapus.mns);
}

// The hot loops exist as a baseline and an AVX2 build of one body: both must match the
// reference (the baseline is forced by capping the level, whatever this CPU has) and each
// other up to rounding.
TEST(FastPath, BaselineAndAvx2LoopsMatchTheReferenceAndEachOther) {
  struct RestoreCap {
    ~RestoreCap() { set_simd_level_cap(SimdLevel::kAvx2); }
  } restore;
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  std::mt19937 rng(21);
  const std::vector<double> disp = test::random_displacements(d, 200 * f.fapus.mns, rng);
  RigidMotion rigid;
  rigid.head_yaw = 0.2;
  rigid.eye_pitch = {0.1, -0.1};
  rigid.jaw_open = 0.4 * f.fapus.mns * 1024;
  rigid.upper_lid_close = {0.2 * f.fapus.irisd * 1024, 0};
  std::vector<float> pos[2], nrm[2];
  for (SimdLevel level : {SimdLevel::kBaseline, SimdLevel::kAvx2}) {
    set_simd_level_cap(level);
    if (level == SimdLevel::kBaseline) {
      ASSERT_EQ(simd_level(), SimdLevel::kBaseline);
    }
    expect_sequence_matches(f, d, 300 * f.fapus.mns);
    // The loops themselves (the fold guard's nonlinear stage could amplify the last bits
    // in which two deformers' coefficients differ).
    auto fast =
        test::make_deformer(f, d, test::settings([](DeformSettings& s) { s.fold_guard = false; }));
    ASSERT_NE(fast, nullptr);
    const size_t i = static_cast<size_t>(level);
    pos[i].resize(f.positions.size());
    nrm[i].resize(f.positions.size());
    fast->apply(disp, rigid, pos[i], nrm[i]);
  }
  if (simd_level() == SimdLevel::kBaseline)
    GTEST_SKIP() << "this CPU has no AVX2: only the baseline loops ran";
  for (size_t k = 0; k < pos[0].size(); ++k) {
    ASSERT_NEAR(pos[0][k], pos[1][k], 1e-6 * test::head_size(f)) << k;
    ASSERT_NEAR(nrm[0][k], nrm[1][k], 1e-4) << k;
  }
}

}  // namespace
}  // namespace m4face::deform
