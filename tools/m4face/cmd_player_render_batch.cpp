// m4face render A.fap B.fap ... --out-dir DIR [--audio-dir D] [render options]
// Renders many streams in one process: the face, the deformer's coefficients, the GL
// context and the renderer (its compiled shaders) are made once, then each stream is
// rendered to DIR/<base name>.mp4, with D/<base name>.<wav|mp3|...> as its audio when
// --audio-dir is given. One progress bar counts the frames of all streams. A stream that
// fails (bad file, bad audio, write error) is reported with its file name as soon as it
// fails, leaves no output, and the others still render; the exit code is 1 at the end if
// any failed. Ctrl-C stops the whole batch (the stream being rendered leaves no output;
// those already written stay).
#include "cmd_player_render_batch.h"
#include "cmd_player_face_options.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cmd_player_camera_options.h"
#include "cmd_player_common.h"
#include "cmd_player_render.h"
#include "command.h"
#include "interrupt.h"
#include "m4face/codec/stream.h"
#include "m4face/deform/deformer.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/interop/capture_stream.h"
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "m4face/video/frame_pipeline.h"
#include "m4face/video/mp4_writer.h"
#include "progress_bar.h"

namespace m4face::cli {
namespace {

namespace fs = std::filesystem;

// Audio files looked for beside a stream's base name, in this order.
constexpr const char* kAudioExtensions[] = {".wav", ".flac", ".mp3", ".m4a",
                                            ".aac", ".ogg",  ".opus"};

int usage(const char* cmd, const std::string& message) {
  fail(cmd, message);
  return kExitUsage;
}

// One stream of the batch, after the first pass.
struct Job {
  std::string stream;  // as given
  std::string out;     // DIR/<stem>.mp4
  std::string audio;   // paired audio, or empty
  std::optional<StreamInput> input;
  StreamLength length;
  double fps = 25;
  int64_t frames = 0;
};

}  // namespace

void add_batch_options(CLI::App& sub, BatchOptions& b) {
  BatchOptions* p = &b;
  sub.add_option("--out-dir", p->out_dir,
                 "Render every stream given to OUT_DIR/<base name>.mp4 in one process (the "
                 "face and the GL context are loaded once); created if missing");
  sub.add_option("--audio-dir", p->audio_dir,
                 "With --out-dir: mux AUDIO_DIR/<base name>.wav (or .flac, .mp3, .m4a, .aac, "
                 ".ogg, .opus) with each stream that has one");
}

std::string find_paired_audio(const std::string& audio_dir, const std::string& stream) {
  const std::string stem = fs::path(stream).stem().string();
  for (const char* ext : kAudioExtensions) {
    const fs::path p = fs::path(audio_dir) / (stem + ext);
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  return {};
}

int run_render_batch(const RenderOptions& o, const BatchOptions& b, const char* cmd) {
  if (b.out_dir.empty()) return usage(cmd, "more than one stream: give --out-dir DIR");
  if (b.streams.empty()) return usage(cmd, "--out-dir: give the streams to render");
  if (!o.out.empty())
    return usage(cmd, "-o names one output; with --out-dir each stream gets DIR/<name>.mp4");
  if (!o.png_dir.empty()) return usage(cmd, "--png-dir renders one stream; not with --out-dir");
  if (!o.audio.empty())
    return usage(cmd, "--audio is for one stream; with --out-dir use --audio-dir");
  if (o.muscles.active())
    return usage(cmd, "--muscles and --expression render one stream; not with --out-dir");
  if (const std::string u = o.muscles.unused(); !u.empty()) return usage(cmd, u);
  if (!b.audio_dir.empty() && !fs::is_directory(b.audio_dir))
    return usage(cmd, "--audio-dir " + b.audio_dir + ": not a folder");
  auto checked = check_render_settings(o);  // the same rules as one stream's render
  if (!checked.ok()) return usage(cmd, checked.error().message);
  const video::FrameFormat size = checked->size;
  const video::AudioTail tail = checked->tail;
  render::DrawOptions draw;  // --camera, --yaw, --pitch, --background, as run_render
  render::Image background;  // a --background picture, which `draw` points at
  if (Status st = apply_camera_options(o.camera, draw, background); !st.ok()) {
    if (st.error().kind == ErrorKind::kUsage) return usage(cmd, st.error().message);
    return fail(cmd, st.error().to_string());
  }
  // Two streams with one base name would write one file.
  std::map<std::string, std::string> by_stem;
  for (const std::string& s : b.streams) {
    if (s == "-") return usage(cmd, "stdin (-) is one stream; not with --out-dir");
    const std::string stem = fs::path(s).stem().string();
    if (stem.empty()) return usage(cmd, s + ": no base name to name its output after");
    auto [it, fresh] = by_stem.emplace(stem, s);
    if (!fresh) return usage(cmd, it->second + " and " + s + " would both write " + stem + ".mp4");
  }

  render::tune_process_for_offscreen_frames(0);
  const std::jthread preload([] { render::preload_offscreen_library(); });
  InterruptGuard guard;
  clear_interrupt();

  std::error_code ec;
  fs::create_directories(b.out_dir, ec);
  if (ec || !fs::is_directory(b.out_dir))
    return fail(cmd, b.out_dir + ": cannot create the output folder" +
                         (ec ? " (" + ec.message() + ")" : std::string()));

  int failed = 0;
  // Each failure names its stream (errors about the stream's content already do).
  const auto report = [&](const Job& j, const std::string& message) {
    ++failed;
    const std::string named =
        message.find(j.stream) == std::string::npos ? j.stream + ": " + message : message;
    std::fprintf(stderr, "m4face %s: %s (no output written to %s)\n", cmd, named.c_str(),
                 j.out.c_str());
  };

  // First pass: every stream's length (a bad stream fails here, before any frame).
  std::vector<Job> jobs;
  int64_t total_frames = 0;
  for (const std::string& s : b.streams) {
    Job j;
    j.stream = s;
    j.out = (fs::path(b.out_dir) / (fs::path(s).stem().string() + ".mp4")).string();
    auto in = StreamInput::open(s);
    if (!in.ok()) {
      report(j, in.error().to_string());
      continue;
    }
    auto l = measure_stream(in->path());
    if (!l.ok()) {
      report(j, in->rename(l.error()).to_string());
      continue;
    }
    if (!b.audio_dir.empty()) {
      j.audio = find_paired_audio(b.audio_dir, s);
      if (j.audio.empty())
        std::fprintf(stderr,
                     "m4face %s: warning: no audio %s/%s.* for %s; rendered without audio\n", cmd,
                     b.audio_dir.c_str(), fs::path(s).stem().string().c_str(), s.c_str());
    }
    j.input.emplace(std::move(*in));
    j.length = *l;
    j.fps = o.fps > 0 ? o.fps : j.length.stream_fps;
    j.frames = output_frame_count(j.length.duration_s, j.fps);
    total_frames += j.frames;
    jobs.push_back(std::move(j));
  }

  // Made once: the face, the driver (coefficients from the cache), the GL context and the
  // renderer with the face uploaded.
  face::LoadOptions lo;
  lo.warn = [cmd](const std::string& w) {
    std::fprintf(stderr, "m4face %s: warning: %s\n", cmd, w.c_str());
  };
  auto face = load_command_face(o.face, lo, !o.no_complete);
  if (!face.ok()) return fail(cmd, face.error().to_string());
  drive::DriverSettings settings;
  settings.deform.fold_guard = !o.no_fold_guard;
  settings.warn = lo.warn;
  settings.deform.cache_dir = coefficient_cache_dir(o.cache_dir);  // as run_render
  auto driver = drive::Driver::create(*face, settings);
  if (!driver.ok()) return fail(cmd, driver.error().to_string());
  video::FrameFormat format = size;
  format.rows = video::RowOrder::kTopDown;
  auto ctx = render::OffscreenContext::create(format.width, format.height);
  if (!ctx.ok()) return fail(cmd, ctx.error().to_string());
  render::RendererSettings rs;
  rs.samples = o.samples;
  rs.cull_back_faces = true;  // as run_render
  auto renderer = render::Renderer::create(ctx->get_proc_address(), rs);
  if (!renderer.ok()) return fail(cmd, renderer.error().to_string());
  if (Status st = renderer->set_face(*face); !st.ok()) return fail(cmd, st.error().to_string());
  const render::Target target = ctx->target();
  std::vector<float> positions(face->positions.size());
  drive::FapValues values;

  ProgressBar bar(total_frames, cmd, o.quiet ? ProgressMode::kNever : ProgressMode::kAuto);
  int64_t frames_before = 0;  // frames of the streams finished (or failed) so far
  int rendered = 0;
  int64_t frames_rendered = 0;
  for (Job& j : jobs) {
    if (interrupt_requested()) break;
    const int64_t base = frames_before;
    frames_before += j.frames;
    video::Mp4Settings ms;
    ms.frame = format;
    const FrameRate rate = frame_rate_fraction(j.fps);
    ms.fps_num = rate.num;
    ms.fps_den = rate.den;
    ms.crf = o.crf;
    ms.preset = o.preset;
    ms.x264_threads = x264_thread_count();
    ms.audio_path = j.audio;
    ms.audio_tail = tail;
    ms.cancel = interrupt_flag();
    auto w = video::Mp4Writer::open(j.out, ms);
    if (!w.ok() && w.error().kind == ErrorKind::kUsage) {
      bar.finish();
      return usage(cmd, w.error().to_string());  // --crf or --preset: the same for all
    }
    if (!w.ok()) {
      report(j, w.error().to_string());
      bar.update(frames_before);
      continue;
    }
    auto s = interop::open_any_stream(j.input->path());
    if (!s.ok()) {
      report(j, j.input->rename(s.error()).to_string());
      bar.update(frames_before);
      continue;
    }
    drive::SamplerSettings ss;
    ss.resolve = settings.resolve;
    drive::FapSampler sampler(**s, ss);
    (*driver)->reset();
    const double fps = j.fps;
    const auto render_frame = [&](int64_t index, uint8_t* rgba) -> Status {
      auto more = sampler.sample(static_cast<double>(index) / fps, values);
      if (!more.ok()) return j.input->rename(more.error());
      (*driver)->apply(values, positions, {});
      if (Status st = renderer->draw(positions, {}, draw, target); !st.ok()) return st;
      return ctx->read_pixels({rgba, format.bytes()});
    };
    video::FrameSink* sinks[] = {(*w).get()};
    video::PipelineSettings pipe;
    pipe.frame = format;
    pipe.frame_count = j.frames;
    pipe.progress = [&bar, base](int64_t done) { bar.update(base + done); };
    pipe.cancel = interrupt_flag();
    Status st = video::run_frame_pipeline(pipe, render_frame, sinks);
    if (!st.ok()) {
      (*w).reset();  // removes the partial output
      report(j, explain_interrupt(st.error()).to_string());
      bar.update(frames_before);
      continue;
    }
    ++rendered;
    frames_rendered += j.frames;
  }
  bar.finish();
  const int total = static_cast<int>(b.streams.size());
  if (interrupt_requested()) {
    std::fprintf(stderr, "m4face %s: %s; %d of %d streams were rendered to %s\n", cmd,
                 interrupted_error().to_string().c_str(), rendered, total, b.out_dir.c_str());
    return kExitFailure;
  }
  if (!o.quiet || failed > 0) {
    std::fprintf(stderr, "m4face %s: %d of %d streams rendered to %s/ (%lld frames)", cmd, rendered,
                 total, b.out_dir.c_str(), static_cast<long long>(frames_rendered));
    if (failed > 0) std::fprintf(stderr, "; %d failed", failed);
    std::fprintf(stderr, "\n");
  }
  return failed > 0 ? kExitFailure : kExitOk;
}

}  // namespace m4face::cli
