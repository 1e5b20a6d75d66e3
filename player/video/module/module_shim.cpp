// The m4face program's stand-ins for the video module's free and static functions, and the
// loader (module.h). Each stand-in loads the module (once) and calls the module's own
// function through the table it exports (module_api.h); a module that cannot be loaded is
// the stand-in's Error, naming the file.
#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <mutex>
#include <string>

#include "m4face/video/module.h"
#include "module_api.h"

namespace m4face::video {
namespace {

struct Loaded {
  const module::VideoModuleApi* api = nullptr;
  Status status;
};

std::string program_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  std::string path(buf, static_cast<size_t>(n));
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

Loaded open_module() {
  Loaded r;
  const std::string path = video_module_path();
  const auto fail = [&](const std::string& why) {
    Location where;
    where.file = path;
    r.status = make_error(ErrorKind::kIo, "cannot load the video module: " + why, std::move(where));
    return r;
  };
  auto opened =
      open_program_module(M4FACE_VIDEO_MODULE_FILE, "video module (FFmpeg, audio and video)");
  if (!opened.ok()) {
    r.status = opened.error();
    return r;
  }
  void* handle = *opened;
  auto entry = reinterpret_cast<M4faceVideoModuleEntry>(dlsym(handle, module::kVideoModuleEntry));
  if (entry == nullptr) return fail(std::string("no symbol ") + module::kVideoModuleEntry);
  const module::VideoModuleApi* api = entry();
  if (api == nullptr || api->abi != module::kVideoModuleAbi ||
      api->layout != module::kVideoModuleLayout ||
      std::string(api->project_version) != M4FACE_VERSION) {
    return fail(std::string("it comes from another build of m4face (version ") +
                (api ? api->project_version : "?") + ", this program is " + M4FACE_VERSION +
                "); reinstall both together");
  }
  r.api = api;
  return r;
}

const Loaded& loaded() {
  static std::once_flag once;
  static Loaded l;
  std::call_once(once, [] { l = open_module(); });
  return l;
}

}  // namespace

std::string program_module_path(const std::string& file_name) {
  const char* dir = std::getenv("M4FACE_MODULE_DIR");
  const std::string folder =
      dir != nullptr && *dir != '\0' ? std::string(dir) : program_dir() + "/" M4FACE_MODULE_RELDIR;
  return folder + "/" + file_name;
}

Result<void*> open_program_module(const std::string& file_name, const std::string& what) {
  const std::string path = program_module_path(file_name);
  // RTLD_LAZY: the functions of the libraries it pulls in (~160 for the video module) are
  // bound when first called, not all at once (about 5 ms less); the modules are linked
  // with --no-undefined, so none is missing.
  void* handle = dlopen(path.c_str(), RTLD_LAZY | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* e = dlerror();
    Location where;
    where.file = path;
    return make_error(ErrorKind::kIo, "cannot load the " + what + ": " + (e ? e : "dlopen failed"),
                      std::move(where));
  }
  return handle;
}

std::string video_module_path() {
  return program_module_path(M4FACE_VIDEO_MODULE_FILE);
}

Status load_video_module() {
  return loaded().status;
}

Result<std::unique_ptr<Mp4Writer>> Mp4Writer::open(const std::string& path,
                                                   const Mp4Settings& settings) {
  const Loaded& l = loaded();
  if (!l.api) return l.status.error();
  return l.api->mp4_open(path, settings);
}

Result<std::unique_ptr<PngSequenceWriter>> PngSequenceWriter::open(
    const std::string& dir, const PngSequenceSettings& settings) {
  const Loaded& l = loaded();
  if (!l.api) return l.status.error();
  return l.api->png_sequence_open(dir, settings);
}

Result<std::unique_ptr<AudioReader>> AudioReader::open(const std::string& path,
                                                       const AudioReaderSettings& settings) {
  const Loaded& l = loaded();
  if (!l.api) return l.status.error();
  return l.api->audio_reader_open(path, settings);
}

Result<std::unique_ptr<AudioPlayer>> AudioPlayer::open(const std::string& path,
                                                       const AudioPlayerSettings& settings) {
  const Loaded& l = loaded();
  if (!l.api) return l.status.error();
  return l.api->audio_player_open(path, settings);
}

Result<AudioInfo> probe_audio(const std::string& path) {
  const Loaded& l = loaded();
  if (!l.api) return l.status.error();
  return l.api->probe(path);
}

Status run_frame_pipeline(const PipelineSettings& settings, const RenderFn& render,
                          std::span<FrameSink* const> sinks) {
  const Loaded& l = loaded();
  if (!l.api) return l.status;
  return l.api->pipeline(settings, render, sinks);
}

Status run_frames_sequential(const PipelineSettings& settings, const RenderFn& render,
                             std::span<FrameSink* const> sinks) {
  const Loaded& l = loaded();
  if (!l.api) return l.status;
  return l.api->sequential(settings, render, sinks);
}

}  // namespace m4face::video
