// Fuzz target: the ARKit JSON capture reader and the mapping override parser.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "m4face/interop/arkit.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  m4face::interop::CaptureReadSettings s;
  s.max_frames = 2000;
  s.warn = [](const std::string&) {};
  auto r = m4face::interop::parse_arkit_json(text, "fuzz.json", s);
  if (r.ok()) {
    double last = -1;
    for (const auto& f : r->frames) {
      if (!std::isfinite(f.time_s) || f.time_s < last) std::abort();
      last = f.time_s;
      for (float w : f.weights)
        if (!(w >= 0 && w <= 1)) std::abort();
    }
  } else if (r.error().where.file != "fuzz.json") {
    std::abort();
  }
  auto m = m4face::interop::ArkitMapping::parse_overrides(
      text, "fuzz.json", m4face::interop::ArkitMapping::standard());
  if (m.ok()) {
    m4face::interop::ArkitFrame f;
    f.weights.fill(1.0f);
    m4face::codec::FapFrame out;
    m->to_fap(f, false, out);
    m4face::interop::ArkitFrame back;
    m->to_arkit(out, back);
    for (float w : back.weights)
      if (!(w >= 0 && w <= 1)) std::abort();
  } else if (m.error().where.file != "fuzz.json") {
    std::abort();
  }
  return 0;
}
