// Per-frame cost of the muscle driver (Google Benchmark; report medians with
// --benchmark_repetitions=5 --benchmark_report_aggregates_only=true):
//   BM_Frame/<face>/control_points  the paper's way: muscles move the active control points,
//                                   the weighted DFFD moves the skin (whole frame)
//   BM_Frame/<face>/classic         Waters' way: muscles move every skin vertex in their
//                                   zone (zones found at load), jaw through the engine
//   BM_Frame/<face>/control_points_no_fold_guard  the same without the engine's fold guard
//   BM_ClassicFullScan/<face>       Waters' code as written: every muscle tests every skin
//                                   vertex each frame
//   BM_Muscles/<face>/<mode>        the muscle driver's own part (MuscleDriver::evaluate)
// Faces: "default" (the default head) and "default_100k" (it subdivided twice at the edge
// midpoints, ~90k vertices). The expression is happiness at full strength.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "m4face/drive/muscles.h"
#include "m4face/face/face_loader.h"

namespace m4face::drive {
namespace {

// Splits every triangle into four at its edge midpoints (as tests/deform/bench_deform.cpp).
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
  MuscleSet set;
  std::unique_ptr<MuscleDriver> cp, classic, cp_nofold;
  std::vector<double> contractions;
  std::string error;
};

Case& get_case(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Case>> cases;
  auto& slot = cases[name];
  if (slot) return *slot;
  slot = std::make_unique<Case>();
  Case& c = *slot;
  auto f = face::load_default_face();
  if (!f.ok()) {
    c.error = f.error().to_string();
    return c;
  }
  c.face = std::move(*f);
  if (name == "default_100k")
    for (int i = 0; i < 2; ++i) c.face = subdivide(c.face);
  auto s = default_muscle_set(c.face);
  if (!s.ok()) {
    c.error = s.error().to_string();
    return c;
  }
  c.set = *s;
  auto cp = MuscleDriver::create(c.face, c.set, {}, MuscleMode::kControlPoints);
  auto cl = MuscleDriver::create(c.face, c.set, {}, MuscleMode::kClassicWaters);
  if (!cp.ok() || !cl.ok()) {
    c.error = !cp.ok() ? cp.error().to_string() : cl.error().to_string();
    return c;
  }
  c.cp = std::move(*cp);
  DriverSettings nofold;
  nofold.deform.fold_guard = false;
  auto nf = MuscleDriver::create(c.face, c.set, nofold, MuscleMode::kControlPoints);
  if (!nf.ok()) {
    c.error = nf.error().to_string();
    return c;
  }
  c.cp_nofold = std::move(*nf);
  c.classic = std::move(*cl);
  c.contractions.assign(c.set.size(), 0.0);
  const MuscleExpressions& e = builtin_expressions();
  if (!add_muscle_expression(c.set, e.expressions[static_cast<size_t>(e.find("happiness"))], 1,
                             c.contractions)
           .ok())
    c.error = "happiness does not resolve";
  return c;
}

void BM_Frame(benchmark::State& state, std::string face, int mode) {
  Case& c = get_case(face);
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  MuscleDriver& d = mode == 1 ? *c.classic : mode == 2 ? *c.cp_nofold : *c.cp;
  std::vector<float> pos(c.face.positions.size());
  for (auto _ : state) {
    d.apply(c.contractions, FapValues{}, pos, {});
    benchmark::DoNotOptimize(pos.data());
  }
  state.counters["vertices"] = static_cast<double>(c.face.vertex_count());
}

void BM_Muscles(benchmark::State& state, std::string face, bool classic) {
  Case& c = get_case(face);
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  MuscleDriver& d = classic ? *c.classic : *c.cp;
  for (auto _ : state) {
    d.evaluate(c.contractions);
    benchmark::DoNotOptimize(d.muscle_displacements().data());
  }
}

void BM_ClassicFullScan(benchmark::State& state, std::string face) {
  Case& c = get_case(face);
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  const size_t nv = c.face.vertex_count();
  std::vector<Vec3> skin;
  for (size_t v = 0; v < nv; ++v) {
    const face::PartKind k = c.face.parts[c.face.vertex_part[v]].kind;
    if (k == face::PartKind::kSkin || k == face::PartKind::kOther)
      skin.push_back(
          {c.face.positions[3 * v], c.face.positions[3 * v + 1], c.face.positions[3 * v + 2]});
  }
  std::vector<double> out(skin.size() * 3);
  for (auto _ : state) {
    std::fill(out.begin(), out.end(), 0.0);
    for (size_t m = 0; m < c.set.size(); ++m) {
      if (!(c.contractions[m] > 0)) continue;
      for (size_t i = 0; i < skin.size(); ++i) {
        const Vec3 d = muscle_displacement(c.set.muscles[m], c.contractions[m], skin[i]);
        out[3 * i] += d[0];
        out[3 * i + 1] += d[1];
        out[3 * i + 2] += d[2];
      }
    }
    benchmark::DoNotOptimize(out.data());
  }
}

const bool registered = [] {
  for (const std::string face : {"default", "default_100k"}) {
    benchmark::RegisterBenchmark(("BM_Frame/" + face + "/control_points").c_str(), BM_Frame, face,
                                 false)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_Frame/" + face + "/classic").c_str(), BM_Frame, face, 1)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_Frame/" + face + "/control_points_no_fold_guard").c_str(),
                                 BM_Frame, face, 2)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_ClassicFullScan/" + face).c_str(), BM_ClassicFullScan, face)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_Muscles/" + face + "/control_points").c_str(), BM_Muscles,
                                 face, false)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_Muscles/" + face + "/classic").c_str(), BM_Muscles, face,
                                 true)
        ->Unit(benchmark::kMicrosecond);
  }
  return true;
}();

}  // namespace
}  // namespace m4face::drive
BENCHMARK_MAIN();
