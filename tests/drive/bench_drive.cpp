// Per-frame cost of the FAP driver (resolve + route + deform), one core:
//   build/bench/bench_drive --benchmark_repetitions=5 --benchmark_report_aggregates_only
// BM_drive/procedural and BM_drive/default (the default head, or $M4FACE_TEST_FACE);
// BM_drive_route_only/default measures the driver's own part without the deformer.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <vector>

#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"

namespace {

using namespace m4face;

struct Setup {
  face::FaceModel face;
  std::unique_ptr<drive::Driver> driver;
};

Setup* make(bool procedural) {
  auto* s = new Setup;
  if (procedural) {
    s->face = face::make_procedural_head();
  } else {
    const char* other = std::getenv("M4FACE_TEST_FACE");
    auto f = other ? face::load_face(other) : face::load_default_face();
    if (!f.ok()) return s;
    s->face = std::move(*f);
  }
  auto d = drive::Driver::create(s->face);
  if (d.ok()) s->driver = std::move(*d);
  return s;
}

codec::FapFrame talking_frame(int i) {
  codec::FapFrame f;
  f.mask[0] = codec::FapMask::kPresent;
  f.viseme = {i % 15, (i + 3) % 15, (i * 7) % 64, false};
  f.mask[1] = codec::FapMask::kPresent;
  f.expression = {1, 40, 0, 0, false, false};
  f.set(48, 3000 * (i % 5));
  f.set(49, -2000 * (i % 3));
  f.set(19, (i % 25 == 0) ? 1024 : 0);
  f.set(20, (i % 25 == 0) ? 1024 : 0);
  f.set(23, 5000);
  f.set(24, 5000);
  return f;
}

void run(benchmark::State& state, Setup* s, bool deform) {
  if (!s->driver) {
    state.SkipWithError("face not available");
    return;
  }
  std::vector<float> pos(s->face.positions.size()), nrm(pos.size());
  std::vector<double> disp(s->driver->displacements().size());
  deform::RigidMotion rigid;
  drive::FapResolver resolver;
  drive::MotionMapper mapper = s->driver->mapper();
  drive::FapValues values;
  int i = 0;
  for (auto _ : state) {
    codec::FapFrame f = talking_frame(i++);
    if (deform) {
      s->driver->apply(f, pos, nrm);
      benchmark::DoNotOptimize(pos.data());
    } else {
      resolver.resolve(f, values);
      mapper.map(values, disp, rigid);
      benchmark::DoNotOptimize(disp.data());
    }
  }
  state.counters["vertices"] = static_cast<double>(s->face.vertex_count());
}

void BM_drive_procedural(benchmark::State& state) {
  static Setup* s = make(true);
  run(state, s, true);
}
void BM_drive_default(benchmark::State& state) {
  static Setup* s = make(false);
  run(state, s, true);
}
void BM_drive_route_only_default(benchmark::State& state) {
  static Setup* s = make(false);
  run(state, s, false);
}
BENCHMARK(BM_drive_procedural)->Name("BM_drive/procedural");
BENCHMARK(BM_drive_default)->Name("BM_drive/default");
BENCHMARK(BM_drive_route_only_default)->Name("BM_drive_route_only/default");

}  // namespace

BENCHMARK_MAIN();
