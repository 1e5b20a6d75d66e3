// What `m4face check --face F --report DIR` adds to the checks: the report of every FAP
// 3-68 at its two limits, the 15 visemes and the 6 expressions (the pictures
// conformance::check_face asks for), with an 8-point curve per FAP, written by
// write_face_report (driver, 480x480 pictures and thumbnails, page, rename):
//   build/bench/bench_report --benchmark_repetitions=3 --benchmark_report_aggregates_only
// BM_report/procedural and BM_report/default (the default head, or $M4FACE_TEST_FACE; the
// deformer's coefficients come from the cache next to the face, as in the command).
// CPU time is the whole process's (the PNG writer thread and llvmpipe's included).
// BM_report_page: report_html() alone for the same report. $M4FACE_BENCH_REPORT_DIR keeps
// the reports (DIR/procedural/report, DIR/default/report).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cmd_player_check_face_report.h"
#include "command.h"
#include "m4face/conformance/html_report.h"
#include "m4face/deform/deformer.h"
#include "m4face/drive/high_level.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"

namespace m4face::cli {
int fail(const std::string& command, const std::string& message) {
  std::cerr << "m4face " << command << ": " << message << "\n";
  return kExitFailure;
}
}  // namespace m4face::cli

namespace {

using namespace m4face;
namespace fs = std::filesystem;

// The largest value pictured: the intra range (rotations: times the quantiser step).
double range(int fap) {
  const fapu::FapInfo& f = fapu::fap(fap);
  return f.motion == fapu::Motion::kTranslate ? f.i_max : static_cast<double>(f.i_max) * f.qp;
}

// A face check's shape without its measures: expected = measured = value x 0.01 mm.
conformance::FaceCheck full_check() {
  conformance::FaceCheck c;
  c.report.subject = "bench";
  c.report.kind = "face";
  const double fractions[] = {-1, -0.5, -0.125, -1.0 / 64, 1.0 / 64, 0.125, 0.5, 1};
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
    conformance::FapCurve curve;
    curve.fap = fap;
    curve.unit = "mm";
    const double r = range(fap);
    for (double f : fractions) {
      conformance::Check k;
      k.id = "fap.motion";
      k.group = "FAP motion";
      k.item = "FAP " + std::to_string(fap);
      k.fap = fap;
      k.value = f * r;
      k.expected = k.measured = 0.01 * k.value;
      k.tolerance = 0.02 * std::abs(k.expected) + 0.1;
      k.unit = "mm";
      c.report.add(k);
      curve.samples.push_back({k.value, k.expected, k.measured, true, 0, 0});
    }
    c.faps.push_back(curve);
    for (double v : {-r, r}) {
      conformance::Pose p;
      p.kind = "fap";
      p.fap = fap;
      p.value = v;
      p.values.at(fap) = v;
      p.label = "FAP " + std::to_string(fap);
      c.poses.push_back(p);
    }
  }
  for (int v = 0; v < fapu::kNumVisemes; ++v) {
    conformance::Pose p;
    p.kind = "viseme";
    p.number = v;
    p.label = "viseme " + std::to_string(v);
    codec::Viseme vis;
    vis.select1 = v;
    vis.blend = 63;
    drive::add_viseme(drive::HighLevelTable::standard(), vis, p.values);
    c.poses.push_back(p);
  }
  for (int e = 1; e < fapu::kNumExpressions; ++e) {
    conformance::Pose p;
    p.kind = "expression";
    p.number = e;
    p.label = "expression " + std::to_string(e);
    codec::Expression ex;
    ex.select1 = e;
    ex.intensity1 = 63;
    drive::add_expression(drive::HighLevelTable::standard(), ex, p.values);
    c.poses.push_back(p);
  }
  return c;
}

void BM_report(benchmark::State& state, bool procedural) {
  face::FaceModel face;
  if (procedural) {
    face = face::make_procedural_head();
  } else {
    const char* other = std::getenv("M4FACE_TEST_FACE");
    auto f = other ? face::load_face(other) : face::load_default_face();
    if (!f.ok()) {
      state.SkipWithError(("no default head: " + f.error().to_string()).c_str());
      return;
    }
    face = std::move(*f);
  }
  drive::DriverSettings settings;
  if (!procedural) settings.deform.cache_dir = deform::cache_dir_next_to(face);
  const conformance::FaceCheck check = full_check();
  // $M4FACE_BENCH_REPORT_DIR keeps the report there, to look at.
  const char* keep = std::getenv("M4FACE_BENCH_REPORT_DIR");
  const fs::path dir =
      keep ? fs::path(keep) / (procedural ? "procedural" : "default")
           : fs::temp_directory_path() / ("m4face_bench_report_" + std::to_string(::getpid()));
  cli::CheckOptions opts;
  opts.report_dir = (dir / "report").string();
  opts.quiet = true;
  for (auto _ : state) {
    if (cli::write_face_report(opts, check, face, settings) != cli::kExitOk) {
      state.SkipWithError("write_face_report failed");
      break;
    }
  }
  state.counters["pictures"] = static_cast<double>(check.poses.size() + 1);
  std::error_code ec;
  if (!keep) fs::remove_all(dir, ec);
}

void BM_report_page(benchmark::State& state) {
  const conformance::FaceCheck check = full_check();
  std::vector<conformance::FapPlot> plots = conformance::plots_from_checks(check.report);
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string html = conformance::report_html(check.report, plots, {});
    bytes = html.size();
    benchmark::DoNotOptimize(html.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}

BENCHMARK_CAPTURE(BM_report, procedural, true)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_report, default, false)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK(BM_report_page)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
