// m4face export STREAM [--face F] (--frame N -o pose.obj | --all -o DIR [--fps R])
// Writes the face as the FAP stream deforms it, as Wavefront OBJ: one object per part,
// vertices in FaceModel order (the numbering `m4face face --json` reports), model units.
#include <cmath>
#include <cerrno>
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
#include "command.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/high_level.h"
#include "m4face/drive/obj_export.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/video/interrupt.h"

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
      if (ec) return io(out_, "cannot move " + e.path().filename().string() + " into place: " + ec.message());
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
  return fail("export", video::interrupted_error().to_string());
}

int run(const Options& o) {
  const char* cmd = "export";
  if (o.out_given && o.out.empty()) return usage("-o names no file (an empty path)");
  if (o.frame_given && o.frame < 0) return usage("--frame must be a frame number, 0 or more");
  if (o.frame_given == o.all) return usage("give exactly one of --frame N and --all");
  if (o.fps_given && !o.all) return usage("--fps goes with --all");
  if (o.fps_given && !(o.fps > 0 && o.fps <= kMaxOutputFps))
    return usage("--fps must be a frame rate above 0 and up to " + std::to_string(int(kMaxOutputFps)));
  OutputTarget target;
  if (o.all) {
    if (o.out == "-") return usage("-o -: --all writes a folder of OBJ files, which cannot go to stdout");
    std::error_code ec;
    if (std::filesystem::exists(o.out, ec) && !std::filesystem::is_directory(o.out, ec))
      return usage(o.out + ": is not a folder; with --all, -o names the folder to write");
  } else {
    auto t = resolve_output(o.out, {o.stream, o.face, o.visemes});
    if (!t.ok()) {
      std::string m = t.error().to_string();
      if (std::filesystem::is_directory(o.out)) m += " (with --frame, -o names the OBJ file; --all writes a folder)";
      return usage(m);
    }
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
  video::InterruptGuard guard;
  video::clear_interrupt();
  drive::HighLevelTable table = drive::HighLevelTable::standard();
  if (!o.visemes.empty()) {
    auto t = drive::load_high_level_overrides(o.visemes, table);
    if (!t.ok()) return fail(cmd, t.error().to_string());
    table = *t;
  }
  settings.resolve.table = &table;
  settings.warn = [](const std::string& w) { std::cerr << "m4face export: warning: " << w << "\n"; };

  auto stream = codec::open_fap_stream(o.stream);
  if (!stream.ok()) return fail(cmd, stream.error().to_string());
  face::LoadOptions lo;
  lo.warn = settings.warn;
  auto face = o.face.empty() ? face::load_default_face(lo) : face::load_face(o.face, lo);
  if (!face.ok()) return fail(cmd, face.error().to_string());
  settings.deform.cache_dir = coefficient_cache_dir(o.cache_dir);  // coefficients reused
  auto driver = drive::Driver::create(*face, settings);
  if (!driver.ok()) return fail(cmd, driver.error().to_string());
  StagingFolder staging;
  if (o.all) {
    if (Status st = staging.open(o.out); !st.ok()) return fail(cmd, st.error().to_string());
  } else if (Status st = use_stdout_for(target); !st.ok()) {
    return fail(cmd, st.error().to_string());
  }

  std::vector<float> pos(face->positions.size()), nrm(pos.size());
  int64_t written = 0;
  if (o.all && o.fps_given) {
    drive::SamplerSettings ss;
    ss.resolve = settings.resolve;
    drive::FapSampler sampler(**stream, ss);
    drive::FapValues values;
    for (int64_t k = 0;; ++k) {
      if (video::interrupt_requested()) return interrupted();
      auto more = sampler.sample(static_cast<double>(k) / o.fps, values);
      if (!more.ok()) return fail(cmd, more.error().to_string());
      if (!*more) break;
      (*driver)->apply(values, pos, nrm);
      if (Status st = drive::write_obj(*face, pos, nrm, frame_path(staging.path(), k)); !st.ok())
        return fail(cmd, st.error().to_string());
      ++written;
    }
  } else {
    codec::FapFrame frame;
    for (int64_t k = 0;; ++k) {
      if (video::interrupt_requested()) return interrupted();
      auto more = (*stream)->next(frame);
      if (!more.ok()) return fail(cmd, more.error().to_string());
      if (!*more) break;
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
      return fail(cmd, o.stream + ": the stream has fewer than " + std::to_string(o.frame + 1) +
                           " frames");
  }
  if (video::interrupt_requested()) return interrupted();
  if (Status st = staging.commit(); !st.ok()) return fail(cmd, st.error().to_string());
  std::cerr << "m4face export: wrote " << written << " OBJ files to " << o.out << "\n";
  return kExitOk;
}

RunFn add_export(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("stream", o->stream, "FAP stream (.fap or .fba, told apart by content; - for stdin)")
      ->required();
  sub.add_option("--face", o->face, "Face description (.json) or mesh; default: the default head");
  auto* frame = sub.add_option("--frame", o->frame, "Export stream frame N (0-based, in stream order)");
  sub.add_flag("--all", o->all,
               "Export every frame into the folder given with -o (written beside it first, so a "
               "failure or Ctrl-C leaves the folder as it was)");
  sub.add_option("--cache-dir", o->cache_dir, kCacheDirHelp);
  sub.add_flag("--no-fold-guard", o->no_fold_guard,
               "Leave the skin as the DFFD alone deforms it: no fold guard (to compare, or for a face where it misbehaves)");
  auto* fps = sub.add_option("--fps", o->fps,
                             "With --all: resample the stream at this rate (interpolated), above 0 "
                             "and up to 240 (as render)");
  auto* out = sub.add_option("-o,--output", o->out,
                             "Output OBJ file (--frame; - for stdout) or folder (--all)")
                  ->required();
  sub.add_option("--untransmitted", o->untransmitted,
                 "FAPs a frame does not send: hold (last value) or neutral")
      ->capture_default_str();
  sub.add_option("--visemes", o->visemes, "JSON file overriding the viseme/expression table");
  return [o, frame, fps, out]() -> int {
    o->frame_given = frame->count() > 0;
    o->fps_given = fps->count() > 0;
    o->out_given = out->count() > 0;
    return run(*o);
  };
}

}  // namespace

M4FACE_COMMAND(export, 60, "Write the face deformed by a FAP stream as OBJ (one frame or all)",
               add_export)

}  // namespace m4face::cli
