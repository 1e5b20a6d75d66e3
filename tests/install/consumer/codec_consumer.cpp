// codec_consumer FILE: prints the number of frames of a FAP stream of either format, using
// nothing but the codec (built with pkg-config's m4face-codec).
#include <cstdio>

#include "m4face/codec/stream.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  auto stream = m4face::codec::open_fap_stream(argv[1]);
  if (!stream.ok()) {
    std::fprintf(stderr, "codec_consumer: %s\n", stream.error().to_string().c_str());
    return 1;
  }
  m4face::codec::FapFrame frame;
  long frames = 0;
  for (;;) {
    auto more = stream.value()->next(frame);
    if (!more.ok()) {
      std::fprintf(stderr, "codec_consumer: %s\n", more.error().to_string().c_str());
      return 1;
    }
    if (!more.value()) break;
    ++frames;
  }
  std::printf("frames %ld\n", frames);
  return 0;
}
