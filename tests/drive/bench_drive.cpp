// Per-frame cost of the FAP driver (resolve + route + deform), one core:
//   build/bench/bench_drive --benchmark_repetitions=5 --benchmark_report_aggregates_only
// BM_drive/procedural and BM_drive/default (the default head, or $M4FACE_TEST_FACE);
// BM_drive_route_only/default measures the driver's own part without the deformer.
// BM_drive_stream/<sample>/guard and .../no_guard: every frame of a sample stream from
// ../shared/samples on the default head, with and without the fold guard (skipped when
// the samples are absent); the time is per stream frame. .../correctives and
// .../no_correctives: guarded, with the corrective shapes on and off whatever the default
// (DriverSettings::correctives), for their cost side by side in one run.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <vector>

#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"

namespace {

using namespace m4face;

struct Setup {
  face::FaceModel face;
  std::unique_ptr<drive::Driver> driver;
};

// `correctives`: -1 the default, 0 off, 1 on.
Setup* make(bool procedural, bool guard = true, int correctives = -1) {
  auto* s = new Setup;
  if (procedural) {
    s->face = face::make_procedural_head();
  } else {
    const char* other = std::getenv("M4FACE_TEST_FACE");
    auto f = other ? face::load_face(other) : face::load_default_face();
    if (!f.ok()) return s;
    s->face = std::move(*f);
  }
  drive::DriverSettings settings;
  settings.deform.fold_guard = guard;
  if (correctives >= 0) settings.correctives = correctives == 1;
  auto d = drive::Driver::create(s->face, settings);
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
// `kind`: 0 guarded, 1 unguarded, 2 guarded with correctives, 3 guarded without.
void stream(benchmark::State& state, const std::string& sample, int kind) {
  // Each made on first use only: a run of one kind does not build the others' heads.
  static Setup* slots[4] = {};
  Setup*& slot = slots[kind];
  if (!slot) slot = make(false, kind != 1, kind == 2 ? 1 : kind == 3 ? 0 : -1);
  Setup* s = slot;
  const std::string path = std::string(M4FACE_SHARED_DIR) + "/samples/" + sample;
  auto opened = codec::open_fap_stream(path);
  if (!s->driver || !opened.ok()) {
    state.SkipWithError("default head or sample not available");
    return;
  }
  std::vector<codec::FapFrame> frames;
  for (codec::FapFrame f;;) {
    auto more = (*opened)->next(f);
    if (!more.ok() || !*more) break;
    frames.push_back(f);
  }
  if (frames.empty()) {
    state.SkipWithError("empty stream");
    return;
  }
  std::vector<float> pos(s->face.positions.size()), nrm(pos.size());
  size_t i = 0;
  for (auto _ : state) {
    if (i % frames.size() == 0) s->driver->reset();
    s->driver->apply(frames[i++ % frames.size()], pos, nrm);
    benchmark::DoNotOptimize(pos.data());
  }
}

BENCHMARK(BM_drive_procedural)->Name("BM_drive/procedural");
[[maybe_unused]] const bool registered = [] {
  for (const char* sample : {"xface/fear.fap", "vreng/jag.fap", "xface/joy.fap"}) {
    static const char* const kKinds[] = {"/guard", "/no_guard", "/correctives", "/no_correctives"};
    for (int kind = 0; kind < 4; ++kind) {
      benchmark::RegisterBenchmark(
          ("BM_drive_stream/" + std::string(sample) + kKinds[kind]).c_str(),
          [sample, kind](benchmark::State& st) { stream(st, sample, kind); })
          ->Unit(benchmark::kMicrosecond);
    }
  }
  return true;
}();
BENCHMARK(BM_drive_default)->Name("BM_drive/default");
BENCHMARK(BM_drive_route_only_default)->Name("BM_drive_route_only/default");

}  // namespace

BENCHMARK_MAIN();
