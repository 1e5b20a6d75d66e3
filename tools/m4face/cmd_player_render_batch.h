// `m4face render A.fap B.fap ... --out-dir DIR [--audio-dir D]`: many streams in one
// process, the face, the coefficients and the GL context loaded once.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cmd_player_render.h"

namespace m4face::cli {

struct BatchOptions {
  std::vector<std::string> streams;  // render's positional arguments
  std::string out_dir;               // --out-dir
  std::string audio_dir;             // --audio-dir
  // More than one stream, or --out-dir: the batch form.
  bool active() const { return streams.size() > 1 || !out_dir.empty() || !audio_dir.empty(); }
};

// Adds --out-dir and --audio-dir to `sub`; `b` must outlive it.
void add_batch_options(CLI::App& sub, BatchOptions& b);

// The audio paired with `stream` in `audio_dir`: <dir>/<stream's base name>.wav, .flac,
// .mp3, .m4a, .aac, .ogg or .opus, the first that exists; empty when none does.
std::string find_paired_audio(const std::string& audio_dir, const std::string& stream);

// Renders b.streams to b.out_dir/<base name>.mp4 with the render options `o` (its stream,
// -o, --audio, --png-dir and muscles must be unset: usage error otherwise). Returns 0 when
// every stream was rendered, 1 when any failed (each reported as it fails), 2 for usage.
int run_render_batch(const RenderOptions& o, const BatchOptions& b, const char* cmd);

}  // namespace m4face::cli
