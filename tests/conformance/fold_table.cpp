// Fold counts of every single low-level FAP (issue 15): on the default head, the
// procedural head and a coarse face (about 100 vertices, no neck or eyes: coarse_face.h),
// each applicable FAP 3..68 alone at +-1/8, +-1/4, +-1/2 and +-1 of its conformance range,
// with the fold guard on and off. Folded = a skin triangle turned by 90 degrees or more
// against the neutral face (the conformance probe's count, `fap.folds`).
//
// Run: build/bench/fold_table [--faces default,procedural,coarse,dense] [--faps A-B] [--detail]
//        [--keep DIR]   (dense: the procedural head subdivided three times, ~100k vertices,
//        not in the default list: minutes; --keep leaves the generated faces' files there)
// Prints, per face and fraction: the FAP values (sign included) that fold and the
// triangles they fold, guarded and unguarded; the motion checks (2%, 1%) that fail with the
// guard; with --detail every FAP value that folds.
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include "coarse_face.h"
#include "m4face/conformance/face.h"
#include "m4face/conformance/probe.h"
#include "m4face/deform/deformer.h"
#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"
#include "m4face/fapu/tables.h"
#include "test_faces.h"

namespace {

using namespace m4face;

constexpr double kFractions[] = {0.125, 0.25, 0.5, 1};

struct Row {
  int values = 0, triangles = 0;  // guarded
  int values_off = 0, triangles_off = 0;
  int motion_failures = 0;  // guarded
};

// FAPs the table covers: --faps A-B (default 3-68).
int g_first_fap = 3, g_last_fap = 68;

int table(const std::string& name, const face::FaceModel& f, bool detail) {
  const std::string cache =
      (std::filesystem::temp_directory_path() / ("m4face_fold_table_" + std::to_string(::getpid())))
          .string();
  std::filesystem::create_directories(cache);
  drive::DriverSettings on, off;
  on.deform.cache_dir = off.deform.cache_dir = cache;
  on.deform.fold_guard = true;
  off.deform.fold_guard = false;
  auto d_on = drive::Driver::create(f, on);
  auto d_off = drive::Driver::create(f, off);
  if (!d_on.ok() || !d_off.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(),
                 (d_on.ok() ? d_off.error() : d_on.error()).to_string().c_str());
    std::filesystem::remove_all(cache);
    return 1;
  }
  conformance::ConformanceSettings cs;
  conformance::FapProber p_on(**d_on, cs), p_off(**d_off, cs);
  std::map<double, Row> rows;
  int applicable = 0;
  double guarded_s = 0, unguarded_s = 0;  // CPU time of the probes
  for (int fap = g_first_fap; fap <= g_last_fap; ++fap) {
    if (!(*d_on)->mapper().routable(fap)) continue;
    ++applicable;
    for (double fr : kFractions) {
      for (double sign : {-1.0, 1.0}) {
        const double value = sign * fr * conformance::conformance_range(fap);
        const std::clock_t c0 = std::clock();
        const conformance::ProbeResult g = p_on.probe(fap, value);
        const std::clock_t c1 = std::clock();
        const conformance::ProbeResult u = p_off.probe(fap, value);
        guarded_s += double(c1 - c0) / CLOCKS_PER_SEC;
        unguarded_s += double(std::clock() - c1) / CLOCKS_PER_SEC;
        Row& r = rows[fr];
        r.values += g.flipped > 0;
        r.triangles += g.flipped;
        r.values_off += u.flipped > 0;
        r.triangles_off += u.flipped;
        r.motion_failures += !g.motion_ok;
        if (detail && (g.flipped > 0 || u.flipped > 0 || !g.motion_ok))
          std::printf("  %-10s FAP %2d %-22s %+9.0f: %4d guarded, %4d unguarded%s\n", name.c_str(),
                      fap, std::string(fapu::fap(fap).name).c_str(), value, g.flipped, u.flipped,
                      g.motion_ok ? "" : "  (motion fails with the guard)");
      }
    }
  }
  std::printf(
      "%s (%zu vertices, %d applicable FAPs; probes' CPU time %.2f s guarded, %.2f s "
      "unguarded)\n",
      name.c_str(), f.vertex_count(), applicable, guarded_s, unguarded_s);
  std::printf("  %-9s %26s %26s %10s\n", "fraction", "guarded: values / tris",
              "unguarded: values / tris", "motion");
  for (double fr : kFractions) {
    const Row& r = rows[fr];
    std::printf("  %-9s %18d / %5d %18d / %5d %10d\n",
                fr == 1 ? "limits" : ("1/" + std::to_string(int(1 / fr))).c_str(), r.values,
                r.triangles, r.values_off, r.triangles_off, r.motion_failures);
  }
  std::fflush(stdout);
  std::filesystem::remove_all(cache);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string faces = "default,procedural,coarse";
  bool detail = false;
  std::string keep;  // where to leave the generated faces' files (m4face check --face ...)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--detail") {
      detail = true;
    } else if (a == "--faces" && i + 1 < argc) {
      faces = argv[++i];
    } else if (a == "--faps" && i + 1 < argc) {
      const std::string r = argv[++i];
      if (!conformance::testing::parse_fap_range(r, g_first_fap, g_last_fap)) {
        std::fprintf(stderr, "--faps %s: expected A-B with 3 <= A <= B <= 68\n", r.c_str());
        return 2;
      }
    } else if (a == "--keep" && i + 1 < argc) {
      keep = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: %s [--faces default,procedural,coarse,dense] [--faps A-B] [--detail] "
                   "[--keep DIR]\n",
                   argv[0]);
      return 2;
    }
  }
  int status = 0;
  size_t start = 0;
  while (start <= faces.size()) {
    const size_t comma = std::min(faces.find(',', start), faces.size());
    const std::string name = faces.substr(start, comma - start);
    start = comma + 1;
    if (name == "default") {
      auto f = face::load_default_face();
      if (!f.ok()) {
        std::fprintf(stderr, "default head: %s\n", f.error().to_string().c_str());
        status = 1;
        continue;
      }
      status |= table(name, *f, detail);
    } else if (name == "procedural") {
      status |= table(name, face::make_procedural_head(), detail);
    } else if (name == "coarse" || name == "dense") {
      // Written as files and loaded as a user's face (the loader computes its regions).
      const std::string dir =
          keep.empty() ? (std::filesystem::temp_directory_path() /
                          ("m4face_fold_table_" + name + "_" + std::to_string(::getpid())))
                             .string()
                       : keep + "/" + name;
      std::filesystem::create_directories(dir);
      auto l = conformance::load_face_for_check(conformance::testing::write_face(
          name == "coarse" ? conformance::testing::coarse_head(100)
                           : conformance::testing::subdivided_head(3),
          dir));
      if (keep.empty()) std::filesystem::remove_all(dir);
      if (!l.ok() || !l->drivable) {
        std::fprintf(stderr, "%s face: %s\n", name.c_str(),
                     l.ok() ? "not drivable" : l.error().to_string().c_str());
        status = 1;
        continue;
      }
      status |= table(name, l->face, detail);
    } else if (!name.empty()) {
      std::fprintf(stderr, "unknown face %s (default, procedural, coarse, dense)\n", name.c_str());
      return 2;
    }
  }
  return status;
}
