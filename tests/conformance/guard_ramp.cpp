// The fold guard along the ramps that fail the continuity check (issue 15): on the default
// head, the procedural head and the coarse face (coarse_face.h), with the corrective shapes
// off and on, the check's fap.continuity failures (m4face check's ramp: 0 to the limit in
// 50 steps, a vertex's largest step against 3 x its mean step) and, with --trace, for each
// failing ramp what the guard did at every step (FoldGuardTrace: triangles squeezed, the
// fills' attempts, rounds and patches, the untangler's kept pass, vertices changed) and the
// jumping vertex's step, so that the stage that switches between the two steps of the jump
// shows.
//
// Run: build/bench/guard_ramp [--faces default,procedural,coarse] [--correctives off,on]
//        [--faps A-B] [--trace] [--steps]
// Prints per face and setting the failure count and one line per failing ramp: FAP, limit,
// the jump (vertex, step k, ratio) and the guard's stage at k-1 and k; --steps also prints
// every step of the failing ramps.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include "../../player/deform/src/fold_guard.h"
#include "coarse_face.h"
#include "m4face/conformance/face.h"
#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"
#include "m4face/fapu/tables.h"
#include "test_faces.h"

namespace {

using namespace m4face;
using deform::FoldGuardTrace;

int g_first_fap = 3, g_last_fap = 68;

// A short name of what the guard did in one frame: "-" nothing; "u" the first untangling
// was enough; "s" only the give-way untangling (nothing to fill); otherwise the fills
// ("F" + the attempt kept, "F-" none kept) and "+u<pass>" the untangler after them.
std::string stage(const FoldGuardTrace& t) {
  if (t.squeezed == 0) return "-";
  std::string s;
  if (t.stuck_only) return t.untangle_calls ? "s" + std::to_string(t.untangle_pass) : "s-";
  if (t.untangled_first) return "u" + std::to_string(t.untangle_pass);
  s = t.fill_kept < 0 ? "F-" : "F" + std::to_string(t.fill_kept);
  s += "(";
  for (int m = 0; m < t.fills; ++m)
    s += (m ? "," : "") + std::to_string(t.fill_rounds[m]) + "r" + std::to_string(t.fill_patch[m]);
  s += ")";
  if (t.untangle_calls) s += "+u" + std::to_string(t.untangle_pass);
  return s;
}

struct Failure {
  int fap = 0;
  double limit = 0, ratio = 0;
  size_t vertex = 0;
  int step = 0;
};

int run(const std::string& name, const face::FaceModel& f, bool correctives, bool trace,
        bool steps) {
  conformance::FaceCheckSettings s;
  s.quick = true;  // the same ramps
  s.muscles = false;
  s.driver.correctives = correctives;
  for (int fap = g_first_fap; fap <= g_last_fap; ++fap) s.faps.push_back(fap);
  auto r = conformance::check_face(f, s);
  if (!r.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), r.error().to_string().c_str());
    return 1;
  }
  std::vector<Failure> fails;
  int ramps = 0;
  std::string others;  // the other checks that fail
  for (const conformance::Check& c : r->report.checks) {
    if (c.id != "fap.continuity" && !c.pass && c.applicable)
      others += " " + c.id + " " + c.item + ";";
    if (c.id != "fap.continuity" || !c.applicable) continue;
    ++ramps;
    if (c.pass) continue;
    Failure x;
    x.fap = c.fap;
    x.limit = c.value;
    x.ratio = c.measured;
    std::sscanf(c.message.c_str(), "vertex %zu", &x.vertex);
    const size_t at = c.message.find("at step ");
    if (at != std::string::npos) x.step = std::atoi(c.message.c_str() + at + 8);
    fails.push_back(x);
  }
  std::printf("%s, correctives %s: %zu of %d ramps fail fap.continuity; other failures:%s\n",
              name.c_str(), correctives ? "on" : "off", fails.size(), ramps,
              others.empty() ? " none" : others.c_str());
  if (!trace) {
    for (const Failure& x : fails)
      std::printf("  FAP %2d %-22s %+9.0f  vertex %5zu step %2d  %.2fx\n", x.fap,
                  std::string(fapu::fap(x.fap).name).c_str(), x.limit, x.vertex, x.step, x.ratio);
    std::fflush(stdout);
    return 0;
  }
  const std::string cache =
      (std::filesystem::temp_directory_path() / ("m4face_guard_ramp_" + std::to_string(::getpid())))
          .string();
  std::filesystem::create_directories(cache);
  drive::DriverSettings ds = s.driver;
  ds.deform.cache_dir = cache;
  ds.deform.fold_guard = true;
  auto d = drive::Driver::create(f, ds);
  if (!d.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), d.error().to_string().c_str());
    return 1;
  }
  std::vector<float> prev(f.positions.size()), cur(f.positions.size());
  FoldGuardTrace t;
  // step: the vertex's step k in mm; g(k-1), g(k): how far the guard moved it (mm).
  std::printf("  %-30s %9s %6s %4s %6s %7s %7s %7s  %-24s %-24s\n", "FAP", "limit", "vertex", "k",
              "ratio", "step", "g(k-1)", "g(k)", "guard at k-1", "guard at k");
  for (const Failure& x : fails) {
    constexpr int kSteps = 50;
    std::vector<FoldGuardTrace> traces(kSteps + 1);
    std::vector<double> step_len(kSteps + 1, 0);
    for (int k = 0; k <= kSteps; ++k) {
      drive::FapValues values;
      values.at(x.fap) = x.limit * k / kSteps;
      t.watch = static_cast<uint32_t>(x.vertex);
      deform::set_fold_guard_trace(&t);
      (*d)->apply(values, cur, {});
      deform::set_fold_guard_trace(nullptr);
      traces[k] = t;
      if (k > 0) {
        double d2 = 0;
        for (size_t c = 0; c < 3; ++c) {
          const double e = double(cur[3 * x.vertex + c]) - prev[3 * x.vertex + c];
          d2 += e * e;
        }
        step_len[k] = std::sqrt(d2) * f.unit_mm;
      }
      std::swap(prev, cur);
    }
    const int k = std::max(1, x.step);
    std::printf("  %2d %-27s %+9.0f %6zu %4d %5.1fx %7.3f %7.3f %7.3f  %-24s %-24s\n", x.fap,
                std::string(fapu::fap(x.fap).name).c_str(), x.limit, x.vertex, k, x.ratio,
                step_len[k], traces[k - 1].watch_moved * f.unit_mm,
                traces[k].watch_moved * f.unit_mm, stage(traces[k - 1]).c_str(),
                stage(traces[k]).c_str());
    if (steps) {
      for (int j = 1; j <= kSteps; ++j)
        std::printf(
            "      k %2d  step %.4f mm  guard moved it %.4f mm  squeezed %3u sigma %.2f  "
            "changed %5u free %5u steps %3d  %s\n",
            j, step_len[j], traces[j].watch_moved * f.unit_mm, traces[j].squeezed, traces[j].sigma,
            traces[j].changed, traces[j].untangle_free, traces[j].untangle_steps,
            stage(traces[j]).c_str());
    }
    std::fflush(stdout);
  }
  std::filesystem::remove_all(cache);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string faces = "default,procedural,coarse", corr = "off,on";
  bool trace = false, steps = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--trace") {
      trace = true;
    } else if (a == "--steps") {
      trace = steps = true;
    } else if (a == "--faces" && i + 1 < argc) {
      faces = argv[++i];
    } else if (a == "--correctives" && i + 1 < argc) {
      corr = argv[++i];
    } else if (a == "--faps" && i + 1 < argc) {
      const std::string r = argv[++i];
      if (!conformance::testing::parse_fap_range(r, g_first_fap, g_last_fap)) {
        std::fprintf(stderr, "--faps %s: expected A-B with 3 <= A <= B <= 68\n", r.c_str());
        return 2;
      }
    } else {
      std::fprintf(stderr,
                   "usage: %s [--faces default,procedural,coarse] [--correctives off,on] "
                   "[--faps A-B] [--trace] [--steps]\n",
                   argv[0]);
      return 2;
    }
  }
  int status = 0;
  auto each = [](const std::string& list, auto&& fn) {
    size_t start = 0;
    while (start <= list.size()) {
      const size_t comma = std::min(list.find(',', start), list.size());
      const std::string item = list.substr(start, comma - start);
      start = comma + 1;
      if (!item.empty()) fn(item);
    }
  };
  each(faces, [&](const std::string& name) {
    face::FaceModel f;
    if (name == "default") {
      auto l = face::load_default_face();
      if (!l.ok()) {
        std::fprintf(stderr, "default head: %s\n", l.error().to_string().c_str());
        status = 1;
        return;
      }
      f = std::move(*l);
    } else if (name == "procedural") {
      f = face::make_procedural_head();
    } else if (name == "coarse" || name == "dense") {
      const std::string dir = (std::filesystem::temp_directory_path() /
                               ("m4face_guard_ramp_" + name + "_" + std::to_string(::getpid())))
                                  .string();
      std::filesystem::create_directories(dir);
      auto l = conformance::load_face_for_check(conformance::testing::write_face(
          name == "coarse" ? conformance::testing::coarse_head(100)
                           : conformance::testing::subdivided_head(3),
          dir));
      std::filesystem::remove_all(dir);
      if (!l.ok() || !l->drivable) {
        std::fprintf(stderr, "%s face: %s\n", name.c_str(),
                     l.ok() ? "not drivable" : l.error().to_string().c_str());
        status = 1;
        return;
      }
      f = std::move(l->face);
    } else {
      std::fprintf(stderr, "unknown face %s\n", name.c_str());
      status = 2;
      return;
    }
    each(corr, [&](const std::string& c) { status |= run(name, f, c == "on", trace, steps); });
  });
  return status;
}
