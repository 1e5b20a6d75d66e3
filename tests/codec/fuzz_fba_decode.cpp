// Fuzz target: the FBA decoder on arbitrary bytes, strict and lenient, with low limits,
// and once more with a flush() in the middle. It must return frames or a clean error,
// and every frame it returns must be valid (FAP 1/2 sub-fields inside their ranges).
#include <cstdint>
#include <cstdlib>
#include <span>

#include "m4face/codec/fba.h"

using namespace m4face;
using namespace m4face::codec;

namespace {
void check(const FapFrame& f) {
  if (f.has(1) && (f.viseme.select1 < 0 || f.viseme.select1 > 14 || f.viseme.select2 < 0 ||
                   f.viseme.select2 > 14 || f.viseme.blend < 0 || f.viseme.blend > 63))
    std::abort();
  if (f.has(2) &&
      (f.expression.select1 < 0 || f.expression.select1 > 6 || f.expression.select2 < 0 ||
       f.expression.select2 > 6 || f.expression.intensity1 < 0 || f.expression.intensity1 > 63 ||
       f.expression.intensity2 < 0 || f.expression.intensity2 > 63))
    std::abort();
}

void run(std::span<const uint8_t> bytes, bool strict, int flush_at) {
  FbaDecoderSettings s;
  s.strict = strict;
  s.max_frames = 3000;
  s.max_skip_frames = 1000;
  std::unique_ptr<InputSource> src = memory_input(bytes);
  auto dec = FbaDecoder::create(*src, s);
  if (!dec.ok()) return;
  FapFrame f;
  for (int i = 0; i < 4000; ++i) {
    if (i == flush_at) (*dec)->flush();
    Result<bool> more = (*dec)->decode(f);
    if (!more.ok() || !more.value()) return;
    check(f);
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> bytes(data, size);
  run(bytes, false, -1);
  run(bytes, true, -1);
  run(bytes, false, 2);
  return 0;
}
