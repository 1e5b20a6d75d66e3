// The default head (built from the MakeHuman mesh at build time): the design covers it,
// random large motions give finite positions, and the fast path matches the reference.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../sanitizer_build.h"
#include "m4face/face/face_loader.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

TEST(DefaultHead, LargeRandomMotionsStayFiniteAndMatchTheReference) {
  auto f = face::load_default_face();
  if (!f.ok() && f.error().kind == ErrorKind::kMissing &&
      f.error().message.find("not built") != std::string::npos) {
    GTEST_SKIP() << f.error().to_string();
  }
  ASSERT_TRUE(f.ok()) << f.error().to_string();
  auto d = design_control_points(f.value());
  ASSERT_TRUE(d.ok()) << d.error().to_string();
  EXPECT_GE(d->find_active_feature_point(*fapu::feature_point_index("2.2")), 0);
  EXPECT_GE(d->find_active_feature_point(*fapu::feature_point_index("4.3")), 0);
  // The fold guard runs the same scalar code after either path, but its choices (which
  // triangle is squeezed, how far its patch grows) are thresholds, and at these extremes
  // the paths' float and double rounding lands on both sides of them: compared without
  // it, and checked finite with it below.
  auto fast = test::make_deformer(f.value(), d.value(),
                                  test::settings([](DeformSettings& s) { s.fold_guard = false; }));
  auto ref = test::make_deformer(f.value(), d.value(), test::settings([](DeformSettings& s) {
                                   s.scalar_reference = true;
                                   s.fold_guard = false;
                                 }));
  auto guarded = test::make_deformer(f.value(), d.value());
  ASSERT_NE(guarded, nullptr);
  ASSERT_NE(fast, nullptr);
  ASSERT_NE(ref, nullptr);
  const fapu::Fapus& u = f->fapus;
  const double fapu = std::max({u.mns, u.mw, u.ens, u.es, u.irisd});
  const double tol = 1e-5 * test::head_size(f.value());
  std::mt19937 rng(9);
  std::vector<float> p1(f->positions.size()), n1(p1.size()), p2(p1.size()), n2(p1.size());
  // 10 trials; 2 in the sanitizer build (tests/sanitizer_build.h): each is one random
  // frame of the same amplitude through the three deformers, so the first 2 of the same
  // sequence run the same functions on the same kinds of extreme input (the guarded
  // deformer's frame, the fold guard's untangler and continuation at -O0, is ~50 s of
  // each there; 3 took 168 s).
  const int trials = normal_or_sanitized(10, 2);
  for (int trial = 0; trial < trials; ++trial) {
    const std::vector<double> disp = test::random_displacements(d.value(), 2000 * fapu, rng);
    RigidMotion rigid;
    std::uniform_real_distribution<double> a(-3, 3);
    rigid.head_pitch = a(rng);
    rigid.head_yaw = a(rng);
    rigid.head_roll = a(rng);
    rigid.eye_yaw = {a(rng), a(rng)};
    rigid.eye_pitch = {a(rng), a(rng)};
    rigid.jaw_open = 2000 * u.mns * a(rng) / 3;
    rigid.upper_lid_close = {2000 * u.irisd * a(rng) / 3, 2000 * u.irisd};
    rigid.lower_lid_close = {2000 * u.irisd, -2000 * u.irisd};
    rigid.pupil_scale = {2.5, 0.2};
    fast->apply(disp, rigid, p1, n1);
    ref->apply(disp, rigid, p2, n2);
    for (size_t i = 0; i < p1.size(); ++i) {
      ASSERT_TRUE(std::isfinite(p1[i]) && std::isfinite(n1[i])) << i;
      ASSERT_NEAR(p1[i], p2[i], tol) << i;
    }
    guarded->apply(disp, rigid, p1, n1);
    for (size_t i = 0; i < p1.size(); ++i)
      ASSERT_TRUE(std::isfinite(p1[i]) && std::isfinite(n1[i])) << i;
  }
  // A direct feature point follows its displacement exactly.
  const int c = d->find("2.3");
  ASSERT_GE(c, 0);
  std::vector<double> disp(3 * d->points.size(), 0.0);
  disp[3 * static_cast<size_t>(c) + 1] = 0.3 * 1024 * u.mns;
  fast->apply(disp, {}, p1, {});
  const size_t v = static_cast<size_t>(d->points[static_cast<size_t>(c)].vertex);
  EXPECT_EQ(p1[3 * v + 1],
            static_cast<float>(f->positions[3 * v + 1] + disp[3 * static_cast<size_t>(c) + 1]));
}

// The default head is cut off 2.6 cm below the chin: too short a neck to bend, so a head
// rotation turns every vertex rigidly (a fade squeezed into the stub folds its skin).
TEST(DefaultHead, AShortNeckTurnsWithTheHead) {
  auto f = face::load_default_face();
  if (!f.ok()) GTEST_SKIP() << f.error().to_string();
  auto d = design_control_points(f.value());
  ASSERT_TRUE(d.ok()) << d.error().to_string();
  auto deformer = test::make_deformer(f.value(), d.value());
  ASSERT_NE(deformer, nullptr);
  RigidMotion rigid;
  rigid.head_pitch = 0.4;
  rigid.head_yaw = -0.3;
  std::vector<float> out(f->positions.size());
  deformer->apply(std::vector<double>(3 * d->points.size(), 0.0), rigid, out, {});
  const size_t nose = static_cast<size_t>(f->feature_point("9.3")->vertex);
  const auto dist = [](const float* a, const float* b) {
    return std::sqrt(double(a[0] - b[0]) * (a[0] - b[0]) + double(a[1] - b[1]) * (a[1] - b[1]) +
                     double(a[2] - b[2]) * (a[2] - b[2]));
  };
  const double tol = 1e-5 * test::head_size(f.value());
  for (size_t v = 0; v < f->vertex_count(); ++v) {
    ASSERT_NEAR(dist(&out[3 * v], &out[3 * nose]),
                dist(&f->positions[3 * v], &f->positions[3 * nose]), tol)
        << "vertex " << v;
  }
}

}  // namespace
}  // namespace m4face::deform
