// Time of stream frames, and sampling a stream at any output frame rate.
#pragma once

#include <cstdint>
#include <memory>

#include "m4face/codec/fap_frame.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/fap_values.h"
#include "m4face/drive/resolver.h"
#include "m4face/fapu/result.h"

namespace m4face::drive {

// Presentation times of a stream's frames, in seconds from the first frame (which is at
// t = 0 whatever its number: .fap files numbered from 1 start at 0 too).
// - The readers put a time in FapFrame::time_s that already accounts for the frame rate,
//   sparse frame numbers, FBA skipped frames and time codes; the clock uses it when it
//   advances.
// - When it does not (a producer that leaves time_s at 0 while frame numbers advance),
//   the time is (frame_number - first frame_number) / fps.
// - Times never go backwards: a frame earlier than its predecessor is given the
//   predecessor's time and counted in `backward_frames()`.
// A non-positive or non-finite fps is taken as 25 (and counted in `bad_fps()`).
class FrameClock {
 public:
  explicit FrameClock(double fps);
  double fps() const { return fps_; }
  bool bad_fps() const { return bad_fps_; }
  // The frame's time; call once per frame, in stream order.
  double time_of(const codec::FapFrame& frame);
  int64_t backward_frames() const { return backward_; }
  void reset() { started_ = false; }

 private:
  double fps_;
  bool bad_fps_ = false;
  bool started_ = false;
  int64_t first_number_ = 0;
  double first_time_ = 0;
  double last_ = 0;
  int64_t backward_ = 0;
};

struct SamplerSettings {
  ResolveSettings resolve;
  bool interpolate = true;  // linear interpolation between frames; false: the last frame at
                            // or before the time (sample and hold)
};

// Reads a FapStream lazily and returns resolved FAP values at any time: linear
// interpolation between the two stream frames around the time (resolved values, so held
// and high-level FAPs interpolate too). Before the first frame: the first frame; after
// the last: the last, until the stream's end time (last frame time + 1 / fps).
// Constant memory (two frames), no allocation per sample. Times must not decrease.
class FapSampler {
 public:
  // `stream` is not owned and must outlive the sampler.
  FapSampler(codec::FapStream& stream, const SamplerSettings& settings = {});

  // Values at `t_s` into `out`. Returns true while t_s is before the stream's end, false
  // once it is at or past it (`out` then holds the last frame), or the stream's Error.
  // A t_s smaller than the previous call's is a kUsage error.
  Result<bool> sample(double t_s, FapValues& out);
  // The end time, known once the stream has been read to its end (else -1).
  double end_time() const { return eof_ ? end_ : -1; }
  // Frames read from the stream so far.
  int64_t frames_read() const { return frames_read_; }
  const FrameClock& clock() const { return clock_; }

 private:
  Result<bool> read_next();

  codec::FapStream& stream_;
  SamplerSettings settings_;
  FapResolver resolver_;
  FrameClock clock_;
  codec::FapFrame frame_{};
  FapValues prev_{}, next_{};
  double prev_t_ = 0, next_t_ = 0;
  bool have_prev_ = false, have_next_ = false, eof_ = false;
  double end_ = 0;
  double last_query_ = -1e300;
  int64_t frames_read_ = 0;
};

}  // namespace m4face::drive
