// A one-line terminal progress bar for long renders: frames done, frames per second and
// time left, redrawn in place with '\r'. Quiet unless the stream is a terminal (or the
// caller forces it on or off). Process state (a terminal), so it lives in the command,
// not in a library: the libraries report progress through callbacks
// (video::PipelineSettings::progress).
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

namespace m4face::cli {

enum class ProgressMode : uint8_t {
  kAuto,    // draw only when the output stream is a terminal
  kAlways,  // draw even into a file or pipe (tests)
  kNever,   // --quiet
};

class ProgressBar {
 public:
  // `total` frames (0 or less: unknown, no bar or time left), `label` printed first,
  // `out` not owned (stderr by default).
  explicit ProgressBar(int64_t total, std::string label = "render",
                       ProgressMode mode = ProgressMode::kAuto, std::FILE* out = stderr);
  ~ProgressBar();  // ends the line if something was drawn and finish() was not called

  bool enabled() const { return enabled_; }
  // Reports `done` frames. Thread-safe; redraws at most every 100 ms and at the end.
  void update(int64_t done);
  // Draws the final state and ends the line. Idempotent.
  void finish();

  // The line drawn for these figures (no '\r', no newline), `bar_width` cells for the bar.
  // Pure: used by update() and tested on its own.
  static std::string format_line(const std::string& label, int64_t done, int64_t total,
                                 double elapsed_seconds, int bar_width = 30);

  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

 private:
  void draw(int64_t done);

  int64_t total_;
  std::string label_;
  std::FILE* out_;
  bool enabled_;
  bool drawn_ = false;
  bool finished_ = false;
  int64_t last_done_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
};

}  // namespace m4face::cli
