#include "m4face/speech/audio_io.h"

#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "m4face/video/audio_reader.h"

namespace m4face::speech {

Result<std::vector<int16_t>> read_audio_mono(const std::string& path, int rate,
                                             const std::function<void(double)>& progress,
                                             double max_seconds) {
  video::AudioReaderSettings s;
  s.sample_rate = rate;
  s.channels = 1;
  s.format = video::SampleFormat::kS16Interleaved;
  auto reader = video::AudioReader::open(path, s);
  if (!reader.ok()) return reader.error();
  std::vector<int16_t> out;
  std::vector<int16_t> block(static_cast<size_t>(rate / 4));
  const auto limit = static_cast<size_t>(max_seconds * rate);
  for (;;) {
    auto n = (*reader)->read(block.data(), static_cast<int>(block.size()));
    if (!n.ok()) return n.error();
    if (*n == 0) break;
    out.insert(out.end(), block.begin(), block.begin() + *n);
    if (out.size() > limit)
      return make_error(ErrorKind::kLimitExceeded,
                        "the audio is longer than " + std::to_string(max_seconds) + " s",
                        Location{path, -1, -1, -1, ""});
    if (progress) progress(static_cast<double>(out.size()) / rate);
  }
  return out;
}

namespace {

void put_u32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s += static_cast<char>((v >> (8 * i)) & 0xff);
}
void put_u16(std::string& s, uint16_t v) {
  s += static_cast<char>(v & 0xff);
  s += static_cast<char>(v >> 8);
}

}  // namespace

Status write_wav(const std::string& path, std::span<const int16_t> samples, int rate) {
  const auto data_bytes = static_cast<uint32_t>(samples.size() * 2);
  std::string header = "RIFF";
  put_u32(header, 36 + data_bytes);
  header += "WAVEfmt ";
  put_u32(header, 16);
  put_u16(header, 1);  // PCM
  put_u16(header, 1);  // mono
  put_u32(header, static_cast<uint32_t>(rate));
  put_u32(header, static_cast<uint32_t>(rate) * 2);
  put_u16(header, 2);
  put_u16(header, 16);
  header += "data";
  put_u32(header, data_bytes);

  const std::filesystem::path dest(path);
  std::string tmp = (dest.parent_path().empty() ? std::string(".") : dest.parent_path().string()) +
                    "/." + dest.filename().string() + ".m4face-XXXXXX";
  const int fd = mkstemp(tmp.data());
  if (fd < 0)
    return make_error(ErrorKind::kIo,
                      std::string("cannot create the file: ") + std::strerror(errno),
                      Location{path, -1, -1, -1, ""});
  std::FILE* f = fdopen(fd, "wb");
  bool ok = f != nullptr;
  // WAV is little-endian, as is every machine this builds on (checked below).
  static_assert(std::endian::native == std::endian::little);
  ok = ok && std::fwrite(header.data(), 1, header.size(), f) == header.size();
  ok = ok && std::fwrite(samples.data(), 2, samples.size(), f) == samples.size();
  ok = (f ? std::fclose(f) == 0 : (close(fd), false)) && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return make_error(ErrorKind::kIo, "cannot write the file: " + why,
                      Location{path, -1, -1, -1, ""});
  }
  return {};
}

}  // namespace m4face::speech
