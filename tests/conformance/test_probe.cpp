// The conformance property of the FAP driver on the procedural head (and on the default
// head when it is built), and proof that the probe catches a broken driver.
#include "m4face/conformance/probe.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

#include "../drive/engine_fixture.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"

namespace m4face::conformance {
namespace {

using namespace drive;

using drive::testing::procedural;

std::string summary(const std::vector<ProbeResult>& results, int* failures, int* skipped) {
  std::ostringstream out;
  *failures = *skipped = 0;
  for (const ProbeResult& r : results) {
    if (r.skipped) ++*skipped;
    if (r.passed) continue;
    ++*failures;
    if (*failures <= 400)
      out << "FAP " << r.fap << " (" << fapu::fap(r.fap).name << ") at " << r.value << ": "
          << r.failure << "\n";
  }
  return out.str();
}

void expect_conformant(Driver& driver) {
  ConformanceSettings settings;
  std::vector<ProbeResult> results = probe_all(driver, settings);
  int failures = 0, skipped = 0;
  std::string text = summary(results, &failures, &skipped);
  EXPECT_EQ(failures, 0) << text;
  EXPECT_EQ(skipped, 0);
  EXPECT_EQ(results.size(), 66u * ConformanceSettings{}.fractions.size());
}

// All three checks (motion, locality, no flip and no NaN), for every FAP 3-68 at every
// value up to the range limits.
TEST(Conformance, ProceduralHeadConformsUpToTheRangeLimits) {
  auto& s = procedural();
  ASSERT_TRUE(s.driver);
  s.driver->set_routing(standard_routing());
  expect_conformant(*s.driver);
}

// The default head (or the face file named by $M4FACE_TEST_FACE), built once.
Driver* default_head_driver() {
  static face::FaceModel* face = nullptr;
  static std::unique_ptr<Driver> driver;
  if (!face) {
    const char* other = std::getenv("M4FACE_TEST_FACE");
    auto f = other ? face::load_face(other) : face::load_default_face();
    if (!f.ok()) return nullptr;
    face = new face::FaceModel(std::move(*f));
    auto d = Driver::create(*face);
    if (d.ok()) driver = std::move(*d);
  }
  return driver.get();
}

// The same on the default head.
TEST(Conformance, DefaultHeadConformsUpToTheRangeLimits) {
  Driver* d = default_head_driver();
  if (!d) GTEST_SKIP() << "default head not built (or its driver failed)";
  expect_conformant(*d);
}

// Where the fold guard makes skin give way next to a held point (the procedural ear's
// top, 10.1, sits next to two border points of the forehead that do not move), the fast
// path gives what the scalar reference does, normals included (a plan that gave way has
// its normals recomputed although its DFFD did not move).
TEST(Conformance, GivingWayIsTheSameOnTheFastPathAndTheReference) {
  auto& s = procedural();
  ASSERT_TRUE(s.driver);
  DriverSettings settings;
  settings.deform.scalar_reference = true;
  auto reference = Driver::create(s.face, settings);
  ASSERT_TRUE(reference.ok()) << reference.error().message;
  const size_t n = s.face.positions.size();
  std::vector<float> fast(n), fast_normals(n), ref(n), ref_normals(n);
  for (double value : {450.0, 900.0, -900.0}) {
    FapValues values;
    values.at(65) = value;  // raise_l_ear
    s.driver->apply(values, fast, fast_normals);
    (*reference)->apply(values, ref, ref_normals);
    double size = 0;
    for (size_t i = 0; i < n; ++i) size = std::max(size, double(std::abs(s.face.positions[i])));
    for (size_t i = 0; i < n; ++i) ASSERT_NEAR(fast[i], ref[i], 1e-3 * size) << value << " " << i;
    for (size_t i = 0; i < n; ++i)
      ASSERT_NEAR(fast_normals[i], ref_normals[i], 5e-2) << value << " " << i;
    ProbeResult r = probe_fap(*s.driver, 65, value);
    EXPECT_TRUE(r.passed) << value << ": " << r.failure;
  }
}

TEST(Conformance, UnidirectionalNegativesStayAtNeutral) {
  auto& s = procedural();
  ASSERT_TRUE(s.driver);
  for (int f : {3, 14, 41, 42, 47}) {
    ProbeResult r = probe_fap(*s.driver, f, -conformance_range(f));
    EXPECT_TRUE(r.passed) << f << ": " << r.failure;
    EXPECT_EQ(r.expected, 0) << f;
  }
}

TEST(Conformance, RangesFollowTheTable) {
  EXPECT_EQ(conformance_range(3), 1080);
  EXPECT_EQ(conformance_range(5), 1860);
  EXPECT_EQ(conformance_range(23), 1200 * 128);
  EXPECT_EQ(conformance_range(48), 1860 * 170);
  EXPECT_EQ(conformance_range(47), 300 * 512);
}

// A driver broken on purpose (through a custom routing table) must fail the probe.
struct Breakage {
  const char* what;
  int fap;
  void (*apply)(Route&);
};

TEST(Conformance, ABrokenDriverFails) {
  auto& s = procedural();
  ASSERT_TRUE(s.driver);
  const Breakage cases[] = {
      {"wrong sign, lip", 5, [](Route& r) { r.axis[1] = -r.axis[1]; }},
      {"wrong sign, corner", 6, [](Route& r) { r.axis[0] = -r.axis[0]; }},
      {"wrong FAPU, eyebrow", 31, [](Route& r) { r.unit = fapu::Unit::kMW; }},
      {"wrong FAPU, jaw", 3, [](Route& r) { r.unit = fapu::Unit::kMW; }},
      {"wrong sign, eyelid", 19, [](Route& r) { r.axis[1] = -r.axis[1]; }},
      {"wrong sign, eyeball yaw", 23, [](Route& r) { r.axis[1] = -r.axis[1]; }},
      {"wrong axis, head", 49,
       [](Route& r) {
         r.axis = {1, 0, 0};
       }},
      {"wrong sign, head roll", 50, [](Route& r) { r.axis[2] = -r.axis[2]; }},
      {"wrong sign, tongue roll", 47, [](Route& r) { r.axis[2] = -r.axis[2]; }},
      {"wrong FAPU, nose", 63, [](Route& r) { r.unit = fapu::Unit::kIRISD; }},
      {"wrong sign, jaw shift", 15, [](Route& r) { r.axis[0] = -r.axis[0]; }},
      {"wrong point, ear", 65,
       [](Route& r) { r.feature_point = *fapu::feature_point_index("10.2"); }},
  };
  for (const Breakage& b : cases) {
    RoutingTable broken = standard_routing();
    b.apply(broken[b.fap - 1]);
    s.driver->set_routing(broken);
    int failed = 0;
    for (double k : {0.5, 1.0}) {
      ProbeResult r = probe_fap(*s.driver, b.fap, k * conformance_range(b.fap));
      if (!r.passed) ++failed;
    }
    EXPECT_EQ(failed, 2) << b.what;
  }
  s.driver->set_routing(standard_routing());
  ProbeResult ok = probe_fap(*s.driver, 5, 500);
  EXPECT_TRUE(ok.passed) << ok.failure;
}

// The lip-corner rule (deformer.cpp, keep_lip_corners_apart): an outer lip corner pulled
// inward past its inner corner carries it along instead of folding the skin between them,
// and the other way round; the driven point still moves exactly by its FAP. On the default
// head the outer corner sits 1.5 mm outside the inner one and FAP 53/54 at a quarter of
// their range pull it 6.5 mm inward: the DFFD alone, guard off, folded 25 triangles there
// (and FAP 6/7 at half their range, pushing the inner corner out past the outer, 23).
TEST(Conformance, LipCornersNeverPassEachOther) {
  std::vector<face::FaceModel> faces;
  faces.push_back(face::make_procedural_head());
  if (auto f = face::load_default_face(); f.ok()) faces.push_back(std::move(*f));
  for (const face::FaceModel& f : faces) {
    DriverSettings settings;
    settings.deform.fold_guard = false;  // the DFFD alone: the rule, not the guard
    auto d = Driver::create(f, settings);
    ASSERT_TRUE(d.ok()) << d.error().to_string();
    FapProber prober(**d);
    // The outer corners pulled inward, the inner ones pushed outward (the other ways
    // open the gap; what folds there has other causes).
    const std::pair<int, double> cases[] = {{53, -0.125}, {53, -0.25}, {54, -0.125}, {54, -0.25},
                                            {6, 0.125},   {6, 0.25},   {6, 0.5},     {7, 0.125},
                                            {7, 0.25},    {7, 0.5}};
    for (const auto& [fap, k] : cases) {
      {
        const double value = k * conformance_range(fap);
        ProbeResult r = prober.probe(fap, value);
        EXPECT_TRUE(r.motion_ok) << f.name << " FAP " << fap << " at " << value << ": "
                                 << r.failure;
        EXPECT_EQ(r.flipped, 0) << f.name << " FAP " << fap << " at " << value;
      }
    }
  }
}

// The face checks (face.cpp) deform each pose once and let every check of that pose read
// it: the ramps start from one pose of all FAPs at 0, and a value tried is measured on the
// ramp's step that drives it. That is exact only if a pose depends on the FAP values alone
// (not on the poses before it) and a FAP at -0 is the neutral values' pose, bit for bit,
// with the fold guard on and off; and if measure() on a pose finds what probe() does.
TEST(Conformance, APoseDependsOnItsValuesAloneSoChecksCanShareIt) {
  const face::FaceModel f = face::make_procedural_head();
  for (bool guard : {true, false}) {
    DriverSettings settings;
    settings.deform.fold_guard = guard;
    auto d = Driver::create(f, settings);
    ASSERT_TRUE(d.ok()) << d.error().to_string();
    FapProber prober(**d);
    std::vector<float> zero(f.positions.size()), pose(f.positions.size()),
        again(f.positions.size());
    (*d)->apply(FapValues{}, zero, {});
    for (int fap : {3, 6, 19, 31, 48, 53, 59, 65}) {
      const double limit = conformance_range(fap);
      FapValues values;
      values.at(fap) = -limit * 0 / 50;  // the first step of the ramp to -limit: -0
      (*d)->apply(values, pose, {});
      EXPECT_EQ(pose, zero) << "guard " << guard << " FAP " << fap << " at -0";
      values.at(fap) = limit;
      (*d)->apply(values, pose, {});
      FapValues before;
      before.at(fap) = -limit;
      before.at(fap == 3 ? 19 : 3) = 0.5 * conformance_range(fap == 3 ? 19 : 3);
      (*d)->apply(before, again, {});
      (*d)->apply(values, again, {});
      EXPECT_EQ(pose, again) << "guard " << guard << " FAP " << fap << " at its limit";
      const ProbeResult probed = prober.probe(fap, limit);
      (*d)->apply(before, again, {});
      const ProbeResult measured = prober.measure(fap, limit, pose);
      EXPECT_EQ(measured.passed, probed.passed);
      EXPECT_EQ(measured.failure, probed.failure);
      EXPECT_EQ(measured.along_measured, probed.along_measured);
      EXPECT_EQ(measured.error, probed.error);
      EXPECT_EQ(measured.max_leak, probed.max_leak);
      EXPECT_EQ(measured.flipped, probed.flipped);
      if (fap != 48) {  // (a head rotation's flips allow for the neck's partial turn)
        EXPECT_EQ(prober.count_flips(pose), probed.flipped) << "FAP " << fap;
      }
    }
  }
}

}  // namespace
}  // namespace m4face::conformance
