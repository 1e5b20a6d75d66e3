// Helpers shared by `m4face render` and `m4face play`: a FAP stream input that can be read
// more than once (stdin is copied to a temporary file first), the stream's duration from
// a cheap first pass, and the output frame count and rate that follow from it.
#pragma once

#include <cstdint>
#include <string>

#include "m4face/fapu/result.h"

namespace m4face::cli {

// A stream named on the command line, readable several times by path. For "-" the whole
// of stdin is copied into a temporary file (in $TMPDIR, else /tmp) that the destructor
// removes, and so is anything else that can be read only once (a FIFO, a device,
// /dev/fd/N); a regular file is used in place. Movable, not copyable.
class StreamInput {
 public:
  // The most bytes copied from stdin, a FIFO or a device (a 25 fps .fap of an hour is
  // about 30 MB).
  static constexpr int64_t kMaxCopyBytes = int64_t{1} << 30;
  // kIo when the input cannot be read or the temporary file cannot be written,
  // kLimitExceeded past max_bytes, the interruption's error on SIGINT etc. A file that
  // does not exist is left for open_fap_stream to report.
  static Result<StreamInput> open(const std::string& name, int64_t max_bytes = kMaxCopyBytes);
  StreamInput(StreamInput&& other) noexcept;
  StreamInput& operator=(StreamInput&& other) noexcept;
  StreamInput(const StreamInput&) = delete;
  StreamInput& operator=(const StreamInput&) = delete;
  ~StreamInput();

  const std::string& path() const { return path_; }  // what to pass to open_fap_stream
  // Replaces the temporary file's name in an error by "-", so messages name stdin.
  Error rename(Error error) const;

 private:
  StreamInput(std::string name, std::string path, bool temporary)
      : name_(std::move(name)), path_(std::move(path)), temporary_(temporary) {}
  std::string name_;
  std::string path_;
  bool temporary_ = false;
};

// A side file named by an option (--background, --mapping, a capture), checked before it
// is read whole: a regular file (kIo "not a regular file" for a FIFO or /dev/zero, which
// would be read until memory ran out; "no such file") of at most max_bytes
// (kLimitExceeded, naming `what` and the limit). The errors carry the path.
Status check_side_file(const std::string& path, uint64_t max_bytes, const std::string& what);

// Where the deformer's coefficient cache goes (deform::DeformSettings::cache_dir):
// `option` (--cache-dir) when given, else $M4FACE_CACHE_DIR, else $XDG_CACHE_HOME/m4face
// (when absolute, as the XDG spec says), else $HOME/.cache/m4face; empty (no cache) when
// none is known. Never the face file's folder, which may be read-only or shared.
std::string coefficient_cache_dir(const std::string& option);

// What is wrong with FOLDER as the coefficient cache's folder, "" when nothing is: a path
// that exists and is not a folder (a regular file, a FIFO, a device) cannot hold the
// cache. --cache-dir's check (a usage error, exit 2); for M4FACE_CACHE_DIR and the
// default folders coefficient_cache_dir warns and runs without the cache.
std::string cache_dir_problem(const std::string& folder);
inline constexpr const char* kCacheDirHelp =
    "Folder for the cached deformation coefficients; default: $M4FACE_CACHE_DIR, else "
    "$XDG_CACHE_HOME/m4face, else ~/.cache/m4face";

// The highest output frame rate of render and export --all --fps (the MP4 writer's limit).
inline constexpr double kMaxOutputFps = 240;

struct StreamLength {
  int64_t frames = 0;      // stream frames read
  double stream_fps = 25;  // the header's rate (25 when it is not positive and finite)
  // Seconds: the last frame's time + 1 / stream_fps (drive::FrameClock's times, the end
  // time drive::FapSampler uses).
  double duration_s = 0;
};

// Reads the whole stream once (lenient, as render and play read it). The stream's error
// when it does not read; kInvalid when it holds no frame.
Result<StreamLength> measure_stream(const std::string& path);

// Output frames k = 0, 1, ... with k / fps < duration_s (at least 1).
int64_t output_frame_count(double duration_s, double fps);

// `fps` as a fraction for the MP4 time base: integers exactly, NTSC rates (29.97, 23.976,
// 59.94) as N*1000/1001, anything else to the nearest 1/1000.
struct FrameRate {
  int num = 25;
  int den = 1;
};
FrameRate frame_rate_fraction(double fps);

}  // namespace m4face::cli
