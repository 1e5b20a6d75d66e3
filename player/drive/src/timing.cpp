#include "m4face/drive/timing.h"

#include <cmath>

namespace m4face::drive {

FrameClock::FrameClock(double fps) : fps_(fps) {
  if (!(std::isfinite(fps) && fps > 0)) {
    fps_ = 25;
    bad_fps_ = true;
  }
}

double FrameClock::time_of(const codec::FapFrame& frame) {
  if (!started_) {
    started_ = true;
    first_number_ = frame.frame_number;
    first_time_ = frame.time_s;
    last_ = 0;
    return 0;
  }
  double from_stream = frame.time_s - first_time_;
  double from_number = static_cast<double>(frame.frame_number - first_number_) / fps_;
  double t = (std::isfinite(from_stream) && from_stream > last_) ? from_stream : from_number;
  if (!(t >= last_)) {
    ++backward_;
    t = last_;
  }
  last_ = t;
  return t;
}

FapSampler::FapSampler(codec::FapStream& stream, const SamplerSettings& settings)
    : stream_(stream),
      settings_(settings),
      resolver_(settings.resolve),
      clock_(stream.info().fps) {}

Result<bool> FapSampler::read_next() {
  Result<bool> got = stream_.next(frame_);
  if (!got) return got.error();
  if (!*got) {
    eof_ = true;
    end_ = (have_next_ ? next_t_ : 0) + 1 / clock_.fps();
    return false;
  }
  ++frames_read_;
  prev_ = next_;
  prev_t_ = next_t_;
  have_prev_ = have_next_;
  resolver_.resolve(frame_, next_);
  next_t_ = clock_.time_of(frame_);
  have_next_ = true;
  return true;
}

Result<bool> FapSampler::sample(double t_s, FapValues& out) {
  if (t_s < last_query_) return make_error(ErrorKind::kUsage, "sample times must not decrease");
  last_query_ = t_s;
  // Keep next_ as the first frame after t_s (or the last frame at the end).
  while (!eof_ && (!have_next_ || next_t_ <= t_s)) {
    Result<bool> got = read_next();
    if (!got) return got.error();
  }
  if (!have_next_) {  // an empty stream
    out = FapValues{};
    return false;
  }
  if (eof_) {  // at or after the last frame (the loop only stops at the end then)
    out = next_;
    // A nanosecond of slack so that k / fps sampling lands inside the stream's last frame
    // whatever the rounding of the end time.
    return t_s < end_ - 1e-9;
  }
  // Here next_t_ > t_s, and prev_t_ <= t_s when there is a previous frame.
  if (!have_prev_) {
    out = next_;  // before the first frame
  } else if (!settings_.interpolate) {
    out = prev_;
  } else {
    lerp(prev_, next_, (t_s - prev_t_) / (next_t_ - prev_t_), out);
  }
  return true;
}

}  // namespace m4face::drive
