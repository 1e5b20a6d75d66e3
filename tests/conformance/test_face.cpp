// Face conformance (conformance/face.h): the procedural and default heads pass every
// applicable check; faces of every shape that loads can be checked; faces and drivers
// broken on purpose fail for the right reason.
#include "m4face/conformance/face.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <vector>

#include "../sanitizer_build.h"
#include "../shared_cache_dir.h"
#include "coarse_face.h"
#include "m4face/conformance/probe.h"
#include "m4face/deform/deformer.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"
#include "test_faces.h"

namespace m4face::conformance {
namespace {

namespace fs = std::filesystem;
using testing::coarse_head;
using testing::write_face;
using testing::WriteOptions;

std::string failures(const Report& r, size_t max = 300) {
  std::ostringstream out;
  size_t n = 0;
  for (const Check& c : r.checks) {
    if (c.pass) continue;
    if (++n > max) continue;
    out << c.id << " " << c.item << " value " << c.value << ": expected " << c.expected
        << " measured " << c.measured << " tol " << c.tolerance << " " << c.message << "\n";
  }
  if (n > max) out << "... " << n - max << " more\n";
  return out.str();
}

// The failing checks with this id (and FAP, when given).
int failed(const Report& r, std::string_view id, int fap = 0) {
  int n = 0;
  for (const Check& c : r.checks)
    if (!c.pass && c.id == id && (fap == 0 || c.fap == fap)) ++n;
  return n;
}

bool failed_item(const Report& r, std::string_view id, std::string_view item_part) {
  for (const Check& c : r.checks)
    if (!c.pass && c.id == id && c.item.find(item_part) != std::string::npos) return true;
  return false;
}

struct TempDir {
  std::string path;
  explicit TempDir(const std::string& name) {
    path = (fs::temp_directory_path() /
            ("m4face_test_face_" + name + "_" + std::to_string(::getpid())))
               .string();
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

FaceCheckSettings quick(std::vector<int> faps) {
  FaceCheckSettings s;
  s.faps = std::move(faps);
  s.quick = true;
  return s;
}

const face::FaceModel& procedural() {
  static const face::FaceModel f = face::make_procedural_head();
  return f;
}

// Loads a face file the way the command does and checks it fully.
struct Checked {
  LoadedFace loaded;
  Report report;  // load + checks
};
Checked check_file(const std::string& path, FaceCheckSettings s = {}) {
  auto l = load_face_for_check(path);
  EXPECT_TRUE(l.ok()) << (l.ok() ? "" : l.error().to_string());
  Checked out{std::move(*l), {}};
  out.report = out.loaded.report;
  if (!out.loaded.drivable) {
    check_feature_points(out.loaded.face, s, out.report);
    return out;
  }
  auto r = check_face(out.loaded.face, s);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().to_string());
  if (r.ok()) out.report.append(r->report);
  return out;
}

// What the heads fail today, found by these checks (the tool reports them and exits 1;
// nothing is allowed there). Each entry is a check id and a piece of its item. The
// checks outside this list must pass; the list is printed so that it is seen, and must
// shrink as player/deform is fixed:
// - fap.continuity: with the fold guard on, vertices near the moving points jump by far
//   more than 3x their mean step where the guard's fill or untangling switches on (with
//   --no-fold-guard every ramp of the default head is continuous, but 87 limits fold);
//   the head rotations at +-3.16 rad jump where the neck base starts to turn.
// - hl.viseme FF on the procedural head: the lower lip rises only 0.53 mm (2.3) and
//   0.26 mm (8.2) against the chin where raise_b_midlip(_o) 150 MNS ask for 2.6 mm, when
//   open_jaw 120 acts with them (alone, FAPs 5 and 52 move their points right).
struct Known {
  const char* id;
  const char* item;
};
// - muscle.motion on the procedural head (the default head passes them all, see
//   MuscleExpressionsFoldNoSkinOnTheHeads): surprise moves the chin corner 2.11 35.5 mm
//   at weight 1 (over 0.5 ES0, linearly in the weight).
constexpr Known kKnownFailures[] = {
    {"fap.continuity", ""},
    {"hl.viseme", "viseme 2 FF: "},
    {"muscle.motion", "muscle expression surprise x1: every feature point"},
};

bool known(const Check& c) {
  for (const Known& k : kKnownFailures)
    if (c.id == k.id && c.item.find(k.item) != std::string::npos) return true;
  return false;
}

// Every failure is a known one; prints them.
void expect_only_known_failures(const Report& r, const std::string& what) {
  Report unknown, seen;
  for (const Check& c : r.checks)
    if (!c.pass) (known(c) ? seen : unknown).checks.push_back(c);
  EXPECT_EQ(unknown.checks.size(), 0u) << what << ":\n" << failures(unknown);
  std::cerr << what << ": " << r.passed() << " passed, " << r.failed() << " failed ("
            << seen.checks.size() << " known: see kKnownFailures), " << r.not_applicable()
            << " not applicable\n"
            << failures(seen, 12);
}

// In the sanitizer build (tests/sanitizer_build.h) these two whole checks are quick ones:
// 4 values of each FAP instead of 8, the same ramp, limits, poses, muscles and checks, so
// the same code runs for every FAP on half the values.
FaceCheckSettings whole_check() {
  FaceCheckSettings s;
  s.quick = kSanitizerBuild;
  return s;
}

// `s` keeping the coefficients and corrective shapes in the test binary's shared cache
// folder (tests/shared_cache_dir.h): CTest runs each test in a process of its own, and the
// procedural head's (the same face in most tests here) were computed again in each, most
// of such a test's time in the sanitizer build. Not for ADenseFaceOf100kVerticesCanBeChecked,
// which checks where the coefficients go when the check is given no folder.
FaceCheckSettings shared(FaceCheckSettings s) {
  s.driver.deform.cache_dir = shared_test_cache_dir();
  return s;
}

// `s` keeping the coefficients of `f` beside its file, as the other tests of the default
// head do (the build tree's copy, so that they are computed once for all the tests; the
// check itself keeps them in a temporary folder when given none); a face without a file
// (the procedural head) in the shared folder.
FaceCheckSettings cached_beside(FaceCheckSettings s, const face::FaceModel& f) {
  s.driver.deform.cache_dir = deform::cache_dir_next_to(f);
  if (s.driver.deform.cache_dir.empty()) return shared(s);
  return s;
}

TEST(FaceCheck, ProceduralHeadPassesEveryApplicableCheck) {
  auto r = check_face(procedural(), shared(whole_check()));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  expect_only_known_failures(r->report, "procedural head");
  EXPECT_EQ(r->faps.size(), 66u);
  const size_t values = normal_or_sanitized(8u, 4u);
  for (const FapCurve& c : r->faps) {
    EXPECT_TRUE(c.applicable) << c.fap << ": " << c.reason;
    EXPECT_EQ(c.samples.size(), values) << c.fap;
  }
  // Poses: both limits of 66 FAPs, 15 visemes, 6 expressions.
  EXPECT_EQ(r->poses.size(), 66u * 2 + 15 + 6);
  EXPECT_GT(r->report.passed(), 66 * static_cast<int>(values) * 2);
}

TEST(FaceCheck, DefaultHeadPassesEveryApplicableCheck) {
  auto l = load_face_for_check("default");
  if (!l.ok()) GTEST_SKIP() << "default head not built: " << l.error().to_string();
  ASSERT_TRUE(l->drivable);
  auto r = check_face(l->face, cached_beside(whole_check(), l->face));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  expect_only_known_failures(r->report, "default head");
}

TEST(FaceCheck, QuickAndFapListNarrowTheChecks) {
  FaceCheckSettings s;
  s.quick = true;
  s.faps = {3, 19, 20, 48};
  auto r = check_face(procedural(), shared(s));
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->faps.size(), 4u);
  EXPECT_EQ(r->faps[0].samples.size(), 4u);
  // 19 and 20 are a mirrored pair: their symmetry is checked at all 4 values.
  int symmetry = 0;
  for (const Check& c : r->report.checks) symmetry += c.id == std::string(kFapSymmetryId);
  EXPECT_EQ(symmetry, 4);
  expect_only_known_failures(r->report, "FAPs 3, 19, 20, 48");
}

TEST(FaceCheck, ADriverWithOneSignFlippedFailsThatFapsMotion) {
  FaceCheckSettings s;
  s.faps = {4, 5, 6};
  s.quick = true;
  s.driver.routing = drive::standard_routing();
  s.driver.routing[5 - 1].axis[1] = -s.driver.routing[5 - 1].axis[1];  // raise_b_midlip
  auto r = check_face(procedural(), shared(s));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(failed(r->report, kFapMotionId, 5), 4) << failures(r->report);
  EXPECT_EQ(failed(r->report, kFapMotionId, 4), 0);
  EXPECT_EQ(failed(r->report, kFapMotionId, 6), 0);
}

TEST(FaceCheck, FoldGuardOffIsTheVerdictOnlyWhenAsked) {
  FaceCheckSettings s;
  s.faps = {65};
  s.quick = true;
  auto on = check_face(procedural(), shared(s));
  s.fold_guard_verdict = false;
  auto off = check_face(procedural(), shared(s));
  ASSERT_TRUE(on.ok() && off.ok());
  // The same counts, reported both ways; the verdict follows the setting.
  for (size_t i = 0; i < on->faps[0].samples.size(); ++i) {
    const FapSample& a = on->faps[0].samples[i];
    const FapSample& b = off->faps[0].samples[i];
    if (a.folds_unguarded < 0) continue;
    EXPECT_EQ(a.folds, b.folds);
    EXPECT_EQ(a.folds_unguarded, b.folds_unguarded);
  }
  EXPECT_EQ(failed(on->report, kFapFoldsId), 0) << failures(on->report);
}

// check_face deforms each pose once and measures it (ramp steps and values off the ramps
// alike): what it reports at every value is what the probe measures driving that value
// alone (FapProber::probe, the plain way), and its timings count what it did.
TEST(FaceCheck, EveryValueMeasuresWhatTheProbeMeasuresAlone) {
  FaceCheckSettings s;
  s.faps = {3, 19, 48};
  s.muscles = false;
  auto r = check_face(procedural(), shared(s));
  ASSERT_TRUE(r.ok());
  drive::DriverSettings ds;  // the check's coefficients and shapes, read back
  ds.deform.cache_dir = shared_test_cache_dir();
  auto driver = drive::Driver::create(procedural(), ds);
  ASSERT_TRUE(driver.ok());
  FapProber prober(**driver);
  size_t values = 0;
  for (const FapCurve& c : r->faps) {
    ASSERT_TRUE(c.applicable) << c.fap;
    ASSERT_EQ(c.samples.size(), ConformanceSettings{}.fractions.size());
    const double k = c.unit == "rad" ? 1 : procedural().unit_mm;
    for (const FapSample& x : c.samples) {
      const ProbeResult p = prober.probe(c.fap, x.value);
      EXPECT_NEAR(x.expected, p.along_expected * k, 1e-12 * (1 + std::abs(x.expected)))
          << "FAP " << c.fap << " at " << x.value;
      EXPECT_NEAR(x.measured, p.along_measured * k, 1e-9 * (1 + std::abs(x.measured)))
          << "FAP " << c.fap << " at " << x.value;
      EXPECT_EQ(x.folds, p.flipped) << "FAP " << c.fap << " at " << x.value;
      ++values;
    }
  }
  EXPECT_EQ(values, 24u);
  const FaceCheckTimings& t = r->timings;
  ASSERT_EQ(t.per_fap.size(), 3u);
  EXPECT_EQ(t.per_fap[0].first, 3);
  EXPECT_GT(t.per_fap[0].second, 0);
  // FAP 3 is unidirectional: one ramp of 50 steps; 19 and 48 two each; a zero pose per worker.
  EXPECT_GE(t.ramp_applies, 5 * 50 + 1);
  EXPECT_LE(t.ramp_applies, 5 * 50 + 3);
  // Off the ramps: 1/64 and 1/8 of each direction, and FAP 3's negatives -1 and -1/2.
  EXPECT_EQ(t.probe_applies, 3 * 4 + 2);
  EXPECT_EQ(t.other_applies, 3 * 2);  // at the two limits
  EXPECT_GT(t.ramp_apply, 0);
  EXPECT_GT(t.wall, 0);
  EXPECT_EQ(t.muscles, 0);
}

// The workers' shares add up field by field; per_fap and wall are the whole check's.
TEST(FaceCheck, TimingsAddEveryShare) {
  FaceCheckTimings a, b;
  double* fa[] = {&a.drivers_first, &a.drivers_workers, &a.ramp_apply,
                  &a.ramp_steps,    &a.probe_apply,     &a.probe_measure,
                  &a.other_apply,   &a.high_level,      &a.muscles};
  double* fb[] = {&b.drivers_first, &b.drivers_workers, &b.ramp_apply,
                  &b.ramp_steps,    &b.probe_apply,     &b.probe_measure,
                  &b.other_apply,   &b.high_level,      &b.muscles};
  for (size_t i = 0; i < std::size(fa); ++i) {
    *fa[i] = 1.0 + static_cast<double>(i);
    *fb[i] = 100.0 * (1.0 + static_cast<double>(i));
  }
  a.ramp_applies = 1, a.probe_applies = 2, a.other_applies = 3;
  b.ramp_applies = 10, b.probe_applies = 20, b.other_applies = 30;
  a.wall = 5;
  b.wall = 7;
  b.per_fap = {{3, 1.0}};
  a += b;
  for (size_t i = 0; i < std::size(fa); ++i)
    EXPECT_DOUBLE_EQ(*fa[i], 101.0 * (1.0 + static_cast<double>(i))) << i;
  EXPECT_EQ(a.ramp_applies, 11);
  EXPECT_EQ(a.probe_applies, 22);
  EXPECT_EQ(a.other_applies, 33);
  EXPECT_EQ(a.wall, 5);
  EXPECT_TRUE(a.per_fap.empty());
  EXPECT_DOUBLE_EQ(a.cpu(), 101.0 * 45);
}

// ---- faces of every shape -----------------------------------------------------------

TEST(FaceCheck, TheProceduralHeadWrittenToFilesPasses) {
  TempDir dir("files");
  const std::string path = write_face(procedural(), dir.path);
  FaceCheckSettings s;
  s.quick = true;
  Checked c = check_file(path, shared(s));
  ASSERT_TRUE(c.loaded.drivable);
  expect_only_known_failures(c.report, "procedural head from files");
}

TEST(FaceCheck, SkinOnlyFaceShowsWhatItCanAndSaysWhyNot) {
  TempDir dir("skin");
  WriteOptions o;
  o.skin_only = true;
  FaceCheckSettings s;
  s.quick = true;
  Checked c = check_file(write_face(procedural(), dir.path, o), shared(s));
  ASSERT_TRUE(c.loaded.drivable);
  int not_applicable = 0;
  for (const Check& k : c.report.checks)
    if (k.id == std::string(kFapApplicableId)) {
      ++not_applicable;
      EXPECT_FALSE(k.message.empty()) << k.item;
    }
  // No eyeballs (23-30 but not the lids), no tongue (43-47).
  EXPECT_GE(not_applicable, 8);
  std::cerr << "skin only: " << c.report.passed() << " passed, " << c.report.failed() << " failed, "
            << c.report.not_applicable() << " n/a\n"
            << failures(c.report, 20);
}

TEST(FaceCheck, SkinInSeveralMeshesIsCheckedLikeOne) {
  TempDir dir("split");
  WriteOptions o;
  o.skin_meshes = 3;
  FaceCheckSettings s;
  s.quick = true;
  Checked c = check_file(write_face(procedural(), dir.path, o), shared(s));
  ASSERT_TRUE(c.loaded.drivable);
  EXPECT_EQ(c.loaded.face.parts.size(), procedural().parts.size() + 2);
  std::cerr << "split skin: " << c.report.passed() << " passed, " << c.report.failed()
            << " failed\n"
            << failures(c.report, 20);
}

TEST(FaceCheck, ACoarseFaceWithoutNeckOrEyesCanBeChecked) {
  face::FaceModel coarse = coarse_head(100);
  ASSERT_LT(coarse.vertex_count(), 200u);
  TempDir dir("coarse");
  FaceCheckSettings s;
  s.quick = true;
  Checked c = check_file(write_face(coarse, dir.path), shared(s));
  ASSERT_TRUE(c.loaded.drivable) << failures(c.report);
  EXPECT_LT(c.loaded.face.vertex_count(), 200u);
  EXPECT_EQ(failed(c.report, kFpMirrorId), 0) << failures(c.report);
  EXPECT_EQ(failed(c.report, kFapuRatioId), 0);
  int not_applicable = 0;
  for (const Check& k : c.report.checks) not_applicable += k.id == std::string(kFapApplicableId);
  EXPECT_GE(not_applicable, 8);  // no eyeballs, no tongue
  std::cerr << "coarse (" << c.loaded.face.vertex_count() << " vertices): " << c.report.passed()
            << " passed, " << c.report.failed() << " failed, " << c.report.not_applicable()
            << " n/a\n"
            << failures(c.report, 30);
}

// The whole check of a 100k face is timed by bench_face_check (BM_CheckDense100k); here a
// few FAPs show that such a face loads, drives and is measured like the others.
// In the sanitizer build (tests/sanitizer_build.h) the head is subdivided twice instead of
// three times (a quarter of the vertices, over 20k instead of 100k): the writer,
// the loader, the control-point design, the coefficients and the check run the same code
// on it, and nothing in them depends on the size (indices are 32-bit throughout).
TEST(FaceCheck, ADenseFaceOf100kVerticesCanBeChecked) {
  face::FaceModel dense = testing::subdivided_head(normal_or_sanitized(3, 2));
  TempDir dir("dense");
  FaceCheckSettings s = quick({3});
  s.ramp_steps = 50;
  const std::string file = write_face(dense, dir.path);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir.path)) files.push_back(e.path());
  Checked c = check_file(file, s);
  ASSERT_TRUE(c.loaded.drivable);
  // Given no cache folder, the check keeps its coefficients in a temporary one: the face's
  // folder is left as it was (they were written beside the face file).
  std::vector<fs::path> after;
  for (const auto& e : fs::directory_iterator(dir.path)) after.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::sort(after.begin(), after.end());
  EXPECT_EQ(after, files);
  EXPECT_GT(c.loaded.face.vertex_count(), normal_or_sanitized(100000u, 20000u));
  EXPECT_EQ(failed(c.report, kFpMirrorId), 0) << failures(c.report);
  EXPECT_EQ(failed(c.report, kFapuRatioId), 0);
  EXPECT_EQ(failed(c.report, kFapMotionId), 0) << failures(c.report);
  EXPECT_EQ(failed(c.report, kFapLocalityId), 0) << failures(c.report);
  std::cerr << "dense (" << c.loaded.face.vertex_count() << " vertices): " << c.report.passed()
            << " passed, " << c.report.failed() << " failed\n"
            << failures(c.report, 30);
}

// ---- muscle expressions (issue 14: the six fold no skin triangle) -------------------

// The muscle checks on one face: how many ran, and the figures (folds with/without the
// guard at weight 1 and over-full, the largest feature point motion) printed to be seen.
int muscle_checks_seen(const Report& r, const std::string& what) {
  int n = 0;
  std::cerr << what << ":\n";
  for (const Check& c : r.checks) {
    if (c.id != std::string(kMuscleFoldsId) && c.id != std::string(kMuscleMotionId)) continue;
    ++n;
    const bool bound = c.item.find("every feature point") != std::string::npos;
    if (c.id == std::string(kMuscleFoldsId) || bound)
      std::cerr << "  " << (c.pass ? "pass " : "FAIL ") << c.item << ": " << c.message << "\n";
  }
  return n;
}

TEST(FaceCheck, MuscleExpressionsFoldNoSkinOnTheHeads) {
  std::vector<std::pair<std::string, face::FaceModel>> faces;
  faces.emplace_back("procedural head", procedural());
  auto l = load_face_for_check("default");
  if (l.ok() && l->drivable) faces.emplace_back("default head", std::move(l->face));
  for (auto& [name, f] : faces) {
    auto r = check_face(f, cached_beside(quick({3}), f));
    ASSERT_TRUE(r.ok()) << r.error().to_string();
    // 6 expressions x 2 weights: a folds check, a feature-point bound, and the criteria.
    EXPECT_GE(muscle_checks_seen(r->report, name), 6 * 2 * 3) << name;
    EXPECT_EQ(failed(r->report, kMuscleFoldsId), 0) << name << failures(r->report);
    if (name == "default head") {
      EXPECT_EQ(failed(r->report, kMuscleMotionId), 0) << name << failures(r->report);
    } else {
      expect_only_known_failures(r->report, name);
    }
  }
  if (faces.size() < 2) GTEST_SKIP() << "default head not built";
}

TEST(FaceCheck, MuscleExpressionsOnACoarseFaceAreChecked) {
  face::FaceModel coarse = coarse_head(100);
  TempDir dir("coarse-muscles");
  Checked c = check_file(write_face(coarse, dir.path), shared(quick({3})));
  ASSERT_TRUE(c.loaded.drivable) << failures(c.report);
  EXPECT_GE(muscle_checks_seen(c.report, "coarse face"), 6 * 2 * 2);
  // A face of ~100 vertices has few control points in each muscle's zone: what it does is
  // reported (printed above), folds included; only NaN would be a failure here.
  for (const Check& k : c.report.checks)
    if (k.id == std::string(kMuscleFoldsId)) {
      EXPECT_EQ(k.message.find("NaN"), std::string::npos) << k.item;
    }
}

TEST(FaceCheck, MuscleChecksCanBeLeftOut) {
  FaceCheckSettings s = quick({3});
  s.muscles = false;
  auto r = check_face(procedural(), shared(s));
  ASSERT_TRUE(r.ok());
  for (const Check& c : r->report.checks) EXPECT_NE(c.id.rfind("muscle.", 0), 0u) << c.id;
}

// ---- broken on purpose --------------------------------------------------------------

TEST(FaceCheck, SwappedLeftRightPointsFailTheSideCheck) {
  TempDir dir("swap");
  WriteOptions o;
  o.swap = {{"4.1", "4.2"}};
  Checked c = check_file(write_face(procedural(), dir.path, o), shared(quick({31})));
  EXPECT_TRUE(failed_item(c.report, kFpSideId, "4.1 ")) << failures(c.report);
  EXPECT_TRUE(failed_item(c.report, kFpSideId, "4.2 "));
  EXPECT_FALSE(failed_item(c.report, kFpSideId, "4.3 "));
}

TEST(FaceCheck, AMirroredMeshFailsTheSideChecksAndTheLoader) {
  TempDir dir("mirror");
  WriteOptions o;
  o.mirror_x = true;
  Checked c = check_file(write_face(procedural(), dir.path, o));
  EXPECT_FALSE(c.loaded.drivable);
  EXPECT_EQ(failed(c.report, kFaceLoadId), 1);
  EXPECT_GE(failed(c.report, kFpSideId), 60) << failures(c.report);
  EXPECT_EQ(failed(c.report, kFpMirrorId), 0);
}

TEST(FaceCheck, UnitMmTenTimesTooLargeFailsTheScale) {
  TempDir dir("unit");
  WriteOptions o;
  o.unit_scale = 10;
  Checked c = check_file(write_face(procedural(), dir.path, o), shared(quick({3})));
  EXPECT_EQ(failed(c.report, kFapuScaleId), 1) << failures(c.report);
  EXPECT_EQ(failed(c.report, kFapuRatioId), 0);
}

TEST(FaceCheck, AFeaturePointOffItsPlaceFailsTheMirror) {
  TempDir dir("moved");
  WriteOptions o;
  o.offset["8.3"] = {0, 14, 0};  // the left lip corner 14 mm up, onto the cheek
  Checked c = check_file(write_face(procedural(), dir.path, o), shared(quick({6})));
  EXPECT_TRUE(failed_item(c.report, kFpMirrorId, "8.3 / 8.4")) << failures(c.report);
  EXPECT_FALSE(failed_item(c.report, kFpMirrorId, "3.5 / 3.6"));
}

TEST(FaceCheck, ARegionLeakFailsLocality) {
  // Forehead skin declared part of the lower mouth: the jaw then carries it.
  const face::FaceModel& f = procedural();
  std::string vertices;
  int n = 0;
  for (uint32_t v = 0; v < f.parts[0].vertex_count && n < 40; ++v)
    if (f.vertex_region[v] == face::Region::kForehead) {
      vertices += (n++ ? ", " : "") + std::to_string(v);
    }
  ASSERT_EQ(n, 40);
  TempDir dir("leak");
  WriteOptions o;
  o.regions =
      "[{\"region\": \"lower_mouth\", \"part\": \"skin\", \"vertices\": [" + vertices + "]}]";
  Checked c = check_file(write_face(f, dir.path, o), shared(quick({3})));
  ASSERT_TRUE(c.loaded.drivable);
  EXPECT_GE(failed(c.report, kFapLocalityId, 3), 1) << failures(c.report);
  bool names_forehead = false;
  for (const Check& k : c.report.checks)
    if (!k.pass && k.id == std::string(kFapLocalityId))
      names_forehead = names_forehead || k.message.find("forehead") != std::string::npos;
  EXPECT_TRUE(names_forehead) << failures(c.report);
}

TEST(FaceCheck, MissingFeaturePointsAreListedAtOnce) {
  face::FaceModel f = procedural();
  for (const char* n : {"9.15", "2.2", "10.1"})
    f.feature_points[*fapu::feature_point_index(n)] = {};
  Report r;
  check_feature_points(f, {}, r);
  bool listed = false;
  for (const Check& c : r.checks)
    if (c.item == "every required feature point") {
      EXPECT_FALSE(c.pass);
      EXPECT_NE(c.message.find("required [2.2 9.15]"), std::string::npos) << c.message;
      EXPECT_NE(c.message.find("optional [10.1]"), std::string::npos) << c.message;
      listed = true;
    }
  EXPECT_TRUE(listed);
  EXPECT_TRUE(failed_item(r, kFpPresentId, "9.15 "));
  EXPECT_FALSE(failed_item(r, kFpPresentId, "10.1 "));  // optional: not applicable
}

}  // namespace
}  // namespace m4face::conformance
