// Deformation benchmarks (one core). Faces: "procedural" (the test head), "default" (the
// default head: ~4.2k skin vertices, 5.8k with eyes, teeth, tongue, brows and hair) and
// "default_100k" (the default head subdivided twice at the edge midpoints, ~90k vertices).
//
//   BM_deform/<face>                  one frame, precomputed coefficients (the product):
//                                     random active displacements + head/jaw/eye/lid
//                                     motion, positions and normals
//   BM_deform_positions_only/<face>   the same frame without recomputing normals
//   BM_deform_speech/<face>           a sparse frame as in speech: only the lips' and
//                                     chin's active points, the jaw and the head move
//                                     (the fast path skips the still regions' sums and
//                                     normals)
//   BM_deform_reference/<face>        the same frame with the scalar reference path
//   BM_deform_realtime_all/<face>     the same frame in real-time mode with every region
//                                     recomputed every frame
//   BM_deform_global/<face>           one global DFFD over the whole face without
//                                     regions, recomputed every frame (real time)
//   BM_deform_global_precomputed/<face>  the global DFFD with precomputed coefficients
//   BM_deform_coefficients/<face>     Deformer::create: every region's Sibson
//                                     coefficients (no cache)
//   BM_deform_guarded/<face>          BM_deform with the fold guard on
//
// The random frames fold the skin all over (every point moves on its own by up to 200
// FAPU), so all but BM_deform_guarded run with the fold guard off: they measure the
// DFFD engine. BM_deform_guarded is the guard's cost on such a frame, near its worst
// case; tests/drive/bench_drive measures it on real streams.
//
// Run: build-<x>/bench/bench_deform --benchmark_repetitions=5
// --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include "m4face/deform/control_points.h"
#include "m4face/deform/deformer.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"

namespace m4face::deform {
namespace {

// Splits every triangle into four at its edge midpoints (shared between the two
// triangles of an edge); a new vertex takes the region and part of the edge's first
// vertex. Parts keep their original vertex ranges (the new vertices are appended), which
// the deformer only reads for the eyeball fit.
face::FaceModel subdivide(const face::FaceModel& in) {
  face::FaceModel out = in;
  out.triangles.clear();
  std::unordered_map<uint64_t, uint32_t> midpoint;
  auto mid = [&](uint32_t a, uint32_t b) {
    const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
    const auto it = midpoint.find(key);
    if (it != midpoint.end()) return it->second;
    const auto m = static_cast<uint32_t>(out.vertex_count());
    for (size_t k = 0; k < 3; ++k) {
      out.positions.push_back(0.5f * (in.positions[3 * a + k] + in.positions[3 * b + k]));
      out.normals.push_back(in.normals.empty() ? 0.0f : in.normals[3 * a + k]);
    }
    for (size_t k = 0; k < 4 && !in.colors.empty(); ++k) out.colors.push_back(in.colors[4 * a + k]);
    for (size_t k = 0; k < 2 && !in.uvs.empty(); ++k)
      out.uvs.push_back(0.5f * (in.uvs[2 * a + k] + in.uvs[2 * b + k]));
    out.vertex_part.push_back(in.vertex_part.empty() ? 0 : in.vertex_part[a]);
    out.vertex_region.push_back(in.vertex_region[a]);
    midpoint.emplace(key, m);
    return m;
  };
  for (size_t t = 0; t < in.triangle_count(); ++t) {
    const uint32_t a = in.triangles[3 * t], b = in.triangles[3 * t + 1],
                   c = in.triangles[3 * t + 2];
    const uint32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    out.triangles.insert(out.triangles.end(), {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca});
  }
  return out;
}

struct Case {
  face::FaceModel face;
  ControlPointDesign design;
  std::string error;
};

const Case& get_case(const std::string& name) {
  static std::map<std::string, Case> cases;
  auto it = cases.find(name);
  if (it != cases.end()) return it->second;
  Case c;
  if (name == "procedural") {
    c.face = face::make_procedural_head();
  } else {
    auto f = face::load_default_face();
    if (!f.ok()) {
      c.error = f.error().to_string();
    } else {
      c.face = std::move(f.value());
      if (name == "default_100k") {
        for (int i = 0; i < 2; ++i) c.face = subdivide(c.face);
      }
    }
  }
  if (c.error.empty()) {
    auto d = design_control_points(c.face);
    if (d.ok()) {
      c.design = std::move(d.value());
    } else {
      c.error = d.error().to_string();
    }
  }
  return cases.emplace(name, std::move(c)).first->second;
}

// 16 frames of random active displacements (within 200 FAPU) and rigid motion; `speech`:
// only the mouth regions' points, the jaw and the head.
struct Frames {
  std::vector<std::vector<double>> disp;
  std::vector<RigidMotion> rigid;
};
Frames make_frames(const Case& c, bool speech) {
  Frames fr;
  std::mt19937 rng(1);
  const double unit = 200 * c.face.fapus.mns;
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 16; ++i) {
    std::vector<double> d(3 * c.design.points.size(), 0.0);
    for (size_t p = 0; p < c.design.points.size(); ++p) {
      const ControlPoint& cp = c.design.points[p];
      if (cp.role != CpRole::kActive) continue;
      if (speech && cp.region != face::Region::kUpperMouth &&
          cp.region != face::Region::kLowerMouth)
        continue;
      for (size_t k = 0; k < 3; ++k) d[3 * p + k] = unit * u(rng);
    }
    fr.disp.push_back(std::move(d));
    RigidMotion m;
    m.head_pitch = 0.1 * u(rng);
    m.head_yaw = 0.2 * u(rng);
    m.head_roll = 0.05 * u(rng);
    m.eye_yaw = {0.2 * u(rng), 0.2 * u(rng)};
    m.eye_pitch = {0.1 * u(rng), 0.1 * u(rng)};
    m.jaw_open = unit * (1 + u(rng));
    m.upper_lid_close = {0.3 * unit * (1 + u(rng)), 0.3 * unit * (1 + u(rng))};
    if (speech) {
      m.eye_yaw = m.eye_pitch = {0, 0};
      m.upper_lid_close = {0, 0};
    }
    fr.rigid.push_back(m);
  }
  return fr;
}

void frame_loop(benchmark::State& state, const std::string& face_name,
                const DeformSettings& settings, bool normals, bool speech) {
  const Case& c = get_case(face_name);
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  auto def = Deformer::create(c.face, c.design, settings);
  if (!def.ok()) {
    state.SkipWithError(def.error().to_string().c_str());
    return;
  }
  const Frames fr = make_frames(c, speech);
  std::vector<float> pos(c.face.positions.size()), nrm(normals ? c.face.positions.size() : 0);
  size_t i = 0;
  for (auto _ : state) {
    (*def)->apply(fr.disp[i % 16], fr.rigid[i % 16], pos, nrm);
    benchmark::DoNotOptimize(pos.data());
    benchmark::ClobberMemory();
    ++i;
  }
  state.counters["vertices"] = static_cast<double>(c.face.vertex_count());
  state.counters["control_points"] = static_cast<double>(c.design.points.size());
  if ((*def)->recomputations() > 0) {
    state.counters["recomputations_per_frame"] =
        static_cast<double>((*def)->recomputations()) / static_cast<double>(i);
  }
}

DeformSettings realtime_every_frame(bool global) {
  DeformSettings s;
  s.fold_guard = false;
  s.realtime = true;
  s.realtime_threshold = 1e-12;  // any motion since the last frame recomputes
  s.global_dffd = global;
  return s;
}

void coefficients(benchmark::State& state, const std::string& face_name) {
  const Case& c = get_case(face_name);
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  for (auto _ : state) {
    auto def = Deformer::create(c.face, c.design);
    if (!def.ok()) {
      state.SkipWithError(def.error().to_string().c_str());
      return;
    }
    benchmark::DoNotOptimize(def.value().get());
  }
  state.counters["vertices"] = static_cast<double>(c.face.vertex_count());
}

void register_all() {
  DeformSettings plain;
  plain.fold_guard = false;
  for (const std::string face : {"procedural", "default", "default_100k"}) {
    benchmark::RegisterBenchmark(("BM_deform/" + face).c_str(), frame_loop, face, plain, true,
                                 false)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_deform_guarded/" + face).c_str(), frame_loop, face,
                                 DeformSettings{}, true, false)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_deform_positions_only/" + face).c_str(), frame_loop, face,
                                 plain, false, false)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_deform_speech/" + face).c_str(), frame_loop, face, plain,
                                 true, true)
        ->Unit(benchmark::kMicrosecond);
    DeformSettings ref = plain;
    ref.scalar_reference = true;
    benchmark::RegisterBenchmark(("BM_deform_reference/" + face).c_str(), frame_loop, face, ref,
                                 true, false)
        ->Unit(benchmark::kMicrosecond);
    if (face == "default_100k") {
      benchmark::RegisterBenchmark(("BM_deform_coefficients/" + face).c_str(), coefficients, face)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
      continue;
    }
    benchmark::RegisterBenchmark(("BM_deform_realtime_all/" + face).c_str(), frame_loop, face,
                                 realtime_every_frame(false), true, false)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_deform_global/" + face).c_str(), frame_loop, face,
                                 realtime_every_frame(true), true, false)
        ->Unit(benchmark::kMillisecond);
    DeformSettings global = plain;
    global.global_dffd = true;
    benchmark::RegisterBenchmark(("BM_deform_global_precomputed/" + face).c_str(), frame_loop, face,
                                 global, true, false)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_deform_coefficients/" + face).c_str(), coefficients, face)
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace
}  // namespace m4face::deform

int main(int argc, char** argv) {
  m4face::deform::register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
