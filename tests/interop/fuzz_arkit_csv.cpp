// Fuzz target: the ARKit CSV reader and the capture -> FAP conversion (untrusted files).
// Any input gives a capture or an Error naming the file, never a crash; a capture's
// weights are in 0..1, its times finite and non-decreasing.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "m4face/interop/arkit.h"
#include "m4face/interop/capture_stream.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  m4face::interop::CaptureReadSettings s;
  s.max_frames = 2000;
  s.warn = [](const std::string&) {};
  auto r = m4face::interop::parse_arkit_csv(text, "fuzz.csv", s);
  if (!r.ok()) {
    if (r.error().where.file != "fuzz.csv") std::abort();
    return 0;
  }
  double last = -1;
  for (const auto& f : r->frames) {
    if (!std::isfinite(f.time_s) || f.time_s < last) std::abort();
    last = f.time_s;
    for (float w : f.weights)
      if (!(w >= 0 && w <= 1)) std::abort();
  }
  if (!(r->fps > 0) || !std::isfinite(r->fps)) std::abort();
  auto stream =
      m4face::interop::capture_stream(*r, m4face::interop::ArkitMapping::standard(), "fuzz.csv");
  m4face::codec::FapFrame frame;
  int64_t previous = -1;
  for (;;) {
    auto more = stream->next(frame);
    if (!more.ok()) std::abort();
    if (!*more) break;
    if (frame.frame_number <= previous) std::abort();
    previous = frame.frame_number;
  }
  return 0;
}
