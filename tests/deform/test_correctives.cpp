// Corrective shapes (player/deform/src/correctives.h): an input alone at its limit gets
// what the fold guard alone gives there, the frame rule is off at rest, and the cache
// reader refuses bytes that do not match.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "correctives.h"
#include "deformer_impl.h"
#include "m4face/fapu/tables.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

// stretch_l_cornerlip_o (FAP 53) at -+600 MW on the procedural head: 8.3 along x.
CorrectiveChannel corner_channel(const face::FaceModel& f, const ControlPointDesign& d) {
  CorrectiveChannel c;
  const int cp = d.find_active_feature_point(*fapu::feature_point_index("8.3"));
  EXPECT_GE(cp, 0);
  c.control_point = static_cast<uint32_t>(cp);
  c.axis = 0;
  c.positive = 600 * f.fapus.mw;
  c.negative = -600 * f.fapus.mw;
  return c;
}

TEST(Correctives, AnInputAloneAtItsLimitGetsTheGuardsResult) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  DeformSettings with;
  with.correctives = {corner_channel(f, d)};
  DeformSettings unguarded;
  unguarded.fold_guard = false;
  auto plain = test::make_deformer(f, d);
  auto corrected = test::make_deformer(f, d, with);
  auto dffd = test::make_deformer(f, d, unguarded);
  const auto& shapes = static_cast<const detail::DeformerImpl&>(*corrected).correctives();
  const double tol = 1e-4 * test::head_size(f);
  auto worst = [](const std::vector<float>& a, const std::vector<float>& b) {
    double w = 0;
    for (size_t i = 0; i < a.size(); ++i) w = std::max(w, double(std::abs(a[i] - b[i])));
    return w;
  };
  for (double sign : {1.0, -1.0}) {
    std::vector<double> disp(3 * d.points.size(), 0.0);
    disp[3 * with.correctives[0].control_point] = sign * with.correctives[0].positive;
    std::vector<float> a(f.positions.size()), b(f.positions.size()), c(f.positions.size());
    plain->apply(disp, {}, a, {});
    corrected->apply(disp, {}, b, {});
    dffd->apply(disp, {}, c, {});
    // The guard corrects this limit (else the test tests nothing), so the channel has a
    // shape there: without one, corrected and plain would agree trivially.
    ASSERT_GT(worst(a, c), tol) << "sign " << sign << ": the guard corrects nothing here";
    EXPECT_TRUE(shapes.has_shape(0, sign < 0)) << "sign " << sign << ": no shape made";
    EXPECT_LE(worst(a, b), tol) << "sign " << sign;
  }
  // At rest nothing moves.
  std::vector<double> zero(3 * d.points.size(), 0.0);
  std::vector<float> rest(f.positions.size());
  corrected->apply(zero, {}, rest, {});
  for (size_t i = 0; i < rest.size(); ++i) ASSERT_EQ(rest[i], f.positions[i]);
}

// The frame loop's path (float, lengths from load) gives what the scalar reference (double)
// gives, on frames where several shapes act together (shares and the cap at work).
TEST(Correctives, TheFastPathMatchesTheReference) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  DeformSettings with;
  for (const char* fp : {"8.3", "8.4", "2.4", "2.5"}) {
    const int cp = d.find_active_feature_point(*fapu::feature_point_index(fp));
    ASSERT_GE(cp, 0) << fp;
    for (uint8_t axis = 0; axis < 2; ++axis) {
      CorrectiveChannel c;
      c.control_point = static_cast<uint32_t>(cp);
      c.axis = axis;
      c.positive = 600 * f.fapus.mw;
      c.negative = -600 * f.fapus.mw;
      with.correctives.push_back(c);
    }
  }
  DeformSettings unguarded;
  unguarded.fold_guard = false;
  auto corrected = test::make_deformer(f, d, with);
  auto dffd = test::make_deformer(f, d, unguarded);
  Correctives shapes = static_cast<const detail::DeformerImpl&>(*corrected).correctives();
  ASSERT_GE(shapes.shape_count(), 4u);
  for (double t : {0.3, 0.6, 0.9, 1.0}) {
    std::vector<double> disp(3 * d.points.size(), 0.0);
    for (size_t i = 0; i < with.correctives.size(); ++i) {
      const CorrectiveChannel& c = with.correctives[i];
      const double sign = (i / 2) % 2 ? -1.0 : 1.0;  // the corners pulled in and out
      disp[3 * c.control_point + c.axis] = sign * t * c.positive;
    }
    std::vector<float> x(f.positions.size());
    dffd->apply(disp, {}, x, {});
    std::vector<double> ref(x.begin(), x.end());
    ASSERT_TRUE(shapes.weigh(disp, {}));
    const size_t n_fast = shapes.apply(x.data(), 3, nullptr);
    const std::vector<uint32_t> fast_changed(shapes.changed().begin(), shapes.changed().end());
    const size_t n_ref = shapes.apply(ref.data(), 3, nullptr);
    EXPECT_EQ(n_fast, n_ref) << "t " << t;
    EXPECT_GT(n_ref, 0u) << "t " << t << ": no shape acts, the test tests nothing";
    std::vector<uint32_t> ref_changed(shapes.changed().begin(), shapes.changed().end());
    EXPECT_EQ(fast_changed, ref_changed) << "t " << t;
    double worst = 0;
    for (size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::abs(double(x[i]) - ref[i]));
    EXPECT_LE(worst, 1e-5 * test::head_size(f)) << "t " << t;
  }
}

TEST(Correctives, TheCacheReaderRefusesWhatDoesNotMatch) {
  std::vector<CorrectiveChannel> channels(1);
  channels[0].positive = 1;
  Correctives c(10, channels);
  const uint32_t v[] = {3, 4};
  const double dl[] = {0.1, 0, 0, 0, 0.2, 0};
  const uint32_t tri[] = {3, 4, 5};
  const double q[] = {0, 0, 1};
  c.add(0, false, v, dl, 1, 2, tri, q, -0.5);
  const std::vector<uint8_t> bytes = c.serialise(42);
  auto back = Correctives::parse(bytes, 42, 10, channels);
  ASSERT_TRUE(back.ok()) << back.error().to_string();
  EXPECT_EQ(back->shape_count(), 1u);
  EXPECT_EQ(back->entry_count(), 2u);
  EXPECT_FALSE(Correctives::parse(bytes, 43, 10, channels).ok());  // another key
  EXPECT_FALSE(Correctives::parse(bytes, 42, 9, channels).ok());   // another face
  std::vector<uint8_t> bad = bytes;
  bad[bad.size() / 2] ^= 1;
  EXPECT_FALSE(Correctives::parse(bad, 42, 10, channels).ok());  // checksum
  EXPECT_FALSE(Correctives::parse(std::span(bytes).first(bytes.size() - 9), 42, 10, channels).ok());
}

}  // namespace
}  // namespace m4face::deform
