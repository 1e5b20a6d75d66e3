// m4face render STREAM [-o out.mp4] [--audio A] [--face F] [--size WxH] [--fps N] [--crf N]
//               [--preset P] [--audio-tail hold|cut] [--png-dir DIR] [--quiet]
// Renders a FAP stream on a face to an H.264/AAC MP4 (and/or numbered PNG frames).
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
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cli_output.h"
#include "cmd_player_common.h"
#include "command.h"
#include "m4face/codec/stream.h"
#include "m4face/deform/deformer.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "m4face/video/frame_pipeline.h"
#include "m4face/video/audio_reader.h"
#include "m4face/video/frame_sink.h"
#include "m4face/video/interrupt.h"
#include "m4face/video/mp4_writer.h"
#include "m4face/video/png_sequence_writer.h"
#include "m4face/video/progress_bar.h"

namespace m4face::cli {
namespace {

constexpr const char* kCmd = "render";
// --audio-tail hold warns when the audio outlasts the stream by more than this (and
// is more than twice as long).
constexpr double kHoldWarnSeconds = 10;

struct Options {
  std::string stream;
  std::string out;
  std::string audio;
  std::string face;
  std::string size = "640x480";
  double fps = 0;
  int crf = video::Mp4Settings{}.crf;
  std::string preset = video::Mp4Settings{}.preset;
  std::string audio_tail = "hold";
  std::string png_dir;
  // No multisampling by default: on Mesa's llvmpipe 4x (or 2x) MSAA triples the GL cost of
  // a 640x480 frame (about 20 ms of CPU instead of 7, bench_render_mp4 BM_RenderSamples),
  // which would make the renderer, not the encoder, the limit by far.
  int samples = 1;
  bool quiet = false;
  bool no_fold_guard = false;
  std::string cache_dir;
  bool out_given = false, fps_given = false;  // -o '' and --fps 0 are usage errors
};

int usage(const std::string& message) {
  fail(kCmd, message);
  return kExitUsage;
}

int run(const Options& o) {
  if (o.out_given && o.out.empty()) return usage("-o names no file (an empty path)");
  if (o.out.empty() && o.png_dir.empty()) return usage("give -o out.mp4, --png-dir DIR or both");
  if (o.fps_given && !(o.fps > 0 && o.fps <= kMaxOutputFps))
    return usage("--fps must be a frame rate above 0 and up to " + std::to_string(int(kMaxOutputFps)));
  if (o.samples != 1 && o.samples != 2 && o.samples != 4 && o.samples != 8)
    return usage("--samples must be 1, 2, 4 or 8, not " + std::to_string(o.samples));
  // MP4 needs a seekable file (its index is written at the front once the frames are known).
  if (o.out == "-")
    return usage("-o -: an MP4 cannot be written to stdout (its index is written at the front "
                 "once every frame is known); write it to a file, or use --png-dir");
  OutputTarget out_target;
  if (!o.out.empty()) {
    auto t = resolve_output(o.out, {o.stream, o.audio, o.face});
    if (!t.ok()) return usage(t.error().to_string());
    if (t->direct)
      return usage(o.out + ": is not a regular file; an MP4 is written to a regular file "
                   "(its index is written at the front once every frame is known)");
    out_target = *t;
  }
  if (!o.png_dir.empty() && o.png_dir == o.out) return usage("-o and --png-dir name the same path");
  auto size = video::parse_frame_size(o.size);
  if (!size.ok()) return usage("--size: " + size.error().to_string());
  video::AudioTail tail;
  if (o.audio_tail == "hold")
    tail = video::AudioTail::kHoldLastFrame;
  else if (o.audio_tail == "cut")
    tail = video::AudioTail::kCut;
  else
    return usage("--audio-tail must be hold or cut");
  if (!o.audio.empty() && o.out.empty()) return usage("--audio needs an MP4 output (-o)");

  // Before any GL context exists: the frames are read back synchronously and the
  // encoder's threads use the other core, so llvmpipe rasterises on the render thread.
  render::tune_process_for_offscreen_frames(0);
  // The GL library loads while the stream, the face and the encoder are being opened.
  const std::jthread preload([] { render::preload_offscreen_library(); });
  video::InterruptGuard guard;
  video::clear_interrupt();

  auto input = StreamInput::open(o.stream);
  if (!input.ok()) return fail(kCmd, input.error().to_string());
  auto length = measure_stream(input->path());
  if (!length.ok()) return fail(kCmd, input->rename(length.error()).to_string());
  const double fps = o.fps > 0 ? o.fps : std::min(length->stream_fps, kMaxOutputFps);
  const int64_t frame_count = output_frame_count(length->duration_s, fps);
  // Holding the last frame for audio much longer than the stream costs an encoded frame
  // per frame of audio: said before the work starts.
  if (!o.audio.empty() && tail == video::AudioTail::kHoldLastFrame) {
    auto audio = video::probe_audio(o.audio);
    if (audio.ok() && audio->duration > 2 * length->duration_s &&
        audio->duration > length->duration_s + kHoldWarnSeconds) {
      std::fprintf(stderr,
                   "m4face render: warning: %s lasts %.1f s, the stream %.1f s: --audio-tail "
                   "hold repeats the last frame for %.1f s more (%lld frames to encode); "
                   "--audio-tail cut stops the audio at the stream's end\n",
                   o.audio.c_str(), audio->duration, length->duration_s,
                   audio->duration - length->duration_s,
                   static_cast<long long>(std::ceil((audio->duration - length->duration_s) * fps)));
    }
  }

  face::LoadOptions lo;
  lo.warn = [](const std::string& w) {
    std::fprintf(stderr, "m4face render: warning: %s\n", w.c_str());
  };
  auto face = o.face.empty() ? face::load_default_face(lo) : face::load_face(o.face, lo);
  if (!face.ok()) return fail(kCmd, face.error().to_string());

  // The renderer flips the picture so that readback is top row first (Target::top_row_first).
  video::FrameFormat format = *size;
  format.rows = video::RowOrder::kTopDown;
  std::vector<video::FrameSink*> sinks;
  std::unique_ptr<video::Mp4Writer> mp4;
  if (!o.out.empty()) {
    video::Mp4Settings ms;
    ms.frame = format;
    const FrameRate rate = frame_rate_fraction(fps);
    ms.fps_num = rate.num;
    ms.fps_den = rate.den;
    ms.crf = o.crf;
    ms.preset = o.preset;
    // One x264 frame thread per core rather than x264's own 1.5 per core: the render
    // thread keeps a core busy already, and fewer encoder threads preempt it less.
    ms.x264_threads = std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, 16);
    ms.audio_path = o.audio;
    ms.audio_tail = tail;
    auto w = video::Mp4Writer::open(out_target.path, ms);
    // kUsage: a setting given on the command line (CRF, preset) is out of range.
    if (!w.ok() && w.error().kind == ErrorKind::kUsage) return usage(w.error().to_string());
    if (!w.ok()) return fail(kCmd, w.error().to_string());
    mp4 = std::move(*w);
    sinks.push_back(mp4.get());
  }
  std::unique_ptr<video::PngSequenceWriter> png;
  if (!o.png_dir.empty()) {
    video::PngSequenceSettings ps;
    ps.frame = format;
    auto w = video::PngSequenceWriter::open(o.png_dir, ps);
    if (!w.ok()) return fail(kCmd, w.error().to_string());
    png = std::move(*w);
    sinks.push_back(png.get());
  }

  drive::DriverSettings settings;
  settings.deform.fold_guard = !o.no_fold_guard;
  settings.warn = lo.warn;
  // The deformer's coefficients, computed once per face (about 0.1 s) and reused.
  settings.deform.cache_dir = coefficient_cache_dir(o.cache_dir);
  auto driver = drive::Driver::create(*face, settings);
  if (!driver.ok()) return fail(kCmd, driver.error().to_string());
  auto stream = codec::open_fap_stream(input->path());
  if (!stream.ok()) return fail(kCmd, input->rename(stream.error()).to_string());
  drive::SamplerSettings ss;
  ss.resolve = settings.resolve;
  drive::FapSampler sampler(**stream, ss);

  auto ctx = render::OffscreenContext::create(format.width, format.height);
  if (!ctx.ok()) return fail(kCmd, ctx.error().to_string());
  render::RendererSettings rs;
  rs.samples = o.samples;
  auto renderer = render::Renderer::create(ctx->get_proc_address(), rs);
  if (!renderer.ok()) return fail(kCmd, renderer.error().to_string());
  if (Status st = renderer->set_face(*face); !st.ok()) return fail(kCmd, st.error().to_string());
  const render::Target target = ctx->target();
  render::DrawOptions draw;

  std::vector<float> positions(face->positions.size());
  drive::FapValues values;
  const auto render_frame = [&](int64_t index, uint8_t* rgba) -> Status {
    auto more = sampler.sample(static_cast<double>(index) / fps, values);
    if (!more.ok()) return input->rename(more.error());
    (*driver)->apply(values, positions, {});
    if (Status st = renderer->draw(positions, {}, draw, target); !st.ok()) return st;
    return ctx->read_pixels({rgba, format.bytes()});
  };

  video::ProgressBar bar(frame_count, "render",
                         o.quiet ? video::ProgressMode::kNever : video::ProgressMode::kAuto);
  video::PipelineSettings pipe;
  pipe.frame = format;
  pipe.frame_count = frame_count;
  pipe.progress = &bar;
  Status st = video::run_frame_pipeline(pipe, render_frame, sinks);
  if (!st.ok()) {
    bar.finish();
    const std::string what = o.out.empty() ? o.png_dir : o.out;
    return fail(kCmd, st.error().to_string() + " (no output written to " + what + ")");
  }
  bar.finish();
  if (!o.quiet) {
    std::fprintf(stderr, "m4face render: %lld frames at %g fps (%.2f s)",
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
  return kExitOk;
}

RunFn add_render(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("stream", o->stream,
                 "FAP stream (.fap or .fba, told apart by content; - for stdin)")
      ->required();
  auto* out = sub.add_option("-o,--output", o->out,
                             "Output MP4 file (H.264 + AAC), written via a temporary file (a "
                             "regular file: an MP4 cannot stream to stdout)");
  sub.add_option("--audio", o->audio,
                 "Audio file to mux (anything FFmpeg decodes: WAV, MP3, AAC, FLAC, ...); its "
                 "first sample plays with the first frame");
  sub.add_option("--audio-tail", o->audio_tail,
                 "Audio longer than the stream: hold (repeat the last frame until the audio "
                 "ends; each held frame is encoded, so an hour of audio on a short stream "
                 "costs an hour of video, and a warning says so up front) or cut (stop the "
                 "audio at the stream's end). Shorter audio is padded with silence")
      ->capture_default_str();
  sub.add_option("--face", o->face, "Face description (.json) or mesh; default: the default head");
  sub.add_option("--size", o->size, "Frame size WxH, even, 16x16 up to 1920x1080")
      ->capture_default_str();
  auto* fps = sub.add_option("--fps", o->fps,
                             "Output frame rate, above 0 and up to 240; default: the stream's own");
  sub.add_option("--crf", o->crf, "x264 constant rate factor, 0 (lossless) .. 51")
      ->capture_default_str();
  sub.add_option("--preset", o->preset, "x264 preset (ultrafast .. veryslow)")
      ->capture_default_str();
  sub.add_option("--png-dir", o->png_dir,
                 "Also (or, without -o, only) write frame_000000.png, ... into this folder");
  sub.add_option("--samples", o->samples,
                 "Multisampling: 1 (off), 2, 4 or 8 (smoother edges, about 3x the GL time)")
      ->capture_default_str();
  sub.add_flag("-q,--quiet", o->quiet, "No progress bar and no summary line");
  sub.add_option("--cache-dir", o->cache_dir, kCacheDirHelp);
  sub.add_flag("--no-fold-guard", o->no_fold_guard,
               "Leave the skin as the DFFD alone deforms it: no fold guard (to compare, or for a face where it misbehaves)");
  return [o, out, fps]() -> int {
    o->out_given = out->count() > 0;
    o->fps_given = fps->count() > 0;
    return run(*o);
  };
}

}  // namespace

M4FACE_COMMAND(render, 70, "Render a FAP stream on a face to MP4 (H.264 + AAC) or PNG frames",
               add_render)

}  // namespace m4face::cli
