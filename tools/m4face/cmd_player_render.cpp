// m4face render STREAM [-o out.mp4] [--audio A] [--face F] [--size WxH] [--fps N] [--crf N]
//               [--preset P] [--audio-tail hold|cut] [--png-dir DIR] [--quiet]
//               [--camera front|three-quarter|side|bust] [--yaw D] [--pitch D]
//               [--background #RRGGBB|PNG]
// Renders a FAP stream on a face to an H.264/AAC MP4 (and/or numbered PNG frames).
// With --muscles ANIM and/or --expression NAME:W the muscle driver adds its motion to the
// stream's (or, with no stream, drives the face alone: for the animation's length, or one
// second of a still expression).
//
// Order of work, so that bad input fails before any frame is rendered: the size and rate
// are checked; the stream is read once in full (stdin is first copied to a temporary file)
// to know its duration and so the frame count; the face is loaded; the MP4 writer opens
// (probing the audio file, creating the temporary output beside -o) and the PNG folder
// is created; only then the driver, the GL context and the frame pipeline start.
// Output frame k shows the stream at t = k / fps (interpolated between stream frames), for
// every k with t < the stream's duration (last frame time + 1 / stream fps).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cli_output.h"
#include "cmd_player_common.h"
#include "cmd_player_muscle_options.h"
#include "cmd_player_render.h"
#include "face_files.h"

#include "cmd_player_face_options.h"
#include "cmd_player_render_batch.h"
#include "command.h"
#include "interrupt.h"
#include "m4face/codec/stream.h"
#include "m4face/deform/deformer.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/muscles.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/interop/capture_stream.h"  // ARKit captures open as streams too
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "m4face/video/audio_reader.h"
#include "m4face/video/frame_pipeline.h"
#include "m4face/video/frame_sink.h"
#include "m4face/video/module.h"
#include "m4face/video/mp4_writer.h"
#include "m4face/video/png_sequence_writer.h"
#include "phase_timings.h"
#include "progress_bar.h"

namespace m4face::cli {
namespace {

constexpr const char* kRenderCmd = "render";
// --audio-tail hold warns when the audio outlasts the stream by more than this (and
// is more than twice as long).
constexpr double kHoldWarnSeconds = 10;

int usage(const char* cmd, const std::string& message) {
  fail(cmd, message);
  return kExitUsage;
}

using FacePtr = std::shared_ptr<const face::FaceModel>;

// What run_render's GL thread hands over: the context (current on no thread, for the
// drawing thread to make current) and the renderer with the face uploaded, or the error.
struct GlStart {
  Status status;
  std::optional<render::OffscreenContext> ctx;
  std::optional<render::Renderer> renderer;
};

// The GL thread of run_render: context, shaders, then (once `face` arrives; nullptr when
// the command stopped before) the face upload and one frame of it, drawn with the
// command's options and read back, so that the frame loop's first frame finds llvmpipe's
// shader variants built.
GlStart start_gl(const video::FrameFormat& format, int samples, const render::DrawOptions& draw,
                 std::future<FacePtr> face, std::promise<void>& library_loaded,
                 PhaseTimings& timings) {
  GlStart g;
  double t0 = timings.now_ms(), cpu0 = PhaseTimings::thread_cpu_ms();
  // Ends a phase of this thread.
  const auto phase = [&](const char* name) {
    const double t = timings.now_ms(), cpu = PhaseTimings::thread_cpu_ms();
    timings.add_parallel(std::string("GL thread: ") + name, t0, t, cpu - cpu0);
    t0 = t;
    cpu0 = cpu;
  };
  auto ctx = render::OffscreenContext::create(format.width, format.height);
  library_loaded.set_value();
  if (!ctx.ok()) {
    g.status = ctx.error();
    return g;
  }
  g.ctx.emplace(std::move(*ctx));
  phase("library load (libOSMesa, LLVM), context");
  render::RendererSettings rs;
  rs.samples = samples;
  rs.cull_back_faces = true;  // a few silhouette pixels for a quarter of the GL time
  auto renderer = render::Renderer::create(g.ctx->get_proc_address(), rs);
  if (renderer.ok()) {
    g.renderer.emplace(std::move(*renderer));
  } else {
    g.status = renderer.error();
  }
  phase("shaders compiled");
  if (g.status.ok()) {
    const FacePtr f = face.get();
    phase("waited for the face");
    if (f) {
      g.status = g.renderer->set_face(*f);
      // Not zeroed: the readback writes all of it (and nothing reads it).
      const auto scratch = std::make_unique_for_overwrite<uint8_t[]>(format.bytes());
      if (g.status.ok()) g.status = g.renderer->draw({}, {}, draw, g.ctx->target());
      if (g.status.ok()) g.status = g.ctx->read_pixels({scratch.get(), format.bytes()});
      phase("face upload, a first frame (shader variants)");
    }
  }
  if (Status st = g.ctx->release_current(); !st.ok() && g.status.ok()) g.status = st;
  return g;
}

// Gives the GL thread its face once, or nullptr when destroyed before (an early return),
// so that the thread always ends.
class FaceHandOver {
 public:
  explicit FaceHandOver(std::promise<FacePtr>& promise) : promise_(promise) {}
  ~FaceHandOver() {
    if (!given_) promise_.set_value(nullptr);
  }
  void give(FacePtr face) {
    promise_.set_value(std::move(face));
    given_ = true;
  }
  FaceHandOver(const FaceHandOver&) = delete;
  FaceHandOver& operator=(const FaceHandOver&) = delete;

 private:
  std::promise<FacePtr>& promise_;
  bool given_ = false;
};

}  // namespace

Result<RenderSettingsChecked> check_render_settings(const RenderOptions& o) {
  auto bad = [](std::string m) { return make_error(ErrorKind::kUsage, std::move(m)); };
  if ((o.fps_given || o.fps != 0) && !(o.fps > 0 && o.fps <= kMaxOutputFps))
    return bad("--fps must be a frame rate above 0 and up to " +
               std::to_string(int(kMaxOutputFps)));
  if (o.samples != 1 && o.samples != 2 && o.samples != 4 && o.samples != 8)
    return bad("--samples must be 1, 2, 4 or 8, not " + std::to_string(o.samples));
  auto size = video::parse_frame_size(o.size);
  if (!size.ok()) return bad("--size: " + size.error().to_string());
  RenderSettingsChecked c;
  c.size = *size;
  if (o.audio_tail == "hold")
    c.tail = video::AudioTail::kHoldLastFrame;
  else if (o.audio_tail == "cut")
    c.tail = video::AudioTail::kCut;
  else
    return bad("--audio-tail must be hold or cut");
  return c;
}

int x264_thread_count() {
  // M4FACE_X264_THREADS (1..64) overrides, to measure or for a machine with many cores.
  if (const char* v = std::getenv("M4FACE_X264_THREADS"); v != nullptr && *v != '\0') {
    char* end = nullptr;
    const long n = std::strtol(v, &end, 10);
    if (*end == '\0' && n >= 1 && n <= 64) return static_cast<int>(n);
  }
  // One x264 frame thread per core rather than x264's own 1.5 per core: the render
  // thread keeps a core busy already, and fewer encoder threads preempt it less.
  return std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, 16);
}

int run_render(const RenderOptions& o, const char* cmd) {
  PhaseTimings timings;  // M4FACE_TIMINGS=1
  if (o.out_given && o.out.empty()) return usage(cmd, "-o names no file (an empty path)");
  if (o.out.empty() && o.png_dir.empty())
    return usage(cmd, "give -o out.mp4, --png-dir DIR or both");
  // MP4 needs a seekable file (its index is written at the front once the frames are known).
  if (o.out == "-")
    return usage(cmd,
                 "-o -: an MP4 cannot be written to stdout (its index is written at the "
                 "front once every frame is known); write it to a file, or use --png-dir");
  OutputTarget out_target;
  if (!o.out.empty()) {
    std::vector<std::string> inputs = face_files(o.face);  // the face's meshes, textures
    inputs.insert(inputs.end(), {o.stream, o.audio});
    auto t = resolve_output(o.out, inputs);
    if (!t.ok()) return usage(cmd, t.error().to_string());
    if (t->direct)
      return usage(cmd, o.out +
                            ": is not a regular file; an MP4 is written to a regular file "
                            "(its index is written at the front once every frame is known)");
    out_target = *t;
  }
  if (!o.png_dir.empty() && o.png_dir == o.out)
    return usage(cmd, "-o and --png-dir name the same path");
  auto checked = check_render_settings(o);
  if (!checked.ok()) return usage(cmd, checked.error().message);
  const video::FrameFormat size = checked->size;
  const video::AudioTail tail = checked->tail;
  if (!o.audio.empty() && o.out.empty()) return usage(cmd, "--audio needs an MP4 output (-o)");
  render::DrawOptions draw;
  render::Image background;  // a --background picture, which `draw` points at
  if (Status st = apply_camera_options(o.camera, draw, background); !st.ok()) {
    if (st.error().kind == ErrorKind::kUsage) return usage(cmd, st.error().message);
    return fail(cmd, st.error().to_string());
  }

  if (const std::string u = o.muscles.unused(); !u.empty()) return usage(cmd, u);
  if (o.stream.empty() && !o.muscles.active())
    return usage(cmd, "give a FAP stream, or --muscles / --expression");

  // Before any GL context exists: the frames are read back synchronously and the
  // encoder's threads use the other core, so llvmpipe rasterises on the render thread.
  // A readback one frame deep (glReadPixels into one of two pixel buffers, mapped a frame
  // later) with a rasteriser thread (LP_NUM_THREADS=1) overlaps nothing on Mesa 22.3:
  // llvmpipe's flush waits for its rasteriser (lp_setup_rasterize_scene), so the call that
  // started the readback took all the time (11.8 s of a 400-frame 640x480 render, the
  // mapping a frame later 0.09 s) and the whole command was slower (0.82 x, issue 18).
  render::tune_process_for_offscreen_frames(0);
  // The renderer flips the picture so that readback is top row first (Target::top_row_first).
  video::FrameFormat format = size;
  format.rows = video::RowOrder::kTopDown;
  // Start-up on three threads (M4FACE_TIMINGS=1 shows each phase). This one reads the
  // stream, loads the face and makes the driver; a second opens the MP4 writer (audio
  // probe and decoder, x264, the muxer); a third loads the GL library (libOSMesa and
  // libLLVM: about 0.1 s), creates the context, compiles the shaders, uploads the face
  // once it is loaded and draws a first frame of it, so that llvmpipe's shader variants
  // are built (or fetched from Mesa's shader cache) while the driver is being made; it
  // then hands the context over to this thread, which draws every frame. Errors are
  // reported in this order: stream, face, driver, MP4 writer, PNG folder, GL.
  std::promise<FacePtr> face_for_gl;
  // The dynamic loader loads one library at a time: the video module waits for the GL
  // library, which the GL thread needs for more work after it (shaders, the first frame).
  std::promise<void> gl_library_loaded;
  std::shared_future<void> gl_library = gl_library_loaded.get_future().share();
  std::future<GlStart> gl_start = std::async(
      std::launch::async, [&timings, &format, &draw, &gl_library_loaded,
                           face = face_for_gl.get_future(), samples = o.samples]() mutable {
        return start_gl(format, samples, draw, std::move(face), gl_library_loaded, timings);
      });
  // Every return from here on hands the GL thread its face (or none), so that it ends.
  FaceHandOver hand_over{face_for_gl};
  InterruptGuard guard;
  clear_interrupt();

  std::optional<StreamInput> input;
  StreamLength length;
  if (!o.stream.empty()) {
    auto in = StreamInput::open(o.stream);
    if (!in.ok()) return fail(cmd, in.error().to_string());
    input.emplace(std::move(*in));
    auto l = measure_stream(input->path());
    if (!l.ok()) return fail(cmd, input->rename(l.error()).to_string());
    length = *l;
  }
  timings.mark("options, stream read and measured");
  const double fps = o.fps > 0 ? o.fps : input ? std::min(length.stream_fps, kMaxOutputFps) : 25;

  video::Mp4Settings ms;  // before the future: the writer's thread reads it
  std::future<Result<std::unique_ptr<video::Mp4Writer>>> mp4_opening;
  if (!o.out.empty()) {
    ms.frame = format;
    const FrameRate rate = frame_rate_fraction(fps);
    ms.fps_num = rate.num;
    ms.fps_den = rate.den;
    ms.crf = o.crf;
    ms.preset = o.preset;
    ms.x264_threads = x264_thread_count();
    ms.audio_path = o.audio;
    ms.audio_tail = tail;
    ms.cancel = interrupt_flag();
    // On the writer's thread: its CPU counts from its start (steps before the first one).
    ms.on_open_step = [&timings, last = timings.now_ms(),
                       last_cpu = 0.0](const char* step) mutable {
      const double now = timings.now_ms(), cpu = PhaseTimings::thread_cpu_ms();
      timings.add_parallel(std::string("MP4 writer thread: ") + step, last, now, cpu - last_cpu);
      last = now;
      last_cpu = cpu;
    };
    mp4_opening = std::async(std::launch::async, [&ms, &out_target, gl_library] {
      // The video module (FFmpeg, x264: player/video/module) loads here, after the GL
      // library and beside the face; its error, if any, is Mp4Writer::open's.
      gl_library.wait();
      ms.on_open_step("waited for the GL library load");
      if (video::load_video_module().ok()) ms.on_open_step("video module (FFmpeg) loaded");
      return video::Mp4Writer::open(out_target.path, ms);
    });
  }
  face::LoadOptions lo;
  lo.warn = [cmd](const std::string& w) {
    std::fprintf(stderr, "m4face %s: warning: %s\n", cmd, w.c_str());
  };
  auto loaded = load_command_face(o.face, lo, !o.no_complete);
  if (!loaded.ok()) return fail(cmd, loaded.error().to_string());
  const auto face = std::make_shared<const face::FaceModel>(std::move(*loaded));
  hand_over.give(face);
  timings.mark("face loaded");
  std::optional<MuscleInputs> muscles;
  if (o.muscles.active()) {
    auto m = load_muscle_inputs(o.muscles, *face, fps);
    if (!m.ok() && m.error().kind == ErrorKind::kUsage) return usage(cmd, m.error().message);
    if (!m.ok()) return fail(cmd, m.error().to_string());
    muscles.emplace(std::move(*m));
  }
  // Without a stream a still expression shows for a second.
  const double duration = std::max(input ? length.duration_s : 0.0,
                                   muscles ? muscles->duration(fps, input ? 0.0 : 1.0) : 0.0);
  const int64_t frame_count = output_frame_count(duration, fps);

  drive::DriverSettings settings;
  settings.deform.fold_guard = !o.no_fold_guard;
  settings.warn = lo.warn;
  // The deformer's coefficients, computed once per face (about 0.1 s) and reused.
  settings.deform.cache_dir = coefficient_cache_dir(o.cache_dir);
  std::unique_ptr<drive::Driver> driver;
  std::unique_ptr<drive::MuscleDriver> muscle_driver;
  if (muscles) {
    auto d = drive::MuscleDriver::create(*face, muscles->set, settings, muscles->mode);
    if (!d.ok()) return fail(cmd, d.error().to_string());
    muscle_driver = std::move(*d);
  } else {
    auto d = drive::Driver::create(*face, settings);
    if (!d.ok()) return fail(cmd, d.error().to_string());
    driver = std::move(*d);
  }
  std::unique_ptr<codec::FapStream> stream;
  std::unique_ptr<drive::FapSampler> sampler;
  if (input) {
    auto s = interop::open_any_stream(input->path());
    if (!s.ok()) return fail(cmd, input->rename(s.error()).to_string());
    stream = std::move(*s);
    drive::SamplerSettings ss;
    ss.resolve = settings.resolve;
    sampler = std::make_unique<drive::FapSampler>(*stream, ss);
  }
  std::vector<double> contractions(muscles ? muscles->set.size() : 0);
  timings.mark("driver: control points, coefficients, fold guard");

  // The MP4 writer (its thread loads the video module after the GL library) is waited for
  // only now, after the driver, which needs it not.
  std::vector<video::FrameSink*> sinks;
  std::unique_ptr<video::Mp4Writer> mp4;
  if (mp4_opening.valid()) {
    auto w = mp4_opening.get();
    timings.mark("waited for the MP4 writer");
    // kUsage: a setting given on the command line (CRF, preset) is out of range.
    if (!w.ok() && w.error().kind == ErrorKind::kUsage) return usage(cmd, w.error().to_string());
    if (!w.ok()) return fail(cmd, w.error().to_string());
    mp4 = std::move(*w);
    sinks.push_back(mp4.get());
    // Holding the last frame for audio much longer than the stream costs an encoded frame
    // per frame of audio: said before the work starts.
    const video::AudioInfo* audio = mp4->audio_info();
    if (input && audio && tail == video::AudioTail::kHoldLastFrame &&
        audio->duration > 2 * length.duration_s &&
        audio->duration > length.duration_s + kHoldWarnSeconds) {
      std::fprintf(stderr,
                   "m4face %s: warning: %s lasts %.1f s, the stream %.1f s: --audio-tail "
                   "hold repeats the last frame for %.1f s more (%lld frames to encode); "
                   "--audio-tail cut stops the audio at the stream's end\n",
                   cmd, o.audio.c_str(), audio->duration, length.duration_s,
                   audio->duration - length.duration_s,
                   static_cast<long long>(std::ceil((audio->duration - length.duration_s) * fps)));
    }
  }
  std::unique_ptr<video::PngSequenceWriter> png;
  if (!o.png_dir.empty()) {
    video::PngSequenceSettings ps;
    ps.frame = format;
    auto w = video::PngSequenceWriter::open(o.png_dir, ps);
    if (!w.ok()) return fail(cmd, w.error().to_string());
    png = std::move(*w);
    sinks.push_back(png.get());
  }

  GlStart gl = gl_start.get();
  timings.mark("waited for the GL thread");
  if (!gl.status.ok()) return fail(cmd, gl.status.error().to_string());
  if (Status st = gl.ctx->make_current(); !st.ok()) return fail(cmd, st.error().to_string());
  render::OffscreenContext* ctx = &*gl.ctx;
  render::Renderer* renderer = &*gl.renderer;
  const render::Target target = ctx->target();

  std::vector<float> positions(face->positions.size());
  drive::FapValues values;
  const auto render_frame = [&](int64_t index, uint8_t* rgba) -> Status {
    const double t = static_cast<double>(index) / fps;
    if (index == 0) timings.mark("frame loop set up");
    if (sampler) {
      auto more = sampler->sample(t, values);
      if (!more.ok()) return input->rename(more.error());
    }
    if (muscle_driver) {
      muscles->at(t, contractions);
      muscle_driver->apply(contractions, values, positions, {});
    } else {
      driver->apply(values, positions, {});
    }
    if (index == 0) timings.mark("first frame: stream sampled, face deformed");
    if (Status st = renderer->draw(positions, {}, draw, target); !st.ok()) return st;
    if (index == 0) timings.mark("first frame: drawn");
    Status read = ctx->read_pixels({rgba, format.bytes()});
    if (index == 0) timings.mark("first frame: rasterised and read back");
    return read;
  };

  ProgressBar bar(frame_count, cmd, o.quiet ? ProgressMode::kNever : ProgressMode::kAuto);
  video::PipelineSettings pipe;
  pipe.frame = format;
  pipe.frame_count = frame_count;
  pipe.progress = [&bar, &timings, frame_count](int64_t done) {
    if (done == 1) timings.mark("first frame encoded");
    if (done == frame_count) timings.end_loop();  // while the encoder's threads still run
    bar.update(done);
  };
  pipe.cancel = interrupt_flag();
  timings.begin_loop();
  Status st = video::run_frame_pipeline(pipe, render_frame, sinks);
  timings.mark("the other frames, then the finish (flush, index)");
  if (!st.ok()) {
    bar.finish();
    const std::string what = o.out.empty() ? o.png_dir : o.out;
    return fail(cmd,
                explain_interrupt(st.error()).to_string() + " (no output written to " + what + ")");
  }
  bar.finish();
  if (!o.quiet) {
    std::fprintf(stderr, "m4face %s: %lld frames at %g fps (%.2f s)", cmd,
                 static_cast<long long>(frame_count), fps, static_cast<double>(frame_count) / fps);
    if (mp4) {
      std::fprintf(stderr, " -> %s", o.out.c_str());
      if (mp4->frames_written() > frame_count)
        std::fprintf(stderr, " (last frame held %lld more frames for the audio)",
                     static_cast<long long>(mp4->frames_written() - frame_count));
    }
    if (png) std::fprintf(stderr, " -> %s/", o.png_dir.c_str());
    std::fprintf(stderr, "\n");
  }
  timings.print(cmd);
  return kExitOk;
}

void add_render_options(CLI::App& sub, RenderOptions& o) {
  RenderOptions* p = &o;
  sub.add_option("--face", p->face, "Face description (.json) or mesh; default: the default head");
  sub.add_option("--size", p->size, "Frame size WxH, even, 16x16 up to 1920x1080")
      ->capture_default_str();
  sub.add_option("--fps", p->fps,
                 "Output frame rate, above 0 and up to 240; default: the stream's own")
      ->each([p](const std::string&) { p->fps_given = true; });
  sub.add_option("--crf", p->crf, "x264 constant rate factor, 0 (lossless) .. 51")
      ->capture_default_str();
  sub.add_option("--preset", p->preset, "x264 preset (ultrafast .. veryslow)")
      ->capture_default_str();
  sub.add_option("--png-dir", p->png_dir,
                 "Also (or, without -o, only) write frame_000000.png, ... into this folder");
  sub.add_option("--samples", p->samples,
                 "Multisampling: 1 (off), 2, 4 or 8 (smoother edges, about 3x the GL time)")
      ->capture_default_str();
  add_camera_options(sub, p->camera);
  sub.add_flag("-q,--quiet", p->quiet, "No progress bar and no summary line");
  sub.add_option("--cache-dir", p->cache_dir, kCacheDirHelp)
      ->check(CLI::Validator([](std::string& v) { return cache_dir_problem(v); }, "FOLDER"));
  sub.add_flag("--no-fold-guard", p->no_fold_guard,
               "Leave the skin as the DFFD alone deforms it: no fold guard (to compare, or for a "
               "face where it misbehaves)");
  add_complete_flag(sub, p->no_complete);
}

namespace {

RunFn add_render(CLI::App& sub) {
  auto o = std::make_shared<RenderOptions>();
  auto batch = std::make_shared<BatchOptions>();
  sub.add_option("stream", batch->streams,
                 "FAP stream (.fap or .fba, told apart by content; - for stdin); optional with "
                 "muscles. Several streams with --out-dir");
  sub.add_option("-o,--output", o->out,
                 "Output MP4 file (H.264 + AAC), written via a temporary file (a regular file: "
                 "an MP4 cannot stream to stdout)")
      ->each([p = o.get()](const std::string&) { p->out_given = true; });
  add_muscle_options(sub, o->muscles);
  sub.add_option("--audio", o->audio,
                 "Audio file to mux (anything FFmpeg decodes: WAV, MP3, AAC, FLAC, ...); its "
                 "first sample plays with the first frame");
  sub.add_option("--audio-tail", o->audio_tail,
                 "Audio longer than the stream: hold (repeat the last frame until the audio "
                 "ends; each held frame is encoded, so an hour of audio on a short stream "
                 "costs an hour of video, and a warning says so up front) or cut (stop the "
                 "audio at the stream's end). Shorter audio is padded with silence")
      ->capture_default_str();
  add_render_options(sub, *o);
  add_batch_options(sub, *batch);
  return [o, batch]() -> int {
    if (batch->active()) return run_render_batch(*o, *batch, kRenderCmd);
    if (!batch->streams.empty()) o->stream = batch->streams.front();
    return run_render(*o, kRenderCmd);
  };
}

}  // namespace

M4FACE_COMMAND(render, 70, "Render a FAP stream on a face to MP4 (H.264 + AAC) or PNG frames",
               add_render)

}  // namespace m4face::cli
