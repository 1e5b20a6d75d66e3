// Load-time figures of the face module:
//   build/bench/bench_face --benchmark_repetitions=20 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"
#include "m4face/face/regions.h"
#include "m4face/face/topology.h"

namespace {

void BM_LoadDefaultHead(benchmark::State& state) {
  if (!m4face::face::load_default_face().ok()) {
    state.SkipWithError("default head not built (assimp-testmodels missing?)");
    return;
  }
  for (auto _ : state) {
    auto f = m4face::face::load_default_face();
    benchmark::DoNotOptimize(f.ok());
  }
}
BENCHMARK(BM_LoadDefaultHead)->Unit(benchmark::kMillisecond);

void BM_MakeProceduralHead(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(m4face::face::make_procedural_head().vertex_count());
}
BENCHMARK(BM_MakeProceduralHead)->Unit(benchmark::kMillisecond);

void BM_ComputeRegionsDefaultHead(benchmark::State& state) {
  auto f = m4face::face::load_default_face();
  if (!f.ok()) {
    state.SkipWithError("default head not built");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(m4face::face::compute_regions(f.value()).ok());
}
BENCHMARK(BM_ComputeRegionsDefaultHead)->Unit(benchmark::kMicrosecond);

// One build of the connectivity (the loader builds it for each part and for the face).
void BM_BuildTopologyDefaultHead(benchmark::State& state) {
  auto f = m4face::face::load_default_face();
  if (!f.ok()) {
    state.SkipWithError("default head not built");
    return;
  }
  for (auto _ : state)
    benchmark::DoNotOptimize(
        m4face::face::build_topology(f->triangles, f->vertex_count()).edge_count());
}
BENCHMARK(BM_BuildTopologyDefaultHead)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
