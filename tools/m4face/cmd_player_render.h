// The rendering of `m4face render`, shared with the commands that make a FAP stream and
// render it the same way (`m4face say`, `m4face lipsync`).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "cmd_player_camera_options.h"
#include "cmd_player_muscle_options.h"
#include "m4face/base/result.h"
#include "m4face/video/frame_sink.h"
#include "m4face/video/mp4_writer.h"

namespace m4face::cli {

struct RenderOptions {
  std::string stream;  // FAP stream path ("-" for stdin)
  std::string out;     // MP4 output, or empty
  std::string audio;   // audio to mux, or empty
  std::string face;
  std::string size = "640x480";
  double fps = 0;  // 0: the stream's own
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
  bool no_complete = false;  // --no-complete: the face as its files are
  std::string cache_dir;     // --cache-dir: where the deformer's coefficients are kept
  bool out_given = false, fps_given = false;  // -o '' and --fps 0 are usage errors
  // Muscles (render --muscles / --expression): added to the stream's motion, or alone when
  // there is no stream. `say` and `lipsync` leave them inactive.
  MuscleOptions muscles;
  CameraOptions camera;  // --camera, --yaw, --pitch, --background
};

// The settings both the one-stream and the batch render check before any work: --fps
// (above 0, at most 240), --samples (1, 2, 4, 8), --size, --audio-tail. kUsage errors.
struct RenderSettingsChecked {
  video::FrameFormat size;
  video::AudioTail tail = video::AudioTail::kHoldLastFrame;
};
Result<RenderSettingsChecked> check_render_settings(const RenderOptions& o);

// Adds the options that say how to render (--face, --size, --fps, --crf, --preset,
// --png-dir, --samples, --quiet, --cache-dir, --no-fold-guard, --camera, --yaw, --pitch,
// --background) to `sub`; `o` must outlive it.
void add_render_options(CLI::App& sub, RenderOptions& o);

// The x264 thread count of `m4face render` (one and many streams): one per core, or
// M4FACE_X264_THREADS (1..64) when set.
int x264_thread_count();

// Renders o.stream on the face to o.out (MP4, with o.audio) and/or o.png_dir exactly as
// `m4face render` does; messages name `cmd` ("m4face <cmd>: ..."). Returns the exit code.
int run_render(const RenderOptions& o, const char* cmd);

}  // namespace m4face::cli
