// m4face export STREAM [--face F] (--frame N -o pose.obj | --all -o DIR [--fps R] |
//                                  --gltf out.glb [--fps R] [--gltf-targets])
// Writes the face as the FAP stream deforms it, as Wavefront OBJ: one object per part,
// vertices in FaceModel order (the numbering `m4face face --json` reports), model units;
// or the whole animation as one binary glTF 2.0 file (player/interop/gltf_export.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/high_level.h"
#include "m4face/drive/obj_export.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/interop/capture_stream.h"
#include "m4face/interop/gltf_export.h"

namespace m4face::cli {
namespace {

struct Options {
  std::string stream;
  std::string face;
  int64_t frame = -1;
  bool all = false;
  double fps = 0;
  std::string out;
  std::string untransmitted = "hold";
  std::string visemes;
  bool no_fold_guard = false;
  std::string gltf;
  bool gltf_targets = false;
  double gltf_max_error = 0.5;
  int gltf_max_targets = 128;
};

std::string frame_path(const std::string& dir, int64_t k) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06lld.obj", static_cast<long long>(k));
  return (std::filesystem::path(dir) / name).string();
}

int usage(const std::string& message) {
  fail("export", message);
  return kExitUsage;
}

int run(const Options& o) {
  const char* cmd = "export";
  const bool gltf = !o.gltf.empty();
  if ((o.frame >= 0) + o.all + gltf != 1)
    return usage("give exactly one of --frame N, --all and --gltf FILE");
  if (gltf == !o.out.empty()) return usage(gltf ? "--gltf takes no -o" : "-o is required");
  if (o.fps < 0 || !std::isfinite(o.fps)) return usage("--fps must be positive");
  if (o.fps > 0 && o.frame >= 0) return usage("--fps goes with --all or --gltf");
  if (!(o.gltf_max_error > 0)) return usage("--gltf-max-error must be positive");
  if (o.gltf_max_targets < 1) return usage("--gltf-max-targets must be positive");
  drive::DriverSettings settings;
  settings.deform.fold_guard = !o.no_fold_guard;
  if (o.untransmitted == "hold")
    settings.resolve.untransmitted = drive::Untransmitted::kHold;
  else if (o.untransmitted == "neutral")
    settings.resolve.untransmitted = drive::Untransmitted::kNeutral;
  else
    return usage("--untransmitted must be hold or neutral");
  drive::HighLevelTable table = drive::HighLevelTable::standard();
  if (!o.visemes.empty()) {
    auto t = drive::load_high_level_overrides(o.visemes, table);
    if (!t.ok()) return fail(cmd, t.error().to_string());
    table = *t;
  }
  settings.resolve.table = &table;
  settings.warn = [](const std::string& w) { std::cerr << "m4face export: warning: " << w << "\n"; };

  auto stream = interop::open_any_stream(o.stream);
  if (!stream.ok()) return fail(cmd, stream.error().to_string());
  face::LoadOptions lo;
  lo.warn = settings.warn;
  auto face = o.face.empty() ? face::load_default_face(lo) : face::load_face(o.face, lo);
  if (!face.ok()) return fail(cmd, face.error().to_string());
  if (o.all) {
    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (ec) return fail(cmd, o.out + ": cannot create the folder: " + ec.message());
  }
  settings.deform.cache_dir = deform::cache_dir_next_to(*face);  // coefficients reused
  auto driver = drive::Driver::create(*face, settings);
  if (!driver.ok()) return fail(cmd, driver.error().to_string());

  if (gltf) {
    interop::GltfSettings gs;
    gs.per_fap_targets = o.gltf_targets;
    gs.max_error_mm = o.gltf_max_error;
    gs.max_targets = o.gltf_max_targets;
    gs.fps = o.fps;
    gs.resolve = settings.resolve;
    interop::GltfReport rep;
    if (Status st = interop::export_gltf(**driver, **stream, gs, o.gltf, &rep); !st.ok())
      return fail(cmd, st.error().to_string());
    std::fprintf(stderr,
                 "m4face export: wrote %s: %lld frames, %.3f s, %d %s morph targets on %lld "
                 "vertices, rigid nodes: %zu, error max %.4f mm rms %.4f mm%s, %lld bytes\n",
                 o.gltf.c_str(), static_cast<long long>(rep.frames), rep.duration_s, rep.targets,
                 o.gltf_targets ? "per-FAP" : "principal-component",
                 static_cast<long long>(rep.morph_vertices), rep.rigid_parts.size(),
                 rep.max_error_mm, rep.rms_error_mm,
                 o.gltf_targets ? "" : (" (bound " + std::to_string(o.gltf_max_error) + " mm)").c_str(),
                 static_cast<long long>(rep.bytes));
    if (rep.dropped_frames > 0)
      std::fprintf(stderr, "m4face export: warning: %lld frames at or before their predecessor's time were dropped\n",
                   static_cast<long long>(rep.dropped_frames));
    return kExitOk;
  }
  std::vector<float> pos(face->positions.size()), nrm(pos.size());
  int64_t written = 0;
  if (o.all && o.fps > 0) {
    drive::SamplerSettings ss;
    ss.resolve = settings.resolve;
    drive::FapSampler sampler(**stream, ss);
    drive::FapValues values;
    for (int64_t k = 0;; ++k) {
      auto more = sampler.sample(static_cast<double>(k) / o.fps, values);
      if (!more.ok()) return fail(cmd, more.error().to_string());
      if (!*more) break;
      (*driver)->apply(values, pos, nrm);
      if (Status st = drive::write_obj(*face, pos, nrm, frame_path(o.out, k)); !st.ok())
        return fail(cmd, st.error().to_string());
      ++written;
    }
  } else {
    codec::FapFrame frame;
    for (int64_t k = 0;; ++k) {
      auto more = (*stream)->next(frame);
      if (!more.ok()) return fail(cmd, more.error().to_string());
      if (!*more) break;
      (*driver)->apply(frame, pos, nrm);  // every frame, so held FAPs are right at N
      if (o.all) {
        if (Status st = drive::write_obj(*face, pos, nrm, frame_path(o.out, k)); !st.ok())
          return fail(cmd, st.error().to_string());
        ++written;
      } else if (k == o.frame) {
        if (Status st = drive::write_obj(*face, pos, nrm, o.out); !st.ok())
          return fail(cmd, st.error().to_string());
        return kExitOk;
      }
    }
    if (!o.all)
      return fail(cmd, o.stream + ": the stream has fewer than " + std::to_string(o.frame + 1) +
                           " frames");
  }
  std::cerr << "m4face export: wrote " << written << " OBJ files to " << o.out << "\n";
  return kExitOk;
}

RunFn add_export(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("stream", o->stream, "FAP stream (.fap or .fba, told apart by content; - for stdin)")
      ->required();
  sub.add_option("--face", o->face, "Face description (.json) or mesh; default: the default head");
  sub.add_option("--frame", o->frame, "Export stream frame N (0-based, in stream order)");
  sub.add_flag("--all", o->all, "Export every frame into the folder given with -o");
  sub.add_flag("--no-fold-guard", o->no_fold_guard,
               "Leave the skin as the DFFD alone deforms it: no fold guard (to compare, or for a face where it misbehaves)");
  sub.add_option("--fps", o->fps,
                 "With --all or --gltf: resample the stream at this rate (interpolated)");
  sub.add_option("-o,--output", o->out, "Output OBJ file (--frame) or folder (--all)");
  sub.add_option("--gltf", o->gltf,
                 "Write the whole animation as one binary glTF 2.0 file (.glb): parts, "
                 "materials, textures, morph targets and node rotations");
  sub.add_flag("--gltf-targets", o->gltf_targets,
               "With --gltf: one morph target per FAP (per FAP unit) driven by the FAP values, "
               "instead of the smallest principal-component basis");
  sub.add_option("--gltf-max-error", o->gltf_max_error,
                 "With --gltf: largest distance (mm) of any vertex from the player's position "
                 "that the principal-component basis may leave")
      ->capture_default_str();
  sub.add_option("--gltf-max-targets", o->gltf_max_targets,
                 "With --gltf: most principal-component targets (more needed is an error)")
      ->capture_default_str();
  sub.add_option("--untransmitted", o->untransmitted,
                 "FAPs a frame does not send: hold (last value) or neutral")
      ->capture_default_str();
  sub.add_option("--visemes", o->visemes, "JSON file overriding the viseme/expression table");
  return [o]() -> int { return run(*o); };
}

}  // namespace

M4FACE_COMMAND(export, 60,
               "Write the face deformed by a FAP stream as OBJ (one frame or all) or glTF",
               add_export)

}  // namespace m4face::cli
