// Face conformance: feature points, FAPUs, every low-level FAP, visemes and expressions,
// and a stream played on the face (face.h; definitions in conformance/README.md).
#include "m4face/conformance/face.h"

#include "m4face/face/complete.h"

#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>

#include <time.h>

#include "m4face/conformance/probe.h"
#include "m4face/drive/high_level.h"
#include "m4face/drive/muscles.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/regions.h"
#include "m4face/face/symmetry.h"

namespace m4face::conformance {
namespace {

using V3 = face::Vec3;
using namespace face::vec3_ops;
using drive::Route;
using drive::Target;

std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

// Every face check: its id (face.h; conformance/README.md "Face checks" defines what it
// drives, measures and tolerates) and the summary group it counts in, in the order the
// report lists them. check() makes a check of one of them; the FAP checks are emitted in
// this order (check_face).
struct CheckDef {
  std::string_view id;
  const char* group;
};
constexpr CheckDef kChecks[] = {
    {kFaceLoadId, "Face file"},
    {kFpPresentId, "Feature points"},
    {kFpSideId, "Feature points"},
    {kFpMirrorId, "Feature points"},
    {kFpMidlineId, "Feature points"},
    {kFapuRatioId, "FAPUs"},
    {kFapuScaleId, "FAPUs"},
    {kFapApplicableId, "FAPs not applicable"},
    {kFapMotionId, "FAP motion"},
    {kFapUnidirectionalId, "FAP unidirectional negatives"},
    {kFapLocalityId, "FAP locality"},
    {kFapSymmetryId, "FAP left/right symmetry"},
    {kFapFoldsId, "FAP folds at the limits"},
    {kFapFiniteId, "FAP finite at the limits"},
    {kFapContinuityId, "FAP continuity"},
    {kVisemeId, "Visemes"},
    {kExpressionId, "Expressions"},
    {kStreamFramesId, "Stream on the face"},
    {kMuscleFoldsId, "Muscle expressions: folds"},
    {kMuscleMotionId, "Muscle expressions: feature points"},
};

// A check of definition `id` (one of kChecks) on `item`; the rest is the measurement's.
Check check(std::string_view id, std::string item, int fap = 0, double value = kNone) {
  Check c;
  c.id = std::string(id);
  for (const CheckDef& d : kChecks)
    if (d.id == id) c.group = d.group;
  c.item = std::move(item);
  c.fap = fap;
  c.value = value;
  return c;
}

// The face's left point of each left/right pair (player/face/src/symmetry.cpp's pairs).
constexpr std::string_view kLeftPoints[] = {
    "2.4",  "2.6", "2.8", "2.11", "2.13", "3.1",  "3.3",  "3.5",  "3.7",  "3.11", "3.9",
    "3.13", "4.1", "4.3", "4.5",  "5.1",  "5.3",  "6.3",  "8.3",  "8.5",  "8.7",  "8.10",
    "9.1",  "9.5", "9.7", "9.13", "10.1", "10.3", "10.5", "10.7", "10.9", "11.3"};

// The points the FAPUs are measured between (fapu::compute_fapus).
constexpr std::string_view kFapuPoints[] = {"3.1", "3.2",  "3.3", "3.4", "3.5",
                                            "3.6", "9.15", "2.2", "8.3", "8.4"};

bool required_point(std::string_view name) {
  for (std::string_view n : kFapuPoints)
    if (n == name) return true;
  for (std::string_view n : face::region_feature_points())
    if (n == name) return true;
  return false;
}

int fp_index(std::string_view name) {
  return *fapu::feature_point_index(name);
}

const face::FeaturePoint& fp(const face::FaceModel& f, std::string_view name) {
  return f.feature_points[static_cast<size_t>(fp_index(name))];
}

V3 fp_neutral(const face::FaceModel& f, std::string_view name) {
  const fapu::Point3& p = fp(f, name).position;
  return {p.x, p.y, p.z};
}

std::string fp_item(std::string_view name) {
  const auto& info = fapu::feature_points()[static_cast<size_t>(fp_index(name))];
  return "feature point " + std::string(name) + " (" + std::string(info.description) + ")";
}

std::string fap_item(int fap) {
  return "FAP " + std::to_string(fap) + " " + std::string(fapu::fap(fap).name);
}

// ES0 in model units: the face's FAPU when it has one, else from the pupils, else NaN.
double es0_of(const face::FaceModel& f) {
  if (f.fapus.es > 0) return f.fapus.es * 1024;
  const auto& l = fp(f, "3.5");
  const auto& r = fp(f, "3.6");
  if (l.present && r.present) {
    const double d = std::abs(l.position.x - r.position.x);
    if (d > 0) return d;
  }
  return kNone;
}

// The midline's x: the median x of the midline feature points present (0 when none).
double midline_x(const face::FaceModel& f) {
  std::vector<double> xs;
  for (const auto& info : fapu::feature_points()) {
    if (!face::is_midline_feature_point(info.name)) continue;
    const auto& p = fp(f, info.name);
    if (p.present) xs.push_back(p.position.x);
  }
  if (xs.empty()) return 0;
  std::sort(xs.begin(), xs.end());
  return xs.size() % 2 ? xs[xs.size() / 2] : 0.5 * (xs[xs.size() / 2 - 1] + xs[xs.size() / 2]);
}

bool is_rotation(Target t) {
  return t == Target::kEyeYaw || t == Target::kEyePitch || t == Target::kHeadPitch ||
         t == Target::kHeadYaw || t == Target::kHeadRoll || t == Target::kTongueRoll;
}

bool is_head(Target t) {
  return t == Target::kHeadPitch || t == Target::kHeadYaw || t == Target::kHeadRoll;
}

// The FAPU bands (FAPU0 / ES0) of adult human faces, wide enough for every adult face of
// the anthropometric tables (Farkas 1994: palpebral fissure height 8-12 mm, pupil to
// subnasale 40-50 mm, subnasale to stomion 18-25 mm, mouth width 45-60 mm, interpupillary
// distance 54-74 mm), so that only a misplaced or swapped point falls outside.
struct Band {
  const char* name;
  fapu::Unit unit;
  double lo, hi;
};
constexpr Band kBands[] = {{"IRISD0/ES0", fapu::Unit::kIRISD, 0.08, 0.35},
                           {"ENS0/ES0", fapu::Unit::kENS, 0.35, 1.0},
                           {"MNS0/ES0", fapu::Unit::kMNS, 0.12, 0.6},
                           {"MW0/ES0", fapu::Unit::kMW, 0.5, 1.2}};
constexpr double kEsMinMm = 40, kEsMaxMm = 90;  // fapu.scale: ES0 in millimetres

// ---- the FAP checks, per FAP, on one worker's drivers --------------------------------

// The calling thread's CPU time, seconds.
double thread_cpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Adds the calling thread's CPU time from construction to destruction to `into`.
struct CpuTimer {
  double& into;
  double start = thread_cpu();
  explicit CpuTimer(double& t) : into(t) {}
  ~CpuTimer() { into += thread_cpu() - start; }
  CpuTimer(const CpuTimer&) = delete;
  CpuTimer& operator=(const CpuTimer&) = delete;
};

struct Worker {
  std::unique_ptr<drive::Driver> verdict, other;  // verdict: the guard as judged
  std::unique_ptr<FapProber> verdict_probe, other_probe;
  // The pose of every FAP at 0 (the verdict driver): the first pose of every ramp.
  std::vector<float> zero;
  bool zero_finite = true;
  std::vector<float> prev, cur;
  std::vector<double> path, max_step;
  std::vector<int> max_at;
  FaceCheckTimings timings;  // this worker's share
};

struct FapOutcome {
  FapCurve curve;
  std::vector<Check> checks;
  std::vector<ProbeResult> results;  // in value order (the verdict driver)
  std::vector<Pose> poses;
};

std::vector<double> fractions(const FaceCheckSettings& s) {
  if (s.quick) return {-1, -0.5, 0.5, 1};
  return ConformanceSettings{}.fractions;
}

// What the checks of one FAP value read: the verdict driver's probe at the value and, at
// the range limits, the flipped skin triangles with the guard on and off.
struct FapValueInput {
  const face::FaceModel& face;
  const FaceCheckSettings& s;
  const std::string& unit;  // the FAP's curve's
  double k;                 // model units -> unit
  bool uni, head, at_limit;
  const ProbeResult& r;
  int guarded = -1, unguarded = -1;  // at the limits
};

// The checks made at each value of a FAP (conformance/README.md "Face checks"), in the
// order each value's checks are made: which values each one judges, and how.
struct FapValueCheckDef {
  std::string_view id;
  bool (*applies)(const FapValueInput&);
  void (*measure)(const FapValueInput&, Check&);
};

void measure_motion(const FapValueInput& x, Check& c) {
  c.expected = x.r.along_expected * x.k;
  c.measured = x.r.along_measured * x.k;
  c.tolerance = x.r.tolerance * x.k;
  c.unit = x.unit;
  c.pass = x.r.motion_ok && x.r.finite;
  if (!c.pass) c.message = x.r.failure;
}

void measure_locality(const FapValueInput& x, Check& c) {
  c.expected = 0;
  c.measured = x.r.max_leak * x.face.unit_mm;
  c.tolerance = x.r.leak_limit * x.face.unit_mm;
  c.unit = "mm";
  c.pass = x.r.locality_ok && x.r.finite;
  if (!c.pass) c.message = x.r.finite ? x.r.failure : "a position is not finite";
}

void measure_finite(const FapValueInput& x, Check& c) {
  c.pass = x.r.finite;
  if (!c.pass) c.message = "a vertex position is NaN or infinite";
}

void measure_folds(const FapValueInput& x, Check& c) {
  c.expected = 0;
  c.measured = x.s.fold_guard_verdict ? x.guarded : x.unguarded;
  c.tolerance = 0;
  c.unit = "triangles";
  c.pass = c.measured == 0 && x.r.finite;
  c.message = fmt("flipped skin triangles: %d with the fold guard, %d without%s", x.guarded,
                  x.unguarded, x.s.fold_guard_verdict ? "" : " (the verdict: without)");
}

constexpr FapValueCheckDef kFapValueChecks[] = {
    {kFapMotionId, [](const FapValueInput& x) { return !(x.uni && x.r.value < 0); },
     measure_motion},
    {kFapUnidirectionalId, [](const FapValueInput& x) { return x.uni && x.r.value < 0; },
     measure_motion},
    {kFapLocalityId, [](const FapValueInput& x) { return !x.head; }, measure_locality},
    {kFapFiniteId, [](const FapValueInput& x) { return x.at_limit; }, measure_finite},
    {kFapFoldsId, [](const FapValueInput& x) { return x.at_limit; }, measure_folds},
};

// A ramp's step from `a` to `b` (one vertex each), model units.
double step(const float* a, const float* b) {
  return std::sqrt(double(b[0] - a[0]) * (b[0] - a[0]) + double(b[1] - a[1]) * (b[1] - a[1]) +
                   double(b[2] - a[2]) * (b[2] - a[2]));
}

// The verdict driver's pose of every FAP at 0, once per worker, and whether its step from
// the neutral face is finite.
void zero_pose(const face::FaceModel& face, Worker& w) {
  if (!w.zero.empty()) return;
  w.zero.resize(face.positions.size());
  {
    CpuTimer t(w.timings.ramp_apply);
    w.verdict->apply(drive::FapValues{}, w.zero, {});
  }
  ++w.timings.ramp_applies;
  for (size_t v = 0; v < face.vertex_count(); ++v)
    w.zero_finite = w.zero_finite && std::isfinite(step(&face.positions[v * 3], &w.zero[v * 3]));
}

// Continuity over a ramp 0 -> limit in s.ramp_steps steps: each vertex's path, largest step
// and where (w.path, w.max_step, w.max_at). `pose(value, positions)` sees every step's pose
// (so that the values the other checks try can be read off the ramp). False when a
// position is not finite on the ramp.
template <class OnPose>
bool run_ramp(const face::FaceModel& face, Worker& w, int fap, double limit,
              const FaceCheckSettings& s, OnPose&& pose) {
  const size_t nv = face.vertex_count();
  const int steps = std::max(2, s.ramp_steps);
  zero_pose(face, w);  // step 0: value 0, the pose of every FAP there
  w.prev = w.zero;
  w.cur.resize(face.positions.size());
  w.path.assign(nv, 0);
  w.max_step.assign(nv, 0);
  w.max_at.assign(nv, 0);
  bool finite = w.zero_finite;
  for (int k = 1; k <= steps; ++k) {
    drive::FapValues values;
    const double value = limit * k / steps;
    values.at(fap) = value;
    {
      CpuTimer t(w.timings.ramp_apply);
      w.verdict->apply(values, w.cur, {});
    }
    ++w.timings.ramp_applies;
    pose(value, std::span<const float>(w.cur));
    CpuTimer t(w.timings.ramp_steps);
    for (size_t v = 0; v < nv; ++v) {
      const float* a = &w.prev[v * 3];
      const float* b = &w.cur[v * 3];
      if (a[0] == b[0] && a[1] == b[1] && a[2] == b[2]) continue;  // no step (and finite)
      const double d = step(a, b);
      if (!std::isfinite(d)) finite = false;
      w.path[v] += d;
      if (d > w.max_step[v]) w.max_step[v] = d, w.max_at[v] = k;
    }
    std::swap(w.prev, w.cur);
  }
  return finite;
}

// The continuity check of the ramp run_ramp() just ran: the worst ratio of a vertex's
// largest step to its mean step, among vertices that move more than `eps` in all.
Check ramp_check(const face::FaceModel& face, const Worker& w, int fap, double limit, double eps,
                 bool finite, const FaceCheckSettings& s) {
  const size_t nv = face.vertex_count();
  const int steps = std::max(2, s.ramp_steps);
  Check c = check(kFapContinuityId, fap_item(fap), fap, limit);
  c.tolerance = s.jump_factor;
  c.unit = "x mean step";
  if (!finite) {
    c.pass = false;
    c.message = "a position is not finite on the ramp";
    return c;
  }
  double worst = 0;
  size_t worst_v = 0;
  for (size_t v = 0; v < nv; ++v) {
    if (w.path[v] <= eps) continue;
    const double ratio = w.max_step[v] / (w.path[v] / steps);
    if (ratio > worst) worst = ratio, worst_v = v;
  }
  c.measured = worst;
  c.pass = worst <= s.jump_factor;
  if (!c.pass)
    c.message =
        fmt("vertex %zu (%s) jumps %.3g mm at step %d of %d from 0 to %g, %.3g times its "
            "mean step of %.3g mm",
            worst_v, std::string(face::region_name(face.vertex_region[worst_v])).c_str(),
            w.max_step[worst_v] * face.unit_mm, w.max_at[worst_v], steps, limit, worst,
            w.path[worst_v] / steps * face.unit_mm);
  return c;
}

// Every check of one FAP. Each pose is deformed once: the ramps come first, and a value
// the other checks try that is one of a ramp's steps (the limits and the halves, exactly)
// is measured on the ramp's pose.
FapOutcome check_one_fap(const face::FaceModel& face, Worker& w, int fap,
                         const FaceCheckSettings& s) {
  FapOutcome out;
  FapCurve& curve = out.curve;
  const Route& route = drive::standard_routing()[fap - 1];
  curve.fap = fap;
  curve.name = std::string(fapu::fap(fap).name);
  const bool rotation = is_rotation(route.target);
  curve.unit = rotation ? "rad" : "mm";
  const double k = rotation ? 1 : face.unit_mm;  // model units -> the curve's unit
  const drive::MotionMapper& mapper = w.verdict->mapper();
  if (!mapper.routable(fap)) {
    curve.applicable = false;
    curve.reason = mapper.unroutable_reason(fap);
    Check c = check(kFapApplicableId, fap_item(fap), fap);
    c.applicable = false;
    c.message = curve.reason;
    out.checks.push_back(c);
    return out;
  }
  const double range = face_check_range(fap);
  const bool uni = fapu::fap(fap).unidirectional;
  const std::vector<double> fr = fractions(s);
  std::vector<std::optional<ProbeResult>> probed(fr.size());
  auto on_ramp = [&](double value, std::span<const float> positions) {
    for (size_t i = 0; i < fr.size(); ++i)
      if (!probed[i] && fr[i] * range == value) {
        CpuTimer t(w.timings.probe_measure);
        probed[i] = w.verdict_probe->measure(fap, value, positions);
      }
  };
  auto probe = [&](size_t i) -> const ProbeResult& {
    if (!probed[i]) {
      // FapProber::probe is apply + measure: timed apart, as the ramps' are.
      drive::FapValues values;
      values.at(fap) = fr[i] * range;
      {
        CpuTimer t(w.timings.probe_apply);
        w.verdict->apply(values, w.cur, {});
      }
      ++w.timings.probe_applies;
      CpuTimer t(w.timings.probe_measure);
      probed[i] = w.verdict_probe->measure(fap, fr[i] * range, w.cur);
    }
    return *probed[i];
  };

  // Continuity, each direction the FAP has; its threshold scales with the feature point's
  // expected displacement at +range.
  std::vector<Check> continuity;
  for (double sign : {1.0, -1.0}) {
    if (sign < 0 && uni) continue;
    const bool finite = run_ramp(face, w, fap, sign * range, s, on_ramp);
    double limit_expected = 0;  // |expected FP displacement| at +range, model units
    for (size_t i = 0; i < fr.size(); ++i)
      if (fr[i] == 1) limit_expected = probe(i).expected;
    const double eps = std::max(s.leak_tolerance * limit_expected, 1e-9);
    continuity.push_back(ramp_check(face, w, fap, sign * range, eps, finite, s));
  }

  for (size_t i = 0; i < fr.size(); ++i) {
    const double value = fr[i] * range;
    const ProbeResult& r = probe(i);
    out.results.push_back(r);
    FapValueInput x{face, s, curve.unit, k, uni, is_head(route.target), std::abs(fr[i]) == 1, r};
    FapSample sample;
    sample.value = value;
    sample.expected = r.along_expected * k;
    sample.measured = r.along_measured * k;
    sample.folds = r.flipped;
    if (x.at_limit) {
      ProbeResult u;
      {
        CpuTimer t(w.timings.other_apply);
        u = w.other_probe->probe(fap, value);
      }
      ++w.timings.other_applies;
      x.guarded = s.fold_guard_verdict ? r.flipped : u.flipped;
      x.unguarded = s.fold_guard_verdict ? u.flipped : r.flipped;
      sample.folds = x.guarded;
      sample.folds_unguarded = x.unguarded;
    }
    bool pass = true;
    for (const FapValueCheckDef& d : kFapValueChecks) {
      if (!d.applies(x)) continue;
      Check c = check(d.id, fap_item(fap), fap, value);
      d.measure(x, c);
      pass = pass && c.pass;
      out.checks.push_back(std::move(c));
    }
    if (x.at_limit) {
      Pose pose;
      pose.label = fap_item(fap) + " = " + fmt("%g", value);
      pose.kind = "fap";
      pose.fap = fap;
      pose.value = value;
      pose.values.at(fap) = value;
      pose.pass = pass;
      out.poses.push_back(pose);
    }
    sample.pass = pass;
    curve.samples.push_back(sample);
  }
  out.checks.insert(out.checks.end(), continuity.begin(), continuity.end());
  std::sort(curve.samples.begin(), curve.samples.end(),
            [](const FapSample& a, const FapSample& b) { return a.value < b.value; });
  for (const Check& c : out.checks) curve.pass = curve.pass && c.pass;
  return out;
}

// Left/right symmetry of FAP `fap` and its mirrored counterpart: at every value tried,
// the feature point's measured motion mirrors the counterpart's at the mirrored value.
void symmetry_checks(const face::FaceModel& face, int fap, int other,
                     const std::vector<ProbeResult>& a, const std::vector<ProbeResult>& b,
                     const FaceCheckSettings& s, std::vector<Check>& out) {
  const Route& ra = drive::standard_routing()[fap - 1];
  const Route& rb = drive::standard_routing()[other - 1];
  // The mirror M: x -> -x. A translation axis maps to M axis; a rotation axis (a pseudo
  // vector) to -M axis. `sign`: the counterpart's value that mirrors `fap` at +v.
  const bool rot = is_rotation(ra.target);
  const V3 mb = {-rb.axis[0], rb.axis[1], rb.axis[2]};
  double sign = dot(mb, ra.axis);
  if (rot) sign = -sign;
  if (std::abs(std::abs(sign) - 1) > 1e-9) return;  // not mirror images of each other
  const double floor = ConformanceSettings{}.near_zero_fapu0 * face.fapus.get(ra.unit) * 1024;
  for (const ProbeResult& pa : a) {
    const ProbeResult* pb = nullptr;
    for (const ProbeResult& q : b)
      if (q.value == sign * pa.value) pb = &q;
    if (!pb) continue;
    Check c = check(kFapSymmetryId, fap_item(fap) + " / " + std::to_string(other), fap, pa.value);
    c.expected = 0;
    if (rot) {
      // Rotations: the angles turned (the partner's mirrored into this FAP's axis).
      const double err = std::abs(pa.along_measured - sign * pb->along_measured);
      c.measured = err;
      c.tolerance = s.rotation_tolerance * std::abs(pa.along_expected) + 1e-9;
      c.unit = "rad";
      c.pass = std::isfinite(err) && err <= c.tolerance;
      if (!c.pass)
        c.message = fmt("turned %.5g rad; the mirror of FAP %d at %g turned %.5g rad",
                        pa.along_measured, other, pb->value, sign * pb->along_measured);
    } else {
      // Translations: the feature point's motion against the partner's, mirrored.
      const V3 mirrored = {-pb->fp_displacement[0], pb->fp_displacement[1], pb->fp_displacement[2]};
      const double err = norm(pa.fp_displacement - mirrored);
      const double size = std::max(norm(pa.fp_displacement), norm(mirrored));
      c.measured = err * face.unit_mm;
      c.tolerance = std::max(s.displacement_tolerance * size, floor) * face.unit_mm;
      c.unit = "mm";
      c.pass = std::isfinite(err) && c.measured <= c.tolerance;
      if (!c.pass)
        c.message =
            fmt("feature point motion %.4g mm vs the mirror of FAP %d at %g: differs by %.4g mm",
                norm(pa.fp_displacement) * face.unit_mm, other, pb->value, err * face.unit_mm);
    }
    out.push_back(c);
  }
}

// ---- visemes and expressions ---------------------------------------------------------

struct PoseMeasure {
  const face::FaceModel& face;
  std::span<const float> out;
  V3 neutral(std::string_view n) const { return fp_neutral(face, n); }
  V3 moved(std::string_view n) const {
    const auto& p = fp(face, n);
    const size_t v = static_cast<size_t>(p.vertex);
    return {out[v * 3], out[v * 3 + 1], out[v * 3 + 2]};
  }
  V3 d(std::string_view n) const { return moved(n) - neutral(n); }
  bool has(std::string_view n) const {
    const auto& p = fp(face, n);
    return p.present && p.vertex >= 0;
  }
};

struct Criterion {
  const char* what;
  std::vector<std::string_view> needs;    // feature points (vertices) it measures
  bool at_least;                          // measured >= threshold, else <=
  double threshold_es;                    // threshold, fraction of ES0
  double (*measure)(const PoseMeasure&);  // model units
  bool tongue = false;                    // needs the tongue part
};

double jaw_open(const PoseMeasure& m) {
  return -m.d("2.1")[1];
}
double inner_gap(const PoseMeasure& m) {
  return m.moved("2.2")[1] - m.moved("2.3")[1];
}
double gap_change(const PoseMeasure& m) {
  return inner_gap(m) - (m.neutral("2.2")[1] - m.neutral("2.3")[1]);
}
double width_change(const PoseMeasure& m) {
  return m.d("8.3")[0] - m.d("8.4")[0];
}
// The lips' forward motion where push_t_lip / push_b_lip (FAPs 17, 16) act: 2.2 and 2.3.
double protrusion(const PoseMeasure& m) {
  return 0.5 * (m.d("2.2")[2] + m.d("2.3")[2]);
}
double lower_lip_rise(const PoseMeasure& m) {
  return m.d("8.2")[1] - m.d("2.1")[1];
}
double inner_lower_lip_rise(const PoseMeasure& m) {
  return m.d("2.3")[1] - m.d("2.1")[1];
}
double tip_rise(const PoseMeasure& m) {
  return m.d("6.1")[1] - m.d("9.11")[1];
}
double tip_forward(const PoseMeasure& m) {
  return m.d("6.1")[2] - m.d("9.11")[2];
}
double body_rise(const PoseMeasure& m) {
  return m.d("6.2")[1] - m.d("9.11")[1];
}
double corners_up(const PoseMeasure& m) {
  return std::min(m.d("8.3")[1], m.d("8.4")[1]);
}
double inner_brows_up(const PoseMeasure& m) {
  return std::min(m.d("4.1")[1], m.d("4.2")[1]);
}
double inner_brows_down(const PoseMeasure& m) {
  return std::max(m.d("4.1")[1], m.d("4.2")[1]);
}
double brows_together(const PoseMeasure& m) {
  return m.d("4.1")[0] - m.d("4.2")[0];
}
double brows_up(const PoseMeasure& m) {
  return std::min(m.d("4.3")[1], m.d("4.4")[1]);
}
double upper_lip_up(const PoseMeasure& m) {
  return m.d("8.1")[1];
}
double largest_motion(const PoseMeasure& m) {
  double worst = 0;
  for (const auto& info : fapu::feature_points())
    if (m.has(info.name)) worst = std::max(worst, norm(m.d(info.name)));
  return worst;
}

constexpr double kMoves = 0.01;  // "moves": 1% of ES0 (about 0.6 mm) in the right direction

const Criterion kInnerLipsOpen{"inner lips open", {"2.2", "2.3"}, true, kMoves, gap_change};
const Criterion kLipsSpread{"lip corners spread", {"8.3", "8.4"}, true, kMoves, width_change};
const Criterion kLipsRounded{
    "lips rounded (corners in)", {"8.3", "8.4"}, false, -kMoves, width_change};
const Criterion kLipsForward{"lips protruded (2.2, 2.3)", {"2.2", "2.3"}, true, kMoves, protrusion};
const Criterion kTipUp{
    "tongue tip raised (against the lower teeth)", {"6.1", "9.11"}, true, kMoves, tip_rise, true};

std::vector<Criterion> viseme_criteria(int v) {
  switch (v) {
    case 0:
      return {{"nothing moves", {}, false, 0.001, largest_motion}};
    case 1:
      return {{"inner lips closed", {"2.2", "2.3"}, false, 0.02, inner_gap}};
    case 2:
      return {{"inner lower lip 2.3 raised toward the upper teeth (against the chin)",
               {"2.3", "2.1"},
               true,
               kMoves,
               inner_lower_lip_rise},
              {"outer lower lip 8.2 raised toward the upper teeth (against the chin)",
               {"8.2", "2.1"},
               true,
               kMoves,
               lower_lip_rise}};
    case 3:
      return {{"tongue tip forward", {"6.1", "9.11"}, true, kMoves, tip_forward, true}};
    case 4:
      return {kTipUp};
    case 5:
      return {{"tongue body raised", {"6.2", "9.11"}, true, kMoves, body_rise, true}};
    case 6:
      return {kLipsForward};
    case 7:
      return {{"jaw nearly closed", {"2.1"}, false, 0.05, jaw_open}, kLipsSpread};
    case 8:
      return {kTipUp};
    case 9:
      return {kLipsRounded};
    case 10:
      return {{"jaw open", {"2.1"}, true, 0.1, jaw_open}, kInnerLipsOpen};
    case 11:
      return {kInnerLipsOpen, kLipsSpread};
    case 12:
      return {kLipsSpread};
    case 13:
      return {kLipsRounded, kInnerLipsOpen};
    case 14:
      return {kLipsRounded, kLipsForward};
  }
  return {};
}

std::vector<Criterion> expression_criteria(int e) {
  switch (e) {
    case 1:
      return {
          {"lip corners raised", {"8.3", "8.4"}, true, kMoves, corners_up},
          {"lip corners pulled back toward the ears", {"8.3", "8.4"}, true, kMoves, width_change}};
    case 2:
      return {{"inner eyebrows raised", {"4.1", "4.2"}, true, kMoves, inner_brows_up}};
    case 3:
      return {{"inner eyebrows lowered", {"4.1", "4.2"}, false, -kMoves, inner_brows_down},
              {"eyebrows drawn together", {"4.1", "4.2"}, false, -kMoves, brows_together}};
    case 4:
      return {{"inner eyebrows raised", {"4.1", "4.2"}, true, kMoves, inner_brows_up},
              {"eyebrows raised", {"4.3", "4.4"}, true, kMoves, brows_up}};
    case 5:
      return {{"upper lip raised", {"8.1"}, true, kMoves, upper_lip_up}};
    case 6:
      return {{"eyebrows raised", {"4.3", "4.4"}, true, kMoves, brows_up},
              {"jaw open", {"2.1"}, true, kMoves, jaw_open}};
  }
  return {};
}

// Whether criterion `cr` can be judged on the face; if not, `c` is not applicable and says
// why.
bool criterion_applicable(const Criterion& cr, const PoseMeasure& m, bool has_tongue, Check& c) {
  std::string missing;
  for (std::string_view p : cr.needs)
    if (!m.has(p)) missing += (missing.empty() ? "" : ", ") + std::string(p);
  if (cr.tongue && !has_tongue) {
    c.applicable = false;
    c.message = "the face has no tongue part";
  } else if (!missing.empty()) {
    c.applicable = false;
    c.message = "the face lacks feature point " + missing;
  }
  return c.applicable;
}

// Criterion `cr` judged on the pose (ES0 `es0`, model units) into `c`; returns what it
// measured (model units).
double judge_criterion(const Criterion& cr, const PoseMeasure& m, double es0, Check& c) {
  const double measured = cr.measure(m);
  const double mm = m.face.unit_mm;
  c.measured = measured * mm;
  c.expected = cr.threshold_es * es0 * mm;
  c.pass = cr.at_least ? measured >= cr.threshold_es * es0 : measured <= cr.threshold_es * es0;
  c.message =
      fmt("must be %s %.3g mm (%g ES0)", cr.at_least ? ">=" : "<=", c.expected, cr.threshold_es);
  return measured;
}

bool all_finite(std::span<const float> positions) {
  bool finite = true;
  for (float x : positions) finite = finite && std::isfinite(x);
  return finite;
}

void high_level_checks(const face::FaceModel& face, drive::Driver& driver,
                       const FaceCheckSettings& s, FaceCheck& out) {
  const drive::HighLevelTable& table =
      s.driver.resolve.table ? *s.driver.resolve.table : drive::HighLevelTable::standard();
  const double es0 = es0_of(face);
  std::vector<float> positions(face.positions.size());
  const bool has_tongue = face.find_part(face::PartKind::kTongue) >= 0;
  for (int kind = 0; kind < 2; ++kind) {
    const int count = kind == 0 ? fapu::kNumVisemes : fapu::kNumExpressions;
    for (int n = kind == 0 ? 0 : 1; n < count; ++n) {
      const drive::FapValues& values = kind == 0 ? table.visemes[static_cast<size_t>(n)]
                                                 : table.expressions[static_cast<size_t>(n)];
      driver.apply(values, positions, {});
      const bool finite = all_finite(positions);
      const std::string name(kind == 0 ? fapu::visemes()[static_cast<size_t>(n)].name
                                       : fapu::expressions()[static_cast<size_t>(n)].name);
      Pose pose;
      pose.kind = kind == 0 ? "viseme" : "expression";
      pose.number = n;
      pose.label = pose.kind + " " + std::to_string(n) + " " + name;
      pose.values = values;
      const PoseMeasure m{face, positions};
      for (const Criterion& cr : kind == 0 ? viseme_criteria(n) : expression_criteria(n)) {
        Check c = check(kind == 0 ? kVisemeId : kExpressionId, pose.label + ": " + cr.what, 0, n);
        c.unit = "mm";
        if (!criterion_applicable(cr, m, has_tongue, c)) {
          // not applicable: c says why
        } else if (!std::isfinite(es0)) {
          c.pass = false;
          c.message = "no ES0 to scale the criterion";
        } else if (!finite) {
          c.pass = false;
          c.message = "a vertex position is NaN or infinite";
        } else {
          judge_criterion(cr, m, es0, c);
          if (!c.pass) c.message = fmt("measured %.3g mm; ", c.measured) + c.message;
        }
        pose.pass = pose.pass && c.pass;
        out.report.add(c);
      }
      out.poses.push_back(pose);
    }
  }
}

// A temporary folder for the coefficient cache of a face without a source file, removed
// when the check ends (so the workers' drivers load what the first one computed).
struct TempDir {
  std::string path;
  TempDir() {
    std::error_code ec;
    std::string tmpl = (std::filesystem::temp_directory_path(ec) / "m4face-check-XXXXXX").string();
    if (ec) tmpl = "/tmp/m4face-check-XXXXXX";
    if (mkdtemp(tmpl.data())) path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

drive::DriverSettings driver_settings(const FaceCheckSettings& s, bool guard,
                                      const std::string& temp_cache) {
  drive::DriverSettings ds = s.driver;
  ds.deform.fold_guard = guard;
  // No folder given: a temporary one for this check's drivers, never the face's folder
  // (it may be read-only or shared; the command passes the user's cache folder).
  if (ds.deform.cache_dir.empty()) ds.deform.cache_dir = temp_cache;
  return ds;
}

// ---- muscle expressions ----------------------------------------------------------------

// The built-in muscle expressions (drive::builtin_expressions) on the face's default
// muscle set, through the muscle driver in its default mode (control points, then the
// DFFD), at weight 1 and s.muscle_overfull: muscle.folds counts the flipped skin triangles
// (fold guard as judged; the other way in the message) and NaN; muscle.motion applies the
// criteria of the FAP 2 expression it stands for (as hl.expression), and bounds every
// feature point's motion: kMuscleMaxMotionEs of ES0 at weight 1; over-full at weight w,
// kMuscleOverfullGrowth x w its motion at weight 1 (+ 1% ES0), and each criterion's motion
// at least what weight 1 gave (a muscle pulled harder does not move the point back). The
// linear muscles and sphincters are linear in c below their strain cap, but the jaw
// channel drives the chin's descent, and a lip point turning about the jaw hinge moves
// faster than the chin (8.2 and 6.1 by 1.1 x on the default head at x2): 1.25 x allows that and
// catches a fold guard or a strain cap that amplifies motion.
constexpr double kMuscleMaxMotionEs = 0.5;
constexpr double kMuscleOverfullGrowth = 1.25;

void muscle_checks(const face::FaceModel& face, const FaceCheckSettings& s,
                   const std::string& temp_cache, FaceCheck& out) {
  auto not_applicable = [&](const std::string& why) {
    for (const char* id : {kMuscleFoldsId, kMuscleMotionId}) {
      Check c = check(id, "muscle expressions");
      c.applicable = false;
      c.message = why;
      out.report.add(c);
    }
  };
  auto set = drive::default_muscle_set(face);
  if (!set.ok()) return not_applicable("no default muscle set: " + set.error().to_string());
  auto verdict =
      drive::MuscleDriver::create(face, *set, driver_settings(s, s.fold_guard_verdict, temp_cache));
  if (!verdict.ok()) return not_applicable("no muscle driver: " + verdict.error().to_string());
  auto other = drive::MuscleDriver::create(face, *set,
                                           driver_settings(s, !s.fold_guard_verdict, temp_cache));
  if (!other.ok()) return not_applicable("no muscle driver: " + other.error().to_string());
  const FapProber prober((*verdict)->fap_driver());
  const double es0 = es0_of(face);
  const double mm = face.unit_mm;
  std::vector<float> pos(face.positions.size()), pos_other(face.positions.size());
  std::vector<double> c(set->size());
  for (const drive::MuscleExpression& e : drive::builtin_expressions().expressions) {
    const int number = drive::fap_expression_number(e.name);
    std::vector<double> at_full;  // each criterion's motion at weight 1
    std::vector<double> fp_full;  // each feature point's motion at weight 1
    for (double w : {1.0, s.muscle_overfull}) {
      std::fill(c.begin(), c.end(), 0.0);
      const std::string item = fmt("muscle expression %s x%g", e.name.c_str(), w);
      if (Status st = drive::add_muscle_expression(*set, e, w, c); !st.ok()) {
        Check f = check(kMuscleFoldsId, item);
        f.pass = false;
        f.message = st.error().to_string();
        out.report.add(f);
        continue;
      }
      (*verdict)->apply(c, drive::FapValues{}, pos, {});
      (*other)->apply(c, drive::FapValues{}, pos_other, {});
      const bool finite = all_finite(pos);
      const int flips = finite ? prober.count_flips(pos) : 0;
      const int flips_other = prober.count_flips(pos_other);
      Check f = check(kMuscleFoldsId, item, 0, w);
      f.expected = 0;
      f.measured = flips;
      f.tolerance = 0;
      f.unit = "triangles";
      f.pass = finite && flips == 0;
      f.message = finite ? fmt("flipped skin triangles: %d with the fold guard, %d without%s",
                               s.fold_guard_verdict ? flips : flips_other,
                               s.fold_guard_verdict ? flips_other : flips,
                               s.fold_guard_verdict ? "" : " (the verdict: without)")
                         : "a vertex position is NaN or infinite";
      out.report.add(f);

      const PoseMeasure m{face, pos};
      // Weight 1: every feature point within kMuscleMaxMotionEs of ES0. Over-full: none
      // moves more than the weight times its motion at weight 1 (the muscles are linear in
      // the contraction up to their strain cap; nothing downstream may amplify them).
      Check b =
          check(kMuscleMotionId,
                item + (w == 1.0 ? fmt(": every feature point within %g ES0", kMuscleMaxMotionEs)
                                 : fmt(": every feature point within %g x %g its motion at 1",
                                       kMuscleOverfullGrowth, w)),
                0, w);
      b.unit = "mm";
      if (!finite || !std::isfinite(es0)) {
        b.pass = false;
        b.message = finite ? "no ES0 to scale the bound" : "a vertex position is NaN or infinite";
      } else if (w == 1.0) {
        fp_full.clear();
        for (const auto& info : fapu::feature_points())
          fp_full.push_back(m.has(info.name) ? norm(m.d(info.name)) : 0.0);
        std::string largest;
        double most = -1;
        for (const auto& info : fapu::feature_points())
          if (m.has(info.name) && norm(m.d(info.name)) > most)
            most = norm(m.d(info.name)), largest = std::string(info.name);
        b.measured = most * mm;
        b.tolerance = kMuscleMaxMotionEs * es0 * mm;
        b.pass = b.measured <= b.tolerance;
        b.message = fmt("largest feature point motion: %s, %.3g mm", largest.c_str(), b.measured);
      } else {
        double worst = -1e300, worst_ratio = 0, beyond_moved = 0, beyond_full = 0;
        std::string worst_name, beyond;
        size_t k = 0;
        for (const auto& info : fapu::feature_points()) {
          const double full = k < fp_full.size() ? fp_full[k] : 0.0;
          ++k;
          if (!m.has(info.name)) continue;
          const double moved = norm(m.d(info.name));
          if (moved - kMuscleOverfullGrowth * w * full > worst)
            worst = moved - kMuscleOverfullGrowth * w * full, beyond = std::string(info.name),
            beyond_moved = moved, beyond_full = full;
          if (full > kMoves * es0 && moved / (w * full) > worst_ratio)
            worst_ratio = moved / (w * full), worst_name = std::string(info.name);
        }
        b.expected = 0;
        b.measured = std::max(0.0, worst) * mm;
        b.tolerance = kMoves * es0 * mm;
        b.pass = b.measured <= b.tolerance;
        b.message =
            fmt("the most beyond %g x: %s, %.3g mm at %g, %.3g mm at 1; fastest "
                "growing of the points moving 1%% ES0 at 1: %s, %.3g x %g its motion",
                kMuscleOverfullGrowth, beyond.c_str(), beyond_moved * mm, w, beyond_full * mm,
                worst_name.c_str(), worst_ratio, w);
      }
      out.report.add(b);
      const std::vector<Criterion> criteria = expression_criteria(number);
      for (size_t k = 0; k < criteria.size(); ++k) {
        const Criterion& cr = criteria[k];
        Check d = check(kMuscleMotionId, item + ": " + cr.what, 0, w);
        d.unit = "mm";
        if (!criterion_applicable(cr, m, true, d)) {  // (no expression criterion is the tongue's)
          out.report.add(d);
          continue;
        }
        if (!finite || !std::isfinite(es0)) {
          d.pass = false;
          d.message = finite ? "no ES0 to scale the criterion" : "a vertex position is NaN";
          out.report.add(d);
          continue;
        }
        const double measured = judge_criterion(cr, m, es0, d);
        if (w == 1.0) {
          at_full.push_back(measured);
        } else if (k < at_full.size()) {
          // Over-full: no less motion the right way than at weight 1 (1% of ES0 slack).
          const double full = at_full[k];
          const bool more =
              cr.at_least ? measured >= full - kMoves * es0 : measured <= full + kMoves * es0;
          if (!more) {
            d.pass = false;
            d.message += fmt(", and at least the %.3g mm of weight 1", full * mm);
          } else {
            d.message += fmt(", and at least the %.3g mm of weight 1", full * mm);
          }
        }
        if (!d.pass) d.message = fmt("measured %.3g mm; ", d.measured) + d.message;
        out.report.add(d);
      }
    }
  }
}

// The rule regions of `face` (compute_regions without the face file's overrides).
std::vector<face::Region> rule_regions(const face::FaceModel& face) {
  face::FaceModel copy;
  copy.positions = face.positions;
  copy.triangles = face.triangles;
  copy.topology = face.topology;
  copy.vertex_part = face.vertex_part;
  copy.parts = face.parts;
  copy.feature_points = face.feature_points;
  copy.fapus = face.fapus;
  copy.unit_mm = face.unit_mm;
  copy.vertex_region = face.vertex_region;
  if (!face::compute_regions(copy).ok()) return face.vertex_region;
  return copy.vertex_region;
}

// Axis and angle of the head rotation Ry(yaw) Rx(pitch) Rz(roll) (the deformer's order).
void head_axis_angle(const deform::RigidMotion& m, V3& axis, double& angle) {
  auto rx = [](double a) {
    return std::array<V3, 3>{V3{1, 0, 0}, V3{0, std::cos(a), -std::sin(a)},
                             V3{0, std::sin(a), std::cos(a)}};
  };
  auto ry = [](double a) {
    return std::array<V3, 3>{V3{std::cos(a), 0, std::sin(a)}, V3{0, 1, 0},
                             V3{-std::sin(a), 0, std::cos(a)}};
  };
  auto rz = [](double a) {
    return std::array<V3, 3>{V3{std::cos(a), -std::sin(a), 0}, V3{std::sin(a), std::cos(a), 0},
                             V3{0, 0, 1}};
  };
  auto mul = [](const std::array<V3, 3>& a, const std::array<V3, 3>& b) {
    std::array<V3, 3> r{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) r[i][j] += a[i][k] * b[k][j];
    return r;
  };
  const auto r = mul(ry(m.head_yaw), mul(rx(m.head_pitch), rz(m.head_roll)));
  const double c = std::clamp((r[0][0] + r[1][1] + r[2][2] - 1) / 2, -1.0, 1.0);
  angle = std::acos(c);
  axis = {r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]};
  const double n = norm(axis);
  if (n < 1e-12) {
    angle = 0;  // no rotation (or exactly half a turn, which no FAP range reaches)
    axis = {0, 0, 0};
    return;
  }
  axis = {axis[0] / n, axis[1] / n, axis[2] / n};
}

}  // namespace

double face_check_range(int fap) {
  return conformance_range(fap);
}

void check_feature_points(const face::FaceModel& face, const FaceCheckSettings& s, Report& report) {
  const double mm = face.unit_mm;
  // Presence: every point, then one line listing every missing one.
  std::string missing_required, missing_optional;
  for (const auto& info : fapu::feature_points()) {
    const bool required = required_point(info.name);
    const bool present = fp(face, info.name).present;
    Check c = check(kFpPresentId, fp_item(info.name));
    c.pass = present || !required;
    if (!present) {
      std::string& list = required ? missing_required : missing_optional;
      list += (list.empty() ? "" : " ") + std::string(info.name);
      if (required) {
        c.message = "missing (required: the FAPUs or the regions need it)";
      } else {
        c.applicable = false;
        c.message = "missing (optional: the FAPs that move it are not applicable)";
      }
    }
    report.add(c);
  }
  Check all = check(kFpPresentId, "every required feature point");
  all.pass = missing_required.empty();
  all.message =
      missing_required.empty() && missing_optional.empty()
          ? "all 84 present"
          : "missing: required [" + missing_required + "], optional [" + missing_optional + "]";
  report.add(all);

  const double es0 = es0_of(face);
  const double x0 = midline_x(face);
  const double tol = s.mirror_tolerance * es0;
  for (std::string_view left : kLeftPoints) {
    const std::string_view right = face::mirror_feature_point(left);
    const auto& pl = fp(face, left);
    const auto& pr = fp(face, right);
    for (int side = 0; side < 2; ++side) {
      const auto& p = side == 0 ? pl : pr;
      if (!p.present) continue;
      Check c = check(kFpSideId, fp_item(side == 0 ? left : right) +
                                     (side == 0 ? ", the face's left" : ", the face's right"));
      const double off = p.position.x - x0;
      c.measured = off * mm;
      c.unit = "mm";
      c.pass = side == 0 ? off > 0 : off < 0;
      c.message = side == 0 ? "must lie on +x of the midline" : "must lie on -x of the midline";
      if (!c.pass)
        c.message += fmt(" (%.3g mm from it): swapped with %s, or the mesh mirrored", off * mm,
                         std::string(side == 0 ? right : left).c_str());
      report.add(c);
    }
    if (!pl.present || !pr.present) continue;
    Check c =
        check(kFpMirrorId, "feature points " + std::string(left) + " / " + std::string(right));
    const V3 a = fp_neutral(face, left);
    V3 b = fp_neutral(face, right);
    b[0] = 2 * x0 - b[0];
    c.expected = 0;
    c.unit = "mm";
    if (!std::isfinite(es0)) {
      c.applicable = false;
      c.message = "no ES0 (the pupils 3.5 / 3.6) to scale the tolerance";
    } else {
      c.measured = norm(a - b) * mm;
      c.tolerance = tol * mm;
      c.pass = norm(a - b) <= tol;
      if (!c.pass)
        c.message = fmt("%s is %.3g mm from the mirror image of %s (> %.3g mm = %g ES0)",
                        std::string(left).c_str(), c.measured, std::string(right).c_str(),
                        c.tolerance, s.mirror_tolerance);
    }
    report.add(c);
  }
  for (const auto& info : fapu::feature_points()) {
    if (!face::is_midline_feature_point(info.name) || !fp(face, info.name).present) continue;
    Check c = check(kFpMidlineId, fp_item(info.name));
    c.expected = 0;
    c.unit = "mm";
    if (!std::isfinite(es0)) {
      c.applicable = false;
      c.message = "no ES0 (the pupils 3.5 / 3.6) to scale the tolerance";
    } else {
      const double off = fp(face, info.name).position.x - x0;
      c.measured = off * mm;
      c.tolerance = tol * mm;
      c.pass = std::abs(off) <= tol;
      if (!c.pass)
        c.message = fmt("%.3g mm off the midline (> %.3g mm = %g ES0)", c.measured, c.tolerance,
                        s.mirror_tolerance);
    }
    report.add(c);
  }

  // FAPUs.
  fapu::FeaturePointSet set;
  for (size_t i = 0; i < set.size(); ++i)
    if (face.feature_points[i].present) set[i] = face.feature_points[i].position;
  auto fapus = fapu::compute_fapus(set);
  for (const Band& b : kBands) {
    Check c = check(kFapuRatioId, b.name);
    c.expected = 0.5 * (b.lo + b.hi);
    c.tolerance = 0.5 * (b.hi - b.lo);
    if (!fapus.ok()) {
      c.pass = false;
      c.message = "no FAPUs: " + fapus.error().message;
    } else {
      c.measured = fapus->get(b.unit) / fapus->es;
      c.pass = c.measured >= b.lo && c.measured <= b.hi;
      c.message = fmt("human band %g..%g", b.lo, b.hi);
      if (!c.pass) c.message = "outside the " + c.message + ": a misplaced or swapped point?";
    }
    report.add(c);
  }
  Check c = check(kFapuScaleId, "ES0 in millimetres (unit_mm)");
  c.expected = 0.5 * (kEsMinMm + kEsMaxMm);
  c.tolerance = 0.5 * (kEsMaxMm - kEsMinMm);
  c.unit = "mm";
  if (!fapus.ok()) {
    c.pass = false;
    c.message = "no FAPUs: " + fapus.error().message;
  } else {
    c.measured = fapus->es * 1024 * mm;
    c.pass = c.measured >= kEsMinMm && c.measured <= kEsMaxMm;
    c.message = fmt("human eye separation %g..%g mm", kEsMinMm, kEsMaxMm);
    if (!c.pass) c.message = "outside the " + c.message + fmt(": is unit_mm (%g) right?", mm);
  }
  report.add(c);
}

Result<LoadedFace> load_face_for_check(const std::string& path,
                                       const std::function<void(const std::string&)>& warn,
                                       bool complete) {
  face::LoadOptions lo;
  lo.warn = warn;
  const bool is_default = path == "default";
  auto f = is_default ? face::load_default_face(lo) : face::load_face(path, lo);
  LoadedFace out;
  out.report.kind = "face";
  Check c = check(kFaceLoadId, is_default ? face::default_face_path() : path);
  std::vector<std::string> completed;
  if (f.ok() && complete) {
    face::CompleteOptions co;
    co.warn = warn;
    auto added = face::complete_face(*f, co);
    if (!added.ok()) return added.error();
    completed = std::move(added).value();
  }
  if (f.ok()) {
    out.face = std::move(*f);
    c.message = fmt("%zu vertices, %zu triangles, %zu parts", out.face.vertex_count(),
                    out.face.triangle_count(), out.face.parts.size());
    if (!completed.empty()) {
      c.message += "; completed with";
      for (const std::string& n : completed) c.message += " " + n;
    }
    out.report.add(c);
    return out;
  }
  const ErrorKind kind = f.error().kind;
  if (kind != ErrorKind::kMissing && kind != ErrorKind::kInvalid) return f.error();
  // Refused for its feature points or FAPUs: load without them, to list every problem.
  lo.require_feature_points = false;
  lo.warn = {};
  auto g = is_default ? face::load_default_face(lo) : face::load_face(path, lo);
  if (!g.ok()) return f.error();
  out.face = std::move(*g);
  out.drivable = false;
  c.pass = false;
  c.message = "the face loader refuses it: " + f.error().to_string() +
              " (the FAP checks cannot run; the feature point checks say why)";
  out.report.add(c);
  return out;
}

Result<FaceCheck> check_face(const face::FaceModel& face, const FaceCheckSettings& s) {
  const auto start = std::chrono::steady_clock::now();
  FaceCheck out;
  out.report.kind = "face";
  out.report.subject = face.source.empty() ? face.name : face.source;
  check_feature_points(face, s, out.report);

  std::vector<int> faps = s.faps;
  if (faps.empty())
    for (int f = 3; f <= fapu::kNumFaps; ++f) faps.push_back(f);
  std::erase_if(faps, [](int f) { return f < 3 || f > fapu::kNumFaps; });
  std::sort(faps.begin(), faps.end());
  faps.erase(std::unique(faps.begin(), faps.end()), faps.end());

  // The tasks: every FAP, the visemes and expressions, the muscle expressions (on their
  // own drivers: started first, as they start with building them).
  enum class Task { kFap, kHighLevel, kMuscles };
  struct Job {
    Task task;
    size_t fap_index = 0;
  };
  std::vector<Job> jobs;
  if (s.muscles) jobs.push_back({Task::kMuscles});
  for (size_t i = 0; i < faps.size(); ++i) jobs.push_back({Task::kFap, i});
  jobs.push_back({Task::kHighLevel});

  unsigned threads = s.threads > 0 ? static_cast<unsigned>(s.threads)
                                   : std::max(1u, std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1u, static_cast<unsigned>(jobs.size()));

  TempDir temp;
  ConformanceSettings cs;
  cs.fractions = fractions(s);
  cs.displacement_tolerance = s.displacement_tolerance;
  cs.rotation_tolerance = s.rotation_tolerance;
  cs.leak_tolerance = s.leak_tolerance;
  cs.reference_regions = rule_regions(face);

  // One worker per thread, each with its own drivers (a Deformer is for one thread). The
  // first driver is built alone (it may compute the coefficients and fill the cache),
  // the others in their threads (from the cache).
  std::vector<Worker> workers(threads);
  std::vector<Status> made(threads);
  auto make = [&](size_t t) {
    Worker& w = workers[t];
    CpuTimer timer(w.timings.drivers_workers);
    for (bool verdict : {true, false}) {
      std::unique_ptr<drive::Driver>& d = verdict ? w.verdict : w.other;
      if (d) continue;
      const bool guard = verdict ? s.fold_guard_verdict : !s.fold_guard_verdict;
      auto r = drive::Driver::create(face, driver_settings(s, guard, temp.path));
      if (!r.ok()) {
        made[t] = r.error();
        return;
      }
      d = std::move(*r);
    }
    w.verdict_probe = std::make_unique<FapProber>(*w.verdict, cs);
    w.other_probe = std::make_unique<FapProber>(*w.other, cs);
  };
  {
    Result<std::unique_ptr<drive::Driver>> first = Error{};
    {
      CpuTimer timer(workers[0].timings.drivers_first);
      first = drive::Driver::create(face, driver_settings(s, s.fold_guard_verdict, temp.path));
    }
    if (!first.ok()) return first.error();
    workers[0].verdict = std::move(*first);
    std::vector<std::jthread> pool;
    for (size_t t = 1; t < threads; ++t) pool.emplace_back(make, t);
    make(0);
  }
  for (const Status& st : made)
    if (!st.ok()) return st.error();

  std::vector<FapOutcome> outcomes(faps.size());
  std::vector<double> fap_seconds(faps.size(), 0);
  FaceCheck high_level, muscles;
  std::atomic<size_t> next{0};
  std::mutex progress_mutex;
  auto run = [&](Worker& w) {
    for (size_t j = next++; j < jobs.size(); j = next++) {
      switch (jobs[j].task) {
        case Task::kFap: {
          const size_t i = jobs[j].fap_index;
          if (s.progress) {
            std::lock_guard lock(progress_mutex);
            s.progress(fap_item(faps[i]));
          }
          CpuTimer timer(fap_seconds[i]);
          outcomes[i] = check_one_fap(face, w, faps[i], s);
          break;
        }
        case Task::kHighLevel: {
          CpuTimer timer(w.timings.high_level);
          high_level_checks(face, *w.verdict, s, high_level);
          break;
        }
        case Task::kMuscles: {
          CpuTimer timer(w.timings.muscles);
          muscle_checks(face, s, temp.path, muscles);
          break;
        }
      }
    }
  };
  {
    std::vector<std::jthread> pool;
    for (size_t t = 1; t < workers.size(); ++t) pool.emplace_back(run, std::ref(workers[t]));
    run(workers[0]);
  }

  std::vector<Check> symmetry;
  for (size_t i = 0; i < faps.size(); ++i) {
    const int other = fapu::lr_counterpart(faps[i]);
    if (other <= faps[i]) continue;
    auto it = std::find(faps.begin(), faps.end(), other);
    if (it == faps.end()) continue;
    const FapOutcome& b = outcomes[static_cast<size_t>(it - faps.begin())];
    if (!outcomes[i].curve.applicable || !b.curve.applicable) continue;
    symmetry_checks(face, faps[i], other, outcomes[i].results, b.results, s, symmetry);
  }

  // The FAP checks in the order of their definitions, each in FAP order (the summary
  // lists groups in order of first appearance).
  for (const CheckDef& d : kChecks) {
    for (const FapOutcome& o : outcomes)
      for (const Check& c : o.checks)
        if (c.id == d.id) out.report.add(c);
    for (const Check& c : symmetry)
      if (c.id == d.id) out.report.add(c);
  }

  // Symmetry failures fail both FAPs' curves.
  for (FapOutcome& o : outcomes) {
    for (const Check& c : symmetry)
      if (!c.pass && (c.fap == o.curve.fap || fapu::lr_counterpart(c.fap) == o.curve.fap))
        o.curve.pass = false;
    out.faps.push_back(o.curve);
  }
  std::vector<Pose> fail_poses, pass_poses;
  for (const FapOutcome& o : outcomes)
    for (const Pose& p : o.poses) (p.pass ? pass_poses : fail_poses).push_back(p);
  out.poses = fail_poses;
  out.poses.insert(out.poses.end(), pass_poses.begin(), pass_poses.end());

  // Then the visemes and expressions, then the muscle expressions.
  for (const Check& c : high_level.report.checks) out.report.add(c);
  out.poses.insert(out.poses.end(), high_level.poses.begin(), high_level.poses.end());
  for (const Check& c : muscles.report.checks) out.report.add(c);

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  FaceCheckTimings& tm = out.timings;
  for (const Worker& w : workers) tm += w.timings;
  for (size_t i = 0; i < faps.size(); ++i) tm.per_fap.emplace_back(faps[i], fap_seconds[i]);
  tm.wall = seconds;
  int applicable = 0;
  for (const FapCurve& c : out.faps) applicable += c.applicable;
  out.report.notes.push_back(fmt("face: %zu vertices, %zu triangles, %zu parts; ES0 %.4g mm",
                                 face.vertex_count(), face.triangle_count(), face.parts.size(),
                                 es0_of(face) * face.unit_mm));
  out.report.notes.push_back(fmt(
      "FAPs: %zu checked, %d applicable, %zu values each, ramps of %d steps; verdict with the fold "
      "guard %s (the fold counts of the other way are in each fap.folds message)",
      faps.size(), applicable, fractions(s).size(), std::max(2, s.ramp_steps),
      s.fold_guard_verdict ? "on" : "off"));
  out.report.notes.push_back(fmt("checked in %.2f s on %u threads", seconds, threads));
  return out;
}

Status check_face_stream(const face::FaceModel& face, codec::FapStream& stream,
                         const FaceCheckSettings& s, FaceCheck& out) {
  TempDir temp;
  auto driver = drive::Driver::create(face, driver_settings(s, s.fold_guard_verdict, temp.path));
  if (!driver.ok()) return driver.error();
  FapProber prober(**driver);
  std::vector<float> positions(face.positions.size());
  codec::FapFrame frame{};
  constexpr size_t kListed = 50;
  size_t listed = 0;
  for (int64_t index = 0;; ++index) {
    auto more = stream.next(frame);
    if (!more.ok()) return more.error();
    if (!*more) break;
    (*driver)->apply(frame, positions, {});
    ++out.frames_checked;
    bool finite = true;
    for (float x : positions) finite = finite && std::isfinite(x);
    V3 axis;
    double angle = 0;
    head_axis_angle((*driver)->rigid(), axis, angle);
    const int flips = finite ? prober.count_flips(positions, axis, angle) : 0;
    if (finite && flips == 0) continue;
    out.failing_frames.push_back(index);
    if (listed++ >= kListed) continue;
    Check c = check(kStreamFramesId, fmt("frame %lld", static_cast<long long>(index)));
    c.value = static_cast<double>(index);
    c.expected = 0;
    c.measured = flips;
    c.tolerance = 0;
    c.unit = "triangles";
    c.pass = false;
    c.message = finite ? fmt("%d skin triangles flipped (fold guard %s)", flips,
                             s.fold_guard_verdict ? "on" : "off")
                       : "a vertex position is NaN or infinite";
    out.report.add(c);
  }
  Check all = check(kStreamFramesId, "every frame");
  all.value = static_cast<double>(out.frames_checked);
  all.expected = 0;
  all.measured = static_cast<double>(out.failing_frames.size());
  all.tolerance = 0;
  all.unit = "frames";
  all.pass = out.failing_frames.empty() && out.frames_checked > 0;
  if (out.frames_checked == 0) {
    all.message = "the stream has no frame";
  } else {
    all.message = fmt("%zu of %lld frames fold or are not finite", out.failing_frames.size(),
                      static_cast<long long>(out.frames_checked));
    if (out.failing_frames.size() > kListed)
      all.message += fmt(" (the first %zu are listed)", kListed);
  }
  out.report.add(all);
  return Status{};
}

}  // namespace m4face::conformance
