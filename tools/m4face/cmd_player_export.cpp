// m4face export STREAM [--face F] --gltf out.glb [--fps R] [--gltf-targets]
// writes the whole animation as one binary glTF 2.0 file (player/interop/gltf_export.h).
// m4face export STREAM [--face F] (--frame N -o pose.obj | --all -o DIR [--fps R])
// m4face export [STREAM] (--muscles ANIM | --expression NAME:W ...) [--frame N | --all]
//               [-o OUT] [--write-fap out.fap]
// Writes the face as the FAP stream (and/or the muscles) deforms it, as Wavefront OBJ: one
// object per part, vertices in FaceModel order (the numbering `m4face face --json`
// reports), model units. With muscles and no stream, no --frame and no --all it writes the
// one pose at t = 0. --write-fap writes the FAP stream that reproduces the muscle-driven
// feature points best (MuscleDriver::fit_faps, rounded to integer FAP units), one frame per
// exported frame, and reports how close it comes by driving it back.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli_output.h"
#include "cmd_player_common.h"
#include "cmd_player_face_options.h"
#include "cmd_player_muscle_options.h"
#include "command.h"
#include "face_files.h"
#include "interrupt.h"
#include "m4face/codec/fap_text.h"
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
  bool no_complete = false;
  std::string gltf;
  bool gltf_targets = false;
  double gltf_max_error = 0.5;
  int gltf_max_targets = 128;
  MuscleOptions muscles;
  std::string write_fap;
  std::string cache_dir;
  bool frame_given = false, fps_given = false, out_given = false;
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

// --all writes into a fresh folder beside -o (".<name>.export-XXXXXX") and moves the
// frames into -o only once every frame is written, so a failure or a signal leaves
// -o as it was: the folder is removed by the destructor unless commit() succeeded.
class StagingFolder {
 public:
  ~StagingFolder() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  Status open(const std::string& out) {
    out_ = out;
    std::filesystem::path o = std::filesystem::path(out).lexically_normal();
    if (o.filename().empty()) o = o.parent_path();
    const std::filesystem::path parent = o.has_parent_path() ? o.parent_path() : ".";
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec) return io(parent.string(), "cannot create the folder: " + ec.message());
    std::string templ = (parent / ("." + o.filename().string() + ".export-XXXXXX")).string();
    if (!mkdtemp(templ.data()))
      return io(out, std::string("cannot create a folder beside it: ") + std::strerror(errno));
    path_ = templ;
    return {};
  }
  const std::string& path() const { return path_; }
  // Moves the frames into -o (created when missing, renamed into place when it is new).
  Status commit() {
    std::error_code ec;
    if (!std::filesystem::exists(out_, ec)) {
      std::filesystem::rename(path_, out_, ec);
      if (ec) return io(out_, "cannot move the frames into place: " + ec.message());
      path_.clear();
      return {};
    }
    for (const auto& e : std::filesystem::directory_iterator(path_, ec)) {
      std::filesystem::rename(e.path(), std::filesystem::path(out_) / e.path().filename(), ec);
      if (ec)
        return io(out_,
                  "cannot move " + e.path().filename().string() + " into place: " + ec.message());
    }
    if (ec) return io(out_, "cannot move the frames into place: " + ec.message());
    return {};
  }

 private:
  static Error io(const std::string& where, const std::string& what) {
    return make_error(ErrorKind::kIo, what, Location{where, -1, -1, -1, {}});
  }
  std::string out_, path_;
};

int interrupted() {
  return fail("export", interrupted_error().to_string());
}

int run_muscles(const Options& o, drive::DriverSettings settings);

int run(const Options& o) {
  const char* cmd = "export";
  const bool gltf = !o.gltf.empty();
  if (const std::string u = o.muscles.unused(); !u.empty()) return usage(u);
  if (o.muscles.active() || !o.write_fap.empty()) {
    if (!o.muscles.active()) return usage("--write-fap needs --muscles or --expression");
    if (gltf) return usage("--gltf does not take muscles yet");
    drive::DriverSettings settings;
    settings.deform.fold_guard = !o.no_fold_guard;
    settings.warn = [](const std::string& w) {
      std::cerr << "m4face export: warning: " << w << "\n";
    };
    return run_muscles(o, settings);
  }
  if (o.stream.empty()) return usage("give a FAP stream, or --muscles / --expression");
  if (o.out_given && o.out.empty()) return usage("-o names no file (an empty path)");
  if (o.frame_given && o.frame < 0) return usage("--frame must be a frame number, 0 or more");
  if (o.frame_given + o.all + gltf != 1)
    return usage("give exactly one of --frame N, --all and --gltf FILE");
  if (gltf == !o.out.empty()) return usage(gltf ? "--gltf takes no -o" : "-o is required");
  if (o.fps_given && o.frame_given) return usage("--fps goes with --all or --gltf");
  if (o.fps_given && !(o.fps > 0 && o.fps <= kMaxOutputFps))
    return usage("--fps must be a frame rate above 0 and up to " +
                 std::to_string(int(kMaxOutputFps)));
  if (!(o.gltf_max_error > 0)) return usage("--gltf-max-error must be positive");
  if (o.gltf_max_targets < 1) return usage("--gltf-max-targets must be positive");
  // The face's own files are inputs too (-o naming its mesh replaced it with the export).
  std::vector<std::string> inputs = face_files(o.face);
  inputs.insert(inputs.end(), {o.stream, o.visemes});
  OutputTarget target;
  if (o.all) {
    if (o.out == "-")
      return usage("-o -: --all writes a folder of OBJ files, which cannot go to stdout");
    std::error_code ec;
    if (std::filesystem::exists(o.out, ec) && !std::filesystem::is_directory(o.out, ec))
      return usage(o.out + ": is not a folder; with --all, -o names the folder to write");
  } else if (!gltf) {
    auto t = resolve_output(o.out, inputs);
    if (!t.ok()) {
      std::string m = t.error().to_string();
      if (std::filesystem::is_directory(o.out))
        m += " (with --frame, -o names the OBJ file; --all writes a folder)";
      return usage(m);
    }
    target = *t;
  } else {
    auto t = resolve_output(o.gltf, inputs);
    if (!t.ok()) return usage(t.error().to_string());
    if (t->to_stdout || t->direct)
      return usage(
          o.gltf +
          ": --gltf writes a regular file (the GLB is written whole, then renamed into place)");
    target = *t;
  }
  drive::DriverSettings settings;
  settings.deform.fold_guard = !o.no_fold_guard;
  if (o.untransmitted == "hold")
    settings.resolve.untransmitted = drive::Untransmitted::kHold;
  else if (o.untransmitted == "neutral")
    settings.resolve.untransmitted = drive::Untransmitted::kNeutral;
  else
    return usage("--untransmitted must be hold or neutral");
  InterruptGuard guard;
  clear_interrupt();
  drive::HighLevelTable table = drive::HighLevelTable::standard();
  if (!o.visemes.empty()) {
    auto t = drive::load_high_level_overrides(o.visemes, table);
    if (!t.ok()) return fail(cmd, t.error().to_string());
    table = *t;
  }
  settings.resolve.table = &table;
  settings.warn = [](const std::string& w) {
    std::cerr << "m4face export: warning: " << w << "\n";
  };

  auto stream = interop::open_any_stream(o.stream);
  if (!stream.ok()) return fail(cmd, stream.error().to_string());
  face::LoadOptions lo;
  lo.warn = settings.warn;
  auto face = load_command_face(o.face, lo, !o.no_complete);
  if (!face.ok()) return fail(cmd, face.error().to_string());
  settings.deform.cache_dir = coefficient_cache_dir(o.cache_dir);  // coefficients reused
  auto driver = drive::Driver::create(*face, settings);
  if (!driver.ok()) return fail(cmd, driver.error().to_string());
  StagingFolder staging;
  if (o.all) {
    if (Status st = staging.open(o.out); !st.ok()) return fail(cmd, st.error().to_string());
  } else if (!gltf) {
    if (Status st = use_stdout_for(target); !st.ok()) return fail(cmd, st.error().to_string());
  }

  if (gltf) {
    interop::GltfSettings gs;
    gs.per_fap_targets = o.gltf_targets;
    gs.max_error_mm = o.gltf_max_error;
    gs.max_targets = o.gltf_max_targets;
    gs.fps = o.fps;
    gs.resolve = settings.resolve;
    interop::GltfReport rep;
    if (Status st = interop::export_gltf(**driver, **stream, gs, target.path, &rep); !st.ok())
      return fail(cmd, st.error().to_string());
    std::fprintf(
        stderr,
        "m4face export: wrote %s: %lld frames, %.3f s, %d %s morph targets on %lld "
        "vertices, rigid nodes: %zu, error max %.4f mm rms %.4f mm%s, %lld bytes\n",
        o.gltf.c_str(), static_cast<long long>(rep.frames), rep.duration_s, rep.targets,
        o.gltf_targets ? "per-FAP" : "principal-component",
        static_cast<long long>(rep.morph_vertices), rep.rigid_parts.size(), rep.max_error_mm,
        rep.rms_error_mm,
        o.gltf_targets ? "" : (" (bound " + std::to_string(o.gltf_max_error) + " mm)").c_str(),
        static_cast<long long>(rep.bytes));
    if (rep.dropped_frames > 0)
      std::fprintf(stderr,
                   "m4face export: warning: %lld frames at or before their predecessor's time were "
                   "dropped\n",
                   static_cast<long long>(rep.dropped_frames));
    return kExitOk;
  }
  std::vector<float> pos(face->positions.size()), nrm(pos.size());
  int64_t written = 0;
  if (o.all && o.fps_given) {
    drive::SamplerSettings ss;
    ss.resolve = settings.resolve;
    drive::FapSampler sampler(**stream, ss);
    drive::FapValues values;
    for (int64_t k = 0;; ++k) {
      auto more = sampler.sample(static_cast<double>(k) / o.fps, values);
      if (!more.ok()) return fail(cmd, more.error().to_string());
      if (!*more) break;
      if (interrupt_requested()) return interrupted();
      (*driver)->apply(values, pos, nrm);
      if (Status st = drive::write_obj(*face, pos, nrm, frame_path(staging.path(), k)); !st.ok())
        return fail(cmd, st.error().to_string());
      ++written;
    }
  } else {
    codec::FapFrame frame;
    for (int64_t k = 0;; ++k) {
      auto more = (*stream)->next(frame);
      if (!more.ok()) return fail(cmd, more.error().to_string());
      if (!*more) break;
      if (interrupt_requested()) return interrupted();
      (*driver)->apply(frame, pos, nrm);  // every frame, so held FAPs are right at N
      if (o.all) {
        if (Status st = drive::write_obj(*face, pos, nrm, frame_path(staging.path(), k)); !st.ok())
          return fail(cmd, st.error().to_string());
        ++written;
      } else if (k == o.frame) {
        if (Status st = drive::write_obj(*face, pos, nrm, target.writer_path()); !st.ok())
          return fail(cmd, st.error().to_string());
        return kExitOk;
      }
    }
    if (!o.all)
      return fail(
          cmd, o.stream + ": the stream has fewer than " + std::to_string(o.frame + 1) + " frames");
  }
  if (interrupt_requested()) return interrupted();
  if (Status st = staging.commit(); !st.ok()) return fail(cmd, st.error().to_string());
  std::cerr << "m4face export: wrote " << written << " OBJ files to " << o.out << "\n";
  return kExitOk;
}

// The muscle path: muscles (and a stream's FAPs, when given) at t = k / fps.
int run_muscles(const Options& o, drive::DriverSettings settings) {
  const char* cmd = "export";
  if (o.out_given && o.out.empty()) return usage("-o names no file (an empty path)");
  if (o.frame_given && o.frame < 0) return usage("--frame must be a frame number, 0 or more");
  if (o.frame_given && o.all) return usage("give at most one of --frame N and --all");
  if (o.fps_given && !(o.fps > 0 && o.fps <= kMaxOutputFps))
    return usage("--fps must be a frame rate above 0 and up to " +
                 std::to_string(int(kMaxOutputFps)));
  if (o.all && o.out == "-")
    return usage("-o -: --all writes a folder of OBJ files, which cannot go to stdout");
  std::vector<std::string> read_files = face_files(o.face);
  read_files.insert(read_files.end(), {o.stream, o.visemes, o.write_fap});
  OutputTarget target;
  if (!o.out.empty() && !o.all) {
    auto t = resolve_output(o.out, read_files);
    if (!t.ok()) return usage(t.error().to_string());
    target = *t;
  }
  if (o.out.empty() && o.write_fap.empty()) return usage("give -o, --write-fap or both");
  if (o.untransmitted == "neutral")
    settings.resolve.untransmitted = drive::Untransmitted::kNeutral;
  else if (o.untransmitted != "hold")
    return usage("--untransmitted must be hold or neutral");
  drive::HighLevelTable table = drive::HighLevelTable::standard();
  if (!o.visemes.empty()) {
    auto t = drive::load_high_level_overrides(o.visemes, table);
    if (!t.ok()) return fail(cmd, t.error().to_string());
    table = *t;
  }
  settings.resolve.table = &table;
  face::LoadOptions lo;
  lo.warn = settings.warn;
  auto face = load_command_face(o.face, lo, !o.no_complete);
  if (!face.ok()) return fail(cmd, face.error().to_string());
  std::unique_ptr<codec::FapStream> stream;
  double fps = o.fps;
  if (!o.stream.empty()) {
    auto s = codec::open_fap_stream(o.stream);
    if (!s.ok()) return fail(cmd, s.error().to_string());
    stream = std::move(*s);
    if (fps == 0) fps = stream->info().fps > 0 ? stream->info().fps : 25;
  }
  if (fps == 0) fps = 25;
  auto inputs = load_muscle_inputs(o.muscles, *face, fps);
  if (!inputs.ok()) {
    if (inputs.error().kind == ErrorKind::kUsage) return usage(inputs.error().message);
    return fail(cmd, inputs.error().to_string());
  }
  InterruptGuard guard;
  clear_interrupt();
  StagingFolder staging;
  if (o.all && !o.out.empty()) {
    if (Status st = staging.open(o.out); !st.ok()) return fail(cmd, st.error().to_string());
  } else if (!o.out.empty()) {
    if (Status st = use_stdout_for(target); !st.ok()) return fail(cmd, st.error().to_string());
  }
  settings.deform.cache_dir = coefficient_cache_dir(o.cache_dir);
  auto md = drive::MuscleDriver::create(*face, inputs->set, settings, inputs->mode);
  if (!md.ok()) return fail(cmd, md.error().to_string());
  drive::MuscleDriver& driver = **md;
  std::unique_ptr<drive::FapSampler> sampler;
  if (stream) {
    drive::SamplerSettings ss;
    ss.resolve = settings.resolve;
    sampler = std::make_unique<drive::FapSampler>(*stream, ss);
  }
  std::unique_ptr<codec::FapTextWriter> fap_out;
  if (!o.write_fap.empty()) {
    codec::StreamInfo info;
    info.fps = fps;
    info.name = "m4face_muscles";
    auto w = codec::FapTextWriter::open(o.write_fap, info);
    if (!w.ok()) return fail(cmd, w.error().to_string());
    fap_out = std::move(*w);
  }
  // Frames: one pose (frame N, default 0), or all while t < the longer of the muscles' and
  // the stream's duration.
  const double muscle_end = inputs->duration(fps, 0);
  const int64_t first = o.all ? 0 : std::max<int64_t>(o.frame, 0);
  std::vector<double> c(inputs->set.size()), zero(c.size(), 0.0);
  std::vector<float> pos(face->positions.size()), nrm(pos.size()), back(pos.size());
  drive::FapValues values, fitted;
  double err2 = 0, err_max = 0, motion_max = 0, depth2 = 0;
  int64_t err_n = 0, written = 0;
  for (int64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) / fps;
    bool stream_more = false;
    values = drive::FapValues{};
    if (sampler) {
      auto more = sampler->sample(t, values);
      if (!more.ok()) return fail(cmd, more.error().to_string());
      stream_more = *more;
    }
    if (o.all && k > 0 && !stream_more && t >= muscle_end - 1e-9) break;
    if (!o.all && k > first) break;
    if (!o.all && k < first) {
      if (sampler && !stream_more && t >= muscle_end - 1e-9)
        return fail(cmd, "the animation has fewer than " + std::to_string(first + 1) +
                             " frames at " + std::to_string(fps) + " fps");
      continue;
    }
    inputs->at(t, c);
    driver.apply(c, values, pos, nrm);
    if (!o.out.empty()) {
      if (interrupt_requested()) return interrupted();
      const std::string path = o.all ? frame_path(staging.path(), k) : target.writer_path();
      if (Status st = drive::write_obj(*face, pos, nrm, path); !st.ok())
        return fail(cmd, st.error().to_string());
      ++written;
    }
    if (fap_out) {
      driver.fit_faps(fitted);
      codec::FapFrame frame;
      frame.frame_number = k;
      for (int f = 3; f <= fapu::kNumFaps; ++f) {
        const double v = std::clamp(std::round(values.get(f) + fitted.get(f)), -1e9, 1e9);
        frame.set(f, static_cast<int32_t>(v));
        fitted.at(f) = v;
      }
      if (Status st = fap_out->write(frame); !st.ok()) return fail(cmd, st.error().to_string());
      // How close: the written FAPs driven back, against the muscle-driven feature points.
      driver.apply(zero, fitted, back, {});
      for (const face::FeaturePoint& fp : face->feature_points) {
        if (!fp.present || fp.vertex < 0) continue;
        const size_t v = static_cast<size_t>(fp.vertex);
        if (face->parts[face->vertex_part[v]].kind != face::PartKind::kSkin) continue;
        double e = 0, m = 0;
        for (size_t a = 0; a < 3; ++a) {
          const double d = static_cast<double>(back[3 * v + a]) - pos[3 * v + a];
          const double mv = static_cast<double>(pos[3 * v + a]) - face->positions[3 * v + a];
          e += d * d;
          m += mv * mv;
          if (a == 2) depth2 += d * d;
        }
        err2 += e;
        err_max = std::max(err_max, std::sqrt(e));
        motion_max = std::max(motion_max, std::sqrt(m));
        ++err_n;
      }
    }
    if (!o.all) break;
  }
  if (fap_out) {
    const int64_t frames = fap_out->frames_written();
    if (Status st = fap_out->commit(); !st.ok()) return fail(cmd, st.error().to_string());
    const double mm = face->unit_mm;  // model units -> mm
    std::fprintf(
        stderr,
        "m4face export: wrote %lld FAP frames to %s; driven back, the skin feature points lie "
        "within %.3f mm RMS, %.3f mm at most, of the muscle-driven ones (largest feature-point "
        "motion %.3f mm); %.3f mm RMS of it is depth, which no FAP of most points moves\n",
        static_cast<long long>(frames), o.write_fap.c_str(),
        err_n ? std::sqrt(err2 / static_cast<double>(err_n)) * mm : 0.0, err_max * mm,
        motion_max * mm, err_n ? std::sqrt(depth2 / static_cast<double>(err_n)) * mm : 0.0);
  }
  if (interrupt_requested()) return interrupted();
  if (o.all && !o.out.empty()) {
    if (Status st = staging.commit(); !st.ok()) return fail(cmd, st.error().to_string());
  }
  if (o.all && !o.out.empty())
    std::cerr << "m4face export: wrote " << written << " OBJ files to " << o.out << "\n";
  return kExitOk;
}

RunFn add_export(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option(
      "stream", o->stream,
      "FAP stream (.fap or .fba, told apart by content; - for stdin); optional with muscles");
  sub.add_option("--face", o->face, "Face description (.json) or mesh; default: the default head");
  auto* frame =
      sub.add_option("--frame", o->frame, "Export stream frame N (0-based, in stream order)");
  sub.add_flag("--all", o->all,
               "Export every frame into the folder given with -o (written beside it first, so a "
               "failure or Ctrl-C leaves the folder as it was)");
  sub.add_option("--cache-dir", o->cache_dir, kCacheDirHelp)
      ->check(CLI::Validator([](std::string& v) { return cache_dir_problem(v); }, "FOLDER"));
  add_complete_flag(sub, o->no_complete);
  sub.add_flag("--no-fold-guard", o->no_fold_guard,
               "Leave the skin as the DFFD alone deforms it: no fold guard (to compare, or for a "
               "face where it misbehaves)");
  auto* fps = sub.add_option("--fps", o->fps,
                             "With --all or --gltf: resample the stream at this rate "
                             "(interpolated), above 0 and up to 240 (as render)");
  auto* out = sub.add_option("-o,--output", o->out,
                             "Output OBJ file (--frame, or one muscle pose; - for stdout) or "
                             "folder (--all)");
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
  add_muscle_options(sub, o->muscles);
  sub.add_option(
      "--write-fap", o->write_fap,
      "With muscles: write the FAP stream (.fap) that reproduces the muscle-driven feature "
      "points best (least squares per frame), and report how close it comes");
  return [o, frame, fps, out]() -> int {
    o->frame_given = frame->count() > 0;
    o->fps_given = fps->count() > 0;
    o->out_given = out->count() > 0;
    return run(*o);
  };
}

}  // namespace

M4FACE_COMMAND(export, 60,
               "Write the face deformed by a FAP stream as OBJ (one frame or all) or glTF",
               add_export)

}  // namespace m4face::cli
