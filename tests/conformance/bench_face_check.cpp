// Speed of the face checks (`m4face check --face`): the default head, the procedural head
// and a 100k-vertex face (the procedural head's skin subdivided three times), each with
// all its FAPs at 8 values, ramps, visemes and expressions, on the machine's cores.
// Run: build/bench/bench_face_check --benchmark_repetitions=3
//        --benchmark_report_aggregates_only=true   (medians)
// The coefficient cache is warm after the first iteration (as for a user's second run).
#include <benchmark/benchmark.h>

#include <unistd.h>
#include <filesystem>

#include "m4face/conformance/face.h"
#include "m4face/deform/deformer.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"
#include "test_faces.h"

namespace m4face::conformance {
namespace {

void run(benchmark::State& state, const face::FaceModel& face) {
  FaceCheckSettings s;
  s.threads = static_cast<int>(state.range(0));
  s.driver.deform.cache_dir = deform::cache_dir_next_to(face);  // a user's second run
  int failed = 0;
  for (auto _ : state) {
    auto r = check_face(face, s);
    if (!r.ok()) {
      state.SkipWithError(r.error().to_string().c_str());
      return;
    }
    failed = r->report.failed();
  }
  state.counters["vertices"] = static_cast<double>(face.vertex_count());
  state.counters["failed"] = failed;
}

void BM_CheckDefaultHead(benchmark::State& state) {
  static auto f = face::load_default_face();
  if (!f.ok()) {
    state.SkipWithError("default head not built");
    return;
  }
  run(state, *f);
}
BENCHMARK(BM_CheckDefaultHead)->Arg(2)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1);

void BM_CheckProceduralHead(benchmark::State& state) {
  static const face::FaceModel f = face::make_procedural_head();
  run(state, f);
}
BENCHMARK(BM_CheckProceduralHead)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

// The 100k face as a user has it: files in a folder (the cache beside them, as run() sets).
void BM_CheckDense100k(benchmark::State& state) {
  static const std::string dir = (std::filesystem::temp_directory_path() /
                                  ("m4face_bench_dense_" + std::to_string(::getpid())))
                                     .string();
  static auto f = [] {
    testing::write_face(testing::subdivided_head(3), dir);
    return face::load_face(dir + "/face.json");
  }();
  if (!f.ok()) {
    state.SkipWithError(f.error().to_string().c_str());
    return;
  }
  run(state, *f);
}
BENCHMARK(BM_CheckDense100k)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace m4face::conformance

BENCHMARK_MAIN();
