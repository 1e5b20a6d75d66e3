// Renderer timings at 640x480 on the headless context: one animated frame (positions
// uploaded, smooth normals recomputed, drawn with 4x MSAA, resolved and read back) for a
// ~5k- and a ~100k-vertex mesh; readback alone; the normals alone.
//
//   bench/bench_render --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "test_meshes.h"

namespace m4face::render {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;

// rings x segments of the sphere for a vertex count: (rings + 1) * (segments + 1).
face::FaceModel sphere_for(int64_t vertices) {
  return vertices <= 5000 ? testing::make_sphere(49, 99) : testing::make_sphere(199, 499);
}

struct Setup {
  OffscreenContext context;
  Renderer renderer;
};

Setup make_setup(const face::FaceModel& face, int samples = 4) {
  auto ctx = OffscreenContext::create(kWidth, kHeight);
  if (!ctx) {
    std::fprintf(stderr, "%s\n", ctx.error().to_string().c_str());
    std::exit(1);
  }
  auto r = Renderer::create(ctx->get_proc_address(), RendererSettings{samples});
  if (!r || !r->set_face(face)) {
    std::fprintf(stderr, "renderer setup failed\n");
    std::exit(1);
  }
  return Setup{std::move(ctx.value()), std::move(r.value())};
}

void BM_render(benchmark::State& state) {
  const face::FaceModel face = sphere_for(state.range(0));
  Setup s = make_setup(face, int(state.range(1)));
  std::vector<float> positions = face.positions;
  std::vector<uint8_t> frame(size_t{kWidth} * kHeight * 4);
  const DrawOptions options;
  int i = 0;
  for (auto _ : state) {
    // A small per-frame change, as an animation would make.
    positions[0] = face.positions[0] + 1e-4f * float(i++ % 7);
    if (!s.renderer.draw(positions, {}, options, s.context.target()) ||
        !s.context.read_pixels(frame)) {
      state.SkipWithError("draw failed");
      break;
    }
    benchmark::DoNotOptimize(frame.data());
  }
  state.counters["vertices"] = double(face.vertex_count());
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
// Args: vertices, multisampling samples.
BENCHMARK(BM_render)
    ->Name("BM_render/frame_640x480")
    ->ArgNames({"vertices", "samples"})
    ->Args({5000, 4})
    ->Args({100000, 4})
    ->Args({5000, 2})
    ->Args({5000, 1})
    ->Args({100000, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_readback(benchmark::State& state) {
  const face::FaceModel face = sphere_for(5000);
  Setup s = make_setup(face);
  std::vector<uint8_t> frame(size_t{kWidth} * kHeight * 4);
  if (!s.renderer.draw({}, {}, DrawOptions{}, s.context.target())) {
    state.SkipWithError("draw failed");
  }
  for (auto _ : state) {
    if (!s.context.read_pixels(frame)) {
      state.SkipWithError("read failed");
      break;
    }
    benchmark::DoNotOptimize(frame.data());
  }
}
BENCHMARK(BM_readback)
    ->Name("BM_render/readback_640x480")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_normals(benchmark::State& state) {
  const face::FaceModel face = sphere_for(state.range(0));
  const std::vector<uint32_t> weld = weld_coincident_vertices(face.positions, face.vertex_part);
  std::vector<float> normals(face.positions.size());
  for (auto _ : state) {
    compute_smooth_normals(face.positions, face.triangles, normals, weld);
    benchmark::DoNotOptimize(normals.data());
  }
}
BENCHMARK(BM_normals)
    ->Name("BM_render/smooth_normals")
    ->ArgName("vertices")
    ->Arg(5000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace m4face::render

BENCHMARK_MAIN();
