// Fuzz target: probe_audio and AudioReader on arbitrary bytes (written to a temporary
// file, since the reader's input is a path). Reads at most 200k sample frames.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "m4face/video/audio_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = [] {
    const char* tmp = std::getenv("TMPDIR");
    return std::string(tmp ? tmp : "/tmp") + "/m4face_fuzz_audio_" + std::to_string(getpid());
  }();
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  } else {
    return 0;
  }
  m4face::Result<m4face::video::AudioInfo> info = m4face::video::probe_audio(path);
  if (info.ok()) {
    m4face::video::AudioReaderSettings rs;
    rs.sample_rate = 48000;
    rs.channels = 2;
    auto reader = m4face::video::AudioReader::open(path, rs);
    if (reader.ok()) {
      std::vector<float> buf(2 * 4096);
      for (int total = 0; total < 200000;) {
        m4face::Result<int> got = (*reader)->read(buf.data(), 4096);
        if (!got.ok() || *got == 0) break;
        total += *got;
      }
    }
  }
  std::remove(path.c_str());
  return 0;
}
