// Jaw and lower lip (issue 15; docs/method.md §4 "Jaw and lower lip"). The standard says
// open_jaw "does not affect mouth opening" and each lower-lip FAP is the displacement of
// its feature point; real producers send the lip drop together with open_jaw, at least as
// large (the sample test below measures it). So a lower-lip drop is taken from the neutral
// face, the jaw's share included, while a stream that sends open_jaw alone still opens the
// mouth (the lower lip rests on the jaw) and a lip raise lifts the lip from the jaw.
// On the default head, fold guard off: the rule must hold and not fold by itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include "m4face/codec/stream.h"
#include "m4face/conformance/probe.h"
#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"

namespace m4face {
namespace {

struct Head {
  face::FaceModel face;
  std::unique_ptr<drive::Driver> driver;
  std::unique_ptr<conformance::FapProber> prober;
  std::vector<float> pos, nrm;
  double mns = 0;  // model units per MNS
};

Head& head() {
  static Head* h = [] {
    auto* s = new Head;
    auto f = face::load_default_face();
    if (!f.ok()) return s;
    s->face = std::move(*f);
    drive::DriverSettings settings;
    settings.deform.fold_guard = false;
    auto d = drive::Driver::create(s->face, settings);
    if (!d.ok()) return s;
    s->driver = std::move(*d);
    s->prober = std::make_unique<conformance::FapProber>(*s->driver);
    s->pos.resize(s->face.positions.size());
    s->nrm.resize(s->face.positions.size());
    s->mns = s->face.fapus.mns;
    return s;
  }();
  return *h;
}

// Drives `values` on the default head; returns how far each named feature point dropped
// (neutral y minus deformed y, model units).
std::map<std::string, double> drops(const std::map<int, double>& values) {
  Head& h = head();
  drive::FapValues v;
  for (const auto& [fap, value] : values) v.at(fap) = value;
  h.driver->apply(v, h.pos, h.nrm);
  std::map<std::string, double> out;
  for (const char* name : {"2.1", "2.2", "2.3", "2.8", "2.9", "8.1", "8.2"}) {
    const face::FeaturePoint* fp = h.face.feature_point(name);
    if (!fp || fp->vertex < 0) continue;
    const size_t i = 3 * static_cast<size_t>(fp->vertex) + 1;
    out[name] = static_cast<double>(h.face.positions[i]) - h.pos[i];
  }
  return out;
}

class JawLip : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!head().driver) GTEST_SKIP() << "the default head did not load";
  }
};

// The face built to break the old rule (the lip riding the jaw added the two: 2.3 ended
// about 2,900 MNS down): open_jaw at its limit, raise_b_midlip at its negative limit.
TEST_F(JawLip, LipDropAtItsLimitIsFromTheNeutralFaceWithTheJawAtItsLimit) {
  const double mns = head().mns;
  const auto d = drops({{3, 1080}, {5, -1860}});
  EXPECT_NEAR(d.at("2.3"), 1860 * mns, 0.02 * 1860 * mns)
      << "2.3 dropped " << d.at("2.3") / mns << " MNS";
  EXPECT_NEAR(d.at("2.1"), 1080 * mns, 0.02 * 1080 * mns) << "the chin still drops by open_jaw";
}

// A stream that sends open_jaw alone: the lower lip rides the jaw, the mouth opens.
TEST_F(JawLip, JawAloneStillOpensTheMouth) {
  const double mns = head().mns;
  const auto d = drops({{3, 700}});
  EXPECT_NEAR(d.at("2.1"), 700 * mns, 0.02 * 700 * mns);
  EXPECT_GT(d.at("2.3"), 0.5 * 700 * mns) << "the lower lip follows the jaw";
  EXPECT_NEAR(d.at("2.2"), 0, 0.02 * 700 * mns) << "the upper lip stays";
  EXPECT_GT(d.at("8.2"), 0.5 * 700 * mns);
}

// A lip drop smaller than the jaw's leaves the lip on the jaw; a larger one is the
// FAP's; a raise lifts the lip from where the jaw put it. The jaw's carry at 2.3 is
// measured with the jaw alone.
TEST_F(JawLip, TheLipSharesItsDropWithTheJawAndRaisesFromIt) {
  const double mns = head().mns;
  const double carry = drops({{3, 600}}).at("2.3");
  ASSERT_GT(carry, 100 * mns);
  const double tol = 0.02 * carry;
  EXPECT_NEAR(drops({{3, 600}, {5, -0.5 * carry / mns}}).at("2.3"), carry, tol);
  EXPECT_NEAR(drops({{3, 600}, {5, -1.5 * carry / mns}}).at("2.3"), 1.5 * carry, tol);
  EXPECT_NEAR(drops({{3, 600}, {5, 300}}).at("2.3"), carry - 300 * mns, tol);
}

// Continuity: raise_b_midlip ramped from +600 to -1860 with the jaw half open moves 2.3
// monotonically down, no step larger than three times the mean (the conformance ramp
// check's bound) and no jump where the lip's drop passes the jaw's.
TEST_F(JawLip, RampAcrossTheJawsShareIsContinuous) {
  std::vector<double> y;
  const int steps = 100;
  for (int i = 0; i <= steps; ++i)
    y.push_back(drops({{3, 540}, {5, 600 - 2460.0 * i / steps}}).at("2.3"));
  double total = 0, largest = 0;
  for (int i = 1; i <= steps; ++i) {
    const double step = y[i] - y[i - 1];
    EXPECT_GE(step, -1e-6) << "2.3 rose at step " << i;
    total += std::abs(step);
    largest = std::max(largest, std::abs(step));
  }
  EXPECT_LE(largest, 3 * total / steps);
}

// Real-stream combinations: the lower lip ends max(lip drop, the jaw's carry) down, never
// the sum (before the rule: Xface fear's widest frame put 2.3 1,820 MNS down for a lip FAP
// of 870 and folded 32 triangles, VREng jag's 1,900 for 1,146 and folded 30), and no skin
// triangle folds without the guard: the widest frames of 8 of the 9 Xface files (open_jaw
// 315, the six lower-lip FAPs -368), of pride.fap (363, -420), of fear.fap (713, -870) and of
// VREng jag.fap (573, inner lip -1146/-961, outer -1150/-1005). (The last two folded 2
// triangles each, open_jaw's own at the commissures, until the lips' overlapping rows went
// to the lower lip: face/regions.cpp.)
TEST_F(JawLip, RealStreamCombinationsPutTheLipWhereTheRuleSaysAndDoNotFold) {
  const double mns = head().mns;
  const auto lips = [](double jaw, double inner, double inner_side, double outer,
                       double outer_side) {
    return std::map<int, double>{{3, jaw},    {5, inner},       {10, inner_side}, {11, inner_side},
                                 {52, outer}, {57, outer_side}, {58, outer_side}};
  };
  const std::map<int, double> cases[] = {
      lips(315, -368, -368, -368, -368), lips(363, -420, -420, -420, -420),
      lips(713, -870, -870, -870, -870), lips(573, -1146, -961, -1150, -1005)};
  for (const auto& values : cases) {
    const double jaw = values.at(3), lip = -values.at(5) * mns;
    const double carry = drops({{3, jaw}}).at("2.3");
    EXPECT_EQ(head().prober->count_flips(head().pos), 0) << "open_jaw " << jaw << " alone";
    const auto d = drops(values);
    const double expected = std::max(lip, carry);
    EXPECT_NEAR(d.at("2.3"), expected, 0.02 * expected)
        << "open_jaw " << jaw << ": 2.3 dropped " << d.at("2.3") / mns << " MNS, the lip FAP "
        << lip / mns << ", the jaw's carry " << carry / mns;
    EXPECT_EQ(head().prober->count_flips(head().pos), 0) << "open_jaw " << jaw;
  }
}

// The evidence (figures in docs/method.md): in every shared sample that sends open_jaw
// with the lower lip, the lip FAPs drop the lip with the jaw (negative correlation) by at
// least as much (median ratio of -raise_b_midlip to open_jaw >= 1), as a producer writing
// displacements from the neutral face does. Skipped without ../shared/samples.
// Sideways (rigid.cpp, jaw_shift_shares): the lower lip's keys take the jaw's shift in
// proportion to their room to the corner ahead, so it no longer folds the lip beside the
// corners: before, 2 triangles at an eighth of shift_jaw's range, 14 at a quarter, 33 at
// half. The chin 2.1 still moves exactly the FAP's amount. At half, one triangle on 2.8's
// ring still turns (the key moves 24 mm, its neighbour 2 mm above it 18 mm: the cusp of
// the DFFD at a direct point, the cause of raise_b_lip_lm's fold too, not yet fixed).
TEST_F(JawLip, ShiftingTheJawFoldsNothingUpToAQuarterOfItsRange) {
  Head& h = head();
  for (const double k : {-0.5, -0.25, -0.125, 0.125, 0.25, 0.5}) {
    const double value = k * conformance::conformance_range(15);
    const conformance::ProbeResult r = h.prober->probe(15, value);
    EXPECT_TRUE(r.motion_ok) << "shift_jaw " << value << ": " << r.failure;
    EXPECT_LE(r.flipped, std::abs(k) <= 0.25 ? 0 : 1) << "shift_jaw " << value;
  }
}

TEST(JawLipSamples, ProducersSendTheLipDropWithTheJaw) {
  const std::filesystem::path root = std::filesystem::path(M4FACE_SHARED_DIR) / "samples";
  if (!std::filesystem::is_directory(root)) GTEST_SKIP() << "no ../shared/samples";
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root))
    if (e.path().extension() == ".fap") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  int with_both = 0;
  for (const auto& path : files) {
    auto s = codec::open_fap_stream(path.string());
    ASSERT_TRUE(s.ok()) << s.error().to_string();
    std::vector<double> jaw, lip, ratio;
    codec::FapFrame f;
    for (;;) {
      auto got = (*s)->next(f);
      ASSERT_TRUE(got.ok()) << got.error().to_string();
      if (!*got) break;
      if (!f.has(3) || !f.has(5)) continue;
      jaw.push_back(f.get(3));
      lip.push_back(-f.get(5));
      if (f.get(3) > 20) ratio.push_back(-double(f.get(5)) / f.get(3));
    }
    if (jaw.size() < 2 || ratio.empty()) continue;
    ++with_both;
    const double n = double(jaw.size());
    double mj = 0, ml = 0;
    for (size_t i = 0; i < jaw.size(); ++i) mj += jaw[i] / n, ml += lip[i] / n;
    double sjl = 0, sjj = 0, sll = 0;
    for (size_t i = 0; i < jaw.size(); ++i) {
      sjl += (jaw[i] - mj) * (lip[i] - ml);
      sjj += (jaw[i] - mj) * (jaw[i] - mj);
      sll += (lip[i] - ml) * (lip[i] - ml);
    }
    const double corr = sjl / std::sqrt(sjj * sll);  // of open_jaw and the lip's drop
    std::sort(ratio.begin(), ratio.end());
    const double median = ratio[ratio.size() / 2];
    const std::string name =
        path.parent_path().filename().string() + "/" + path.filename().string();
    std::printf(
        "%-20s %4zu frames with FAPs 3 and 5: corr(open_jaw, -raise_b_midlip) %+.3f, "
        "-raise_b_midlip / open_jaw median %.2f (p10 %.2f, p90 %.2f), open_jaw max %.0f\n",
        name.c_str(), jaw.size(), corr, median, ratio[ratio.size() / 10],
        ratio[9 * ratio.size() / 10], *std::max_element(jaw.begin(), jaw.end()));
    EXPECT_GT(corr, 0.8) << name;
    EXPECT_GE(median, 1.0) << name;
  }
  EXPECT_GE(with_both, 1) << "no sample sends open_jaw with raise_b_midlip";
}

}  // namespace
}  // namespace m4face
