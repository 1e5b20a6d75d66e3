// m4face check --face F [STREAM]: face conformance (conformance/face.h; every check is
// defined in conformance/README.md, "Face checks").
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string_view>

#include "cmd_player_check.h"
#include "cmd_player_check_face_report.h"
#include "cmd_player_common.h"
#include "command.h"
#include "m4face/codec/stream.h"
#include "m4face/conformance/face.h"

namespace m4face::cli {

// The HTML report's own definition (the report half of issue 13) replaces this one; until
// it is merged, --report says it is not there rather than writing nothing.
[[gnu::weak]] int write_face_report(const CheckOptions& opts, const conformance::FaceCheck&,
                                    const face::FaceModel&, const drive::DriverSettings&) {
  return fail("check", "--report " + opts.report_dir + ": the HTML report is not in this build");
}

namespace {

// M4FACE_TIMINGS=1: where the face checks' time went (conformance::FaceCheckTimings), on
// stderr.
void print_face_timings(const conformance::FaceCheckTimings& t) {
  const char* env = std::getenv("M4FACE_TIMINGS");
  if (!env || std::string_view(env).empty() || std::string_view(env) == "0") return;
  const double cpu = t.cpu();
  auto row = [&](const char* what, double sec, int64_t n) {
    std::fprintf(stderr, "m4face check: timings: %-44s %8.2f s CPU %5.1f%%", what, sec,
                 cpu > 0 ? 100 * sec / cpu : 0.0);
    if (n > 0)
      std::fprintf(stderr, "  (%lld, %.2f ms each)", static_cast<long long>(n),
                   1e3 * sec / static_cast<double>(n));
    std::fprintf(stderr, "\n");
  };
  row("first driver (coefficients or cache)", t.drivers_first, 0);
  row("the workers' drivers", t.drivers_workers, 0);
  row("ramps: the verdict driver's apply", t.ramp_apply, t.ramp_applies);
  row("ramps: paths and steps", t.ramp_steps, 0);
  row("values off the ramps: apply", t.probe_apply, t.probe_applies);
  row("measuring the values (motion, locality, folds)", t.probe_measure, 0);
  row("limits: the other driver (apply + measure)", t.other_apply, t.other_applies);
  row("visemes and expressions", t.high_level, 0);
  row("muscle expressions (their drivers too)", t.muscles, 0);
  std::fprintf(stderr, "m4face check: timings: %.2f s CPU in all, %.2f s wall\n", cpu, t.wall);
  std::vector<std::pair<int, double>> by = t.per_fap;
  std::sort(by.begin(), by.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::string top;
  for (size_t i = 0; i < by.size() && i < 10; ++i) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%sFAP %d %.1f s", i ? ", " : "", by[i].first, by[i].second);
    top += buf;
  }
  if (!top.empty())
    std::fprintf(stderr, "m4face check: timings: slowest FAPs (CPU): %s\n", top.c_str());
}

}  // namespace

int check_face(const CheckOptions& opts, conformance::Report& report) {
  constexpr const char* kCmd = "check";
  const auto warn = [&opts](const std::string& w) {
    if (!opts.quiet) std::fprintf(stderr, "m4face check: warning: %s\n", w.c_str());
  };
  for (int f : opts.faps)
    if (f < 3) {
      std::fprintf(stderr,
                   "m4face check: --fap %d: the face checks drive the low-level FAPs 3-68 (the "
                   "visemes and expressions of FAPs 1 and 2 are always checked)\n",
                   f);
      return kExitUsage;
    }
  auto loaded = conformance::load_face_for_check(opts.face, warn, !opts.no_complete);
  if (!loaded.ok()) return fail(kCmd, loaded.error().to_string());
  const face::FaceModel& face = loaded->face;

  conformance::FaceCheckSettings s;
  s.faps = opts.faps;
  s.quick = opts.quick;
  s.fold_guard_verdict = !opts.no_fold_guard;
  s.displacement_tolerance = opts.displacement_tolerance;
  s.rotation_tolerance = opts.rotation_tolerance;
  s.leak_tolerance = opts.leak_tolerance;
  // What the face cannot show is reported as "not applicable"; no driver warnings.
  s.driver.warn = {};
  s.driver.deform.cache_dir =
      coefficient_cache_dir(opts.cache_dir);  // --cache-dir, else the user's
  const bool show_progress = !opts.quiet && isatty(STDERR_FILENO);
  if (show_progress)
    s.progress = [](const std::string& what) {
      std::fprintf(stderr, "\r\033[Km4face check: %s", what.c_str());
    };

  conformance::FaceCheck check;
  check.report = loaded->report;
  check.report.subject = opts.face;
  if (!loaded->drivable) {
    conformance::check_feature_points(face, s, check.report);
    check.report.notes.push_back(
        "the FAP, viseme and expression checks did not run: the face loader refuses the face");
  } else {
    auto r = conformance::check_face(face, s);
    if (show_progress) std::fprintf(stderr, "\r\033[K");
    if (!r.ok()) return fail(kCmd, r.error().to_string());
    print_face_timings(r->timings);
    check.faps = std::move(r->faps);
    check.poses = std::move(r->poses);
    check.report.append(r->report);
  }

  if (!opts.stream.empty()) {
    if (!loaded->drivable)
      return fail(kCmd,
                  opts.face + ": cannot play " + opts.stream + " on a face the loader refuses");
    auto input = StreamInput::open(opts.stream);
    if (!input.ok()) return fail(kCmd, input.error().to_string());
    auto stream = codec::open_fap_stream(input->path());
    if (!stream.ok()) return fail(kCmd, input->rename(stream.error()).to_string());
    if (Status st = conformance::check_face_stream(face, **stream, s, check); !st.ok())
      return fail(kCmd, input->rename(st.error()).to_string());
    check.report.notes.push_back("stream " + opts.stream + ": " +
                                 std::to_string(check.frames_checked) +
                                 " frames played on the face");
  }

  if (!opts.report_dir.empty()) {
    drive::DriverSettings ds = s.driver;
    ds.deform.fold_guard = s.fold_guard_verdict;
    const int rc = write_face_report(opts, check, face, ds);
    if (rc != kExitOk) return rc;
  }
  report = std::move(check.report);
  return kExitOk;
}

}  // namespace m4face::cli
