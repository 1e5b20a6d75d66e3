// Byte sources, the whole-buffer conveniences and the FapStream over FBA files.
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "fba_stream.h"
#include "fba_syntax.h"
#include "m4face/codec/fba.h"

namespace m4face::codec {
namespace {

class MemoryInput final : public InputSource {
 public:
  explicit MemoryInput(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  Result<size_t> read(std::span<uint8_t> out) override {
    const size_t n = std::min(out.size(), bytes_.size() - pos_);
    std::copy_n(bytes_.begin() + static_cast<std::ptrdiff_t>(pos_), n, out.begin());
    pos_ += n;
    return n;
  }

 private:
  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
};

class FileInput final : public InputSource {
 public:
  FileInput(std::FILE* f, bool owned, std::string name)
      : f_(f), owned_(owned), name_(std::move(name)) {}
  ~FileInput() override {
    if (owned_) std::fclose(f_);
  }
  FileInput(const FileInput&) = delete;
  FileInput& operator=(const FileInput&) = delete;
  Result<size_t> read(std::span<uint8_t> out) override {
    const size_t n = std::fread(out.data(), 1, out.size(), f_);
    if (n == 0 && std::ferror(f_))
      return make_error(ErrorKind::kIo, "read error", Location{name_, -1, -1, -1, {}});
    return n;
  }

 private:
  std::FILE* f_;
  bool owned_;
  std::string name_;
};

// Bytes of a sniffed ByteSource, through its line reader (its only consuming read).
class LineSourceInput final : public InputSource {
 public:
  explicit LineSourceInput(ByteSource source) : source_(std::move(source)) {}
  Result<size_t> read(std::span<uint8_t> out) override {
    size_t n = 0;
    while (n < out.size()) {
      if (!rest_.empty()) {
        const size_t k = std::min(rest_.size(), out.size() - n);
        std::copy_n(rest_.begin(), k, out.begin() + static_cast<std::ptrdiff_t>(n));
        rest_.remove_prefix(k);
        n += k;
      } else if (newline_) {
        out[n++] = '\n';
        newline_ = false;
      } else if (end_ || n > 0) {
        break;  // rest_ must not outlive the next next_line() call: fetch on a fresh read
      } else {
        auto line = source_.next_line(kMaxRun);
        if (!line) return line.error();
        if (!*line) {
          end_ = true;
          break;
        }
        rest_ = (*line)->text;
        newline_ = (*line)->newline;
      }
    }
    return n;
  }

 private:
  static constexpr int64_t kMaxRun = 4 << 20;
  ByteSource source_;
  std::string_view rest_;
  bool newline_ = false;
  bool end_ = false;
};

class FbaStream final : public FapStream {
 public:
  FbaStream(std::unique_ptr<InputSource> source, int64_t byte_size)
      : source_(std::move(source)), byte_size_(byte_size) {}
  Status open(const FbaDecoderSettings& settings) {
    Result<std::unique_ptr<FbaDecoder>> d = FbaDecoder::create(*source_, settings);
    if (!d) return d.error();
    decoder_ = std::move(*d);
    info_ = decoder_->info();
    info_.byte_size = byte_size_;
    return {};
  }
  const StreamInfo& info() const override { return info_; }
  Result<bool> next(FapFrame& frame) override { return decoder_->decode(frame); }
  const std::vector<std::string>& warnings() const override { return decoder_->warnings(); }

 private:
  std::unique_ptr<InputSource> source_;
  std::unique_ptr<FbaDecoder> decoder_;
  StreamInfo info_;
  int64_t byte_size_;
};

}  // namespace

std::unique_ptr<InputSource> memory_input(std::span<const uint8_t> bytes) {
  return std::make_unique<MemoryInput>(bytes);
}

Result<std::unique_ptr<InputSource>> file_input(const std::string& path) {
  if (path == "-") return std::unique_ptr<InputSource>(new FileInput(stdin, false, path));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    return make_error(ErrorKind::kIo, "cannot open for reading", Location{path, -1, -1, -1, {}});
  }
  return std::unique_ptr<InputSource>(new FileInput(f, true, path));
}

std::array<FapMask, fapu::kNumFaps> fba_coded_mask(
    const std::array<FapMask, fapu::kNumFaps>& mask) {
  std::array<FapMask, fapu::kNumFaps> out = mask;
  for (int g = 0; g < fapu::kNumGroups; ++g) {
    bool interpolate = false;
    for (int fap = fba::kGroupFirst[g]; fap < fba::kGroupFirst[g + 1]; ++fap)
      interpolate = interpolate || mask[static_cast<size_t>(fap - 1)] == FapMask::kInterpolate;
    if (!interpolate) continue;
    for (int fap = fba::kGroupFirst[g]; fap < fba::kGroupFirst[g + 1]; ++fap)
      if (out[static_cast<size_t>(fap - 1)] == FapMask::kAbsent)
        out[static_cast<size_t>(fap - 1)] = FapMask::kInterpolate;
  }
  return out;
}

FapFrame fba_decoded_frame(const FapFrame& frame) {
  FapFrame out = frame;
  out.mask = fba_coded_mask(frame.mask);
  for (size_t i = 0; i < out.value.size(); ++i)
    if (out.mask[i] != FapMask::kPresent) out.value[i] = 0;
  if (!out.has(1)) out.viseme = {};
  if (!out.has(2)) out.expression = {};
  fba::fill_interpolated(out);
  return out;
}

int32_t fba_tolerance(int fap, int fap_quant) {
  return fapu::fap(fap).qp * fap_quant / 2;
}

Result<std::vector<uint8_t>> encode_fba(std::span<const FapFrame> frames,
                                        const FbaEncoderSettings& settings) {
  VectorSink sink;
  Result<std::unique_ptr<FbaEncoder>> enc = FbaEncoder::create(settings, sink);
  if (!enc) return enc.error();
  for (const FapFrame& f : frames)
    if (Status s = (*enc)->encode(f); !s) return s.error();
  if (Status s = (*enc)->finish(); !s) return s.error();
  return std::move(sink.out);
}

Result<std::vector<FapFrame>> decode_fba(std::span<const uint8_t> bytes,
                                         const FbaDecoderSettings& settings) {
  std::unique_ptr<InputSource> src = memory_input(bytes);
  Result<std::unique_ptr<FbaDecoder>> dec = FbaDecoder::create(*src, settings);
  if (!dec) return dec.error();
  std::vector<FapFrame> frames;
  FapFrame f;
  for (;;) {
    Result<bool> more = (*dec)->decode(f);
    if (!more) return more.error();
    if (!*more) break;
    frames.push_back(f);
  }
  return frames;
}

Result<std::unique_ptr<FapStream>> open_fba_stream(const std::string& path,
                                                   const ReadSettings& settings) {
  Result<std::unique_ptr<InputSource>> src = file_input(path);
  if (!src) return src.error();
  int64_t size = -1;
  std::error_code ec;
  if (path != "-" && std::filesystem::is_regular_file(path, ec)) {
    const auto n = std::filesystem::file_size(path, ec);
    if (!ec) size = static_cast<int64_t>(n);
  }
  auto stream = std::make_unique<FbaStream>(std::move(*src), size);
  FbaDecoderSettings ds;
  ds.strict = settings.strict;
  ds.max_frames = settings.max_frames;
  ds.fill_absent_pairs = settings.fill_absent_pairs;
  ds.observer = settings.observer;
  ds.warn = settings.warn;
  ds.file_name = path;
  if (Status s = stream->open(ds); !s) return s.error();
  return std::unique_ptr<FapStream>(std::move(stream));
}

Result<std::unique_ptr<FapStream>> open_fba_stream_from(ByteSource source,
                                                        const ReadSettings& settings) {
  std::string name = source.name();
  // A regular file is opened again for the decoder's own buffered reads; anything else
  // (stdin, a FIFO, a character device, /dev/fd/N) can be read only once, so the bytes
  // already read into the source are passed on.
  if (name != "-" && source.byte_size() >= 0) return open_fba_stream(name, settings);
  const int64_t size = source.byte_size();
  auto stream =
      std::make_unique<FbaStream>(std::make_unique<LineSourceInput>(std::move(source)), size);
  FbaDecoderSettings ds;
  ds.strict = settings.strict;
  ds.max_frames = settings.max_frames;
  ds.fill_absent_pairs = settings.fill_absent_pairs;
  ds.observer = settings.observer;
  ds.warn = settings.warn;
  ds.file_name = std::move(name);
  if (Status s = stream->open(ds); !s) return s.error();
  return std::unique_ptr<FapStream>(std::move(stream));
}

}  // namespace m4face::codec
