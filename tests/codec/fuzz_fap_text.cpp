// Fuzz target for the .fap text reader: any bytes, both modes, tight limits. Whatever
// the lenient reader accepts must survive the canonical writer: reading what it wrote
// gives the same frames (checked with __builtin_trap so that libFuzzer reports it).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/codec/fap_text.h"
#include "m4face/codec/interpolate.h"

namespace {

using namespace m4face::codec;

bool read_frames(std::string_view bytes, const ReadSettings& settings, StreamInfo& info,
                 std::vector<FapFrame>& frames) {
  auto s = open_fap_text_memory(bytes, "fuzz.fap", settings);
  if (!s.ok()) return false;
  info = (*s)->info();
  FapFrame f;
  for (;;) {
    auto got = (*s)->next(f);
    if (!got.ok()) return false;
    if (!*got) return true;
    frames.push_back(f);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  ReadSettings settings;
  settings.max_line_length = 4096;
  settings.max_frames = 200;
  for (bool strict : {true, false}) {
    settings.strict = strict;
    StreamInfo info;
    std::vector<FapFrame> frames;
    if (!read_frames(bytes, settings, info, frames) || strict) continue;
    std::string out = fap_text_header(info, static_cast<int64_t>(frames.size()));
    for (const FapFrame& f : frames)
      if (!append_fap_text_frame(f, out).ok()) __builtin_trap();
    settings.strict = true;
    settings.max_line_length = 1 << 20;
    StreamInfo back_info;
    std::vector<FapFrame> back;
    if (!read_frames(out, settings, back_info, back) || back != frames) __builtin_trap();
    for (FapFrame& f : frames) interpolate_faps(f, {true, true, true});
  }
  return 0;
}
