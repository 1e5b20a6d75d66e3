// Where a single FAP's folds are (issue 15): drives one low-level FAP alone at a value,
// guard off (or on), and lists every skin triangle it folds (turned by 90 degrees or more
// against the neutral face, the conformance probe's count) with its corners: region, the
// control point on the corner if any (name, role, driver), its motion, and the control
// points in the corners' one-rings. Then a summary per region border and per control
// point next to the folds, to tell which rule of the control-point design is at fault.
//
// Run: build/bench/fold_cause --face default|procedural|coarse|dense|denseN --fap N
//        (--value V | --fraction F) [--guard]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <unistd.h>

#include "coarse_face.h"
#include "m4face/conformance/face.h"
#include "m4face/conformance/probe.h"
#include "m4face/deform/deformer.h"
#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/geometry.h"
#include "m4face/face/procedural_head.h"
#include "m4face/face/vec3.h"
#include "m4face/fapu/tables.h"
#include "test_faces.h"

namespace {

using namespace m4face;

using namespace face::vec3_ops;

int run(const face::FaceModel& face_in, int fap, double value, bool guard) {
  // FOLD_CAUSE_OVERRIDES: a control_points override (JSON) to try on the face.
  face::FaceModel f = face_in;
  if (const char* o = std::getenv("FOLD_CAUSE_OVERRIDES")) f.control_point_overrides = o;
  const std::string cache =
      (std::filesystem::temp_directory_path() / ("m4face_fold_cause_" + std::to_string(::getpid())))
          .string();
  drive::DriverSettings s;
  s.deform.cache_dir = cache;
  s.deform.fold_guard = guard;
  auto d = drive::Driver::create(f, s);
  if (!d.ok()) {
    std::fprintf(stderr, "%s\n", d.error().to_string().c_str());
    return 1;
  }
  conformance::FapProber p(**d, {});
  const conformance::ProbeResult r = p.probe(fap, value);
  const std::span<const float> out = p.positions();
  const std::span<const float> n0 = f.positions;
  const deform::ControlPointDesign& design = (*d)->deformer().design();
  std::vector<int> cp_of(f.vertex_count(), -1);
  for (size_t c = 0; c < design.points.size(); ++c) {
    if (design.points[c].vertex >= 0) cp_of[static_cast<size_t>(design.points[c].vertex)] = int(c);
  }
  face::Topology scratch;
  const face::Topology& topo = face::current_topology(f, scratch);
  const double mm = f.fapus.mns * 1024 / 30;  // about a millimetre on an adult face (MNS0 ~ 30 mm)
  std::printf("FAP %d %s %+g (%.3f of its range), guard %s: %d folded (probe), motion %s\n", fap,
              std::string(fapu::fap(fap).name).c_str(), value,
              value / conformance::conformance_range(fap), guard ? "on" : "off", r.flipped,
              r.motion_ok ? "ok" : r.failure.c_str());
  auto cp_label = [&](int c) {
    if (c < 0) return std::string("-");
    const deform::ControlPoint& cp = design.points[static_cast<size_t>(c)];
    std::string l = cp.name + "(" + std::string(deform::role_name(cp.role));
    if (cp.role == deform::CpRole::kPassive) l += "<" + std::string(face::region_name(cp.driver));
    return l + ")";
  };
  if (std::getenv("FOLD_CAUSE_POINTS")) {
    for (size_t c = 0; c < design.points.size(); ++c) {
      const deform::ControlPoint& cp = design.points[c];
      Vec3 dv{0, 0, 0};
      if (cp.vertex >= 0) {
        dv = vertex(out, static_cast<size_t>(cp.vertex)) -
             vertex(n0, static_cast<size_t>(cp.vertex));
      }
      std::printf(
          "cp %-40s %-13s v%-6d at (%6.1f %6.1f %6.1f) moved (%+6.2f %+6.2f %+6.2f) w %.2f\n",
          cp_label(int(c)).c_str(), std::string(face::region_name(cp.region)).c_str(), cp.vertex,
          cp.position[0] / mm, cp.position[1] / mm, cp.position[2] / mm, dv[0] / mm, dv[1] / mm,
          dv[2] / mm, cp.weight);
    }
  }
  std::map<std::string, int> borders;
  std::map<int, int> near_cp;
  int folded = 0;
  double folded_area = 0;  // neutral area of the folded triangles, mm2: compares skins of
                           // any density (a triangle subdivided into 64 folds as 64)
  for (size_t t = 0; t < f.triangle_count(); ++t) {
    const uint32_t* tri = &f.triangles[3 * t];
    if (tri[0] >= f.vertex_part.size() ||
        f.parts[f.vertex_part[tri[0]]].kind != face::PartKind::kSkin)
      continue;
    const Vec3 a0 =
        cross(vertex(n0, tri[1]) - vertex(n0, tri[0]), vertex(n0, tri[2]) - vertex(n0, tri[0]));
    if (norm(a0) == 0) continue;
    const Vec3 a1 =
        cross(vertex(out, tri[1]) - vertex(out, tri[0]), vertex(out, tri[2]) - vertex(out, tri[0]));
    if (dot(a0, a1) > 0) continue;
    bool moved = false;
    for (int k = 0; k < 3; ++k) moved |= norm(vertex(out, tri[k]) - vertex(n0, tri[k])) > 0;
    if (!moved) continue;
    ++folded;
    folded_area += 0.5 * norm(a0) / (mm * mm);
    std::set<std::string> regs;
    std::printf("tri %zu (area %.3f mm2 -> %.3f, cos %.2f)\n", t, 0.5 * norm(a0) / (mm * mm),
                0.5 * norm(a1) / (mm * mm), dot(a0, a1) / (norm(a0) * norm(a1) + 1e-300));
    std::set<int> ring_cps;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = tri[k];
      const Vec3 dv = vertex(out, v) - vertex(n0, v);
      regs.insert(std::string(face::region_name(f.vertex_region[v])));
      const Vec3 pv = vertex(n0, v);
      std::printf("  v%-5u %-13s at (%6.1f %6.1f %6.1f) moved (%+6.2f %+6.2f %+6.2f) mm  %s\n", v,
                  std::string(face::region_name(f.vertex_region[v])).c_str(), pv[0] / mm,
                  pv[1] / mm, pv[2] / mm, dv[0] / mm, dv[1] / mm, dv[2] / mm,
                  cp_label(cp_of[v]).c_str());
      if (cp_of[v] >= 0) ring_cps.insert(cp_of[v]);
      for (uint32_t w : topo.one_ring(v)) {
        if (cp_of[w] >= 0) ring_cps.insert(cp_of[w]);
      }
    }
    std::string ring;
    for (int c : ring_cps) {
      ++near_cp[c];
      const deform::ControlPoint& cp = design.points[static_cast<size_t>(c)];
      const Vec3 dv =
          vertex(out, static_cast<size_t>(cp.vertex)) - vertex(n0, static_cast<size_t>(cp.vertex));
      char buf[64];
      std::snprintf(buf, sizeof buf, "[%.1f mm] ", norm(dv) / mm);
      ring += cp_label(c) + buf;
    }
    std::printf("  ring cps: %s\n", ring.c_str());
    std::string key;
    for (const std::string& g : regs) key += (key.empty() ? "" : "|") + g;
    ++borders[key];
  }
  std::printf("folded %d (neutral area %.0f mm2); by regions:", folded, folded_area);
  for (const auto& [k, n] : borders) std::printf(" %s %d;", k.c_str(), n);
  std::printf("\ncontrol points in the folds' one-rings:");
  for (const auto& [c, n] : near_cp) std::printf(" %s x%d;", cp_label(c).c_str(), n);
  std::printf("\n");
  std::filesystem::remove_all(cache);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string face_name = "default";
  int fap = 0;
  double value = 0, fraction = 0;
  bool have_value = false, have_fraction = false, guard = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--face" && i + 1 < argc) {
      face_name = argv[++i];
    } else if (a == "--fap" && i + 1 < argc) {
      fap = std::atoi(argv[++i]);
    } else if (a == "--value" && i + 1 < argc) {
      value = std::atof(argv[++i]);
      have_value = true;
    } else if (a == "--fraction" && i + 1 < argc) {
      fraction = std::atof(argv[++i]);
      have_fraction = true;
    } else if (a == "--guard") {
      guard = true;
    } else {
      fap = 0;
      break;
    }
  }
  if (fap < 3 || fap > 68 || have_value == have_fraction) {
    std::fprintf(stderr,
                 "usage: %s --face default|procedural|coarse|dense|denseN --fap N (--value V | "
                 "--fraction F) "
                 "[--guard]\n",
                 argv[0]);
    return 2;
  }
  if (have_fraction) value = fraction * conformance::conformance_range(fap);
  if (face_name == "default") {
    auto f = face::load_default_face();
    if (!f.ok()) {
      std::fprintf(stderr, "default head: %s\n", f.error().to_string().c_str());
      return 1;
    }
    return run(*f, fap, value, guard);
  }
  if (face_name == "procedural") return run(face::make_procedural_head(), fap, value, guard);
  if (face_name == "coarse" || face_name.rfind("dense", 0) == 0) {
    // dense: the procedural head subdivided three times (~100k vertices); denseN: N times.
    const int levels = face_name == "dense" ? 3 : std::atoi(face_name.c_str() + 5);
    const std::string dir = (std::filesystem::temp_directory_path() /
                             ("m4face_fold_cause_face_" + std::to_string(::getpid())))
                                .string();
    std::filesystem::create_directories(dir);
    auto l = conformance::load_face_for_check(conformance::testing::write_face(
        face_name == "coarse" ? conformance::testing::coarse_head(100)
                              : conformance::testing::subdivided_head(levels),
        dir));
    std::filesystem::remove_all(dir);
    if (!l.ok() || !l->drivable) {
      std::fprintf(stderr, "%s face: %s\n", face_name.c_str(),
                   l.ok() ? "not drivable" : l.error().to_string().c_str());
      return 1;
    }
    return run(l->face, fap, value, guard);
  }
  std::fprintf(stderr, "unknown face %s\n", face_name.c_str());
  return 2;
}
