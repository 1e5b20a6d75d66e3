#include "m4face/interop/capture_stream.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "m4face/base/read_file.h"

namespace m4face::interop {
namespace {

std::string extension(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot);
  for (char& c : e) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return e;
}

class CaptureStream final : public codec::FapStream {
 public:
  CaptureStream(ArkitCapture capture, const ArkitMapping& mapping, const std::string& name)
      : capture_(std::move(capture)), mapping_(mapping) {
    info_.format = "arkit";
    info_.name = name;
    info_.fps = capture_.fps;
    info_.declared_frames = static_cast<int64_t>(capture_.frames.size());
  }
  void add_warnings(std::vector<std::string> w) {
    warnings_.insert(warnings_.end(), w.begin(), w.end());
  }
  const codec::StreamInfo& info() const override { return info_; }
  const std::vector<std::string>& warnings() const override { return warnings_; }
  Result<bool> next(codec::FapFrame& frame) override {
    while (next_ < capture_.frames.size()) {
      const ArkitFrame& f = capture_.frames[next_++];
      const auto number = static_cast<int64_t>(std::llround(f.time_s * capture_.fps));
      if (number <= last_number_) {
        if (!warned_dup_) {
          warned_dup_ = true;
          warnings_.push_back(info_.name + ": rows closer than one frame at " +
                              std::to_string(capture_.fps) + " fps are dropped");
        }
        continue;
      }
      last_number_ = number;
      frame.frame_number = number;
      frame.time_s = static_cast<double>(number) / capture_.fps;
      mapping_.to_fap(f, capture_.has_eye_rotations, frame);
      return true;
    }
    return false;
  }

 private:
  ArkitCapture capture_;
  ArkitMapping mapping_;
  codec::StreamInfo info_;
  std::vector<std::string> warnings_;
  size_t next_ = 0;
  int64_t last_number_ = -1;
  bool warned_dup_ = false;
};

}  // namespace

Result<ArkitCapture> read_capture(const std::string& path, const CaptureReadSettings& settings) {
  // At most max_bytes, checked before reading a regular file; stdin and a FIFO stop there.
  auto read = read_whole_file(path, static_cast<uint64_t>(std::max<int64_t>(settings.max_bytes, 0)),
                              "capture");
  if (!read.ok()) return read.error();
  const std::string& text = read.value();
  CaptureFormat f = sniff_capture(std::string_view(text).substr(0, 4096));
  if (f == CaptureFormat::kNone)
    f = extension(path) == ".json" ? CaptureFormat::kJson : CaptureFormat::kCsv;
  return f == CaptureFormat::kJson ? parse_arkit_json(text, path, settings)
                                   : parse_arkit_csv(text, path, settings);
}

bool is_capture_file(const std::string& path) {
  if (path == "-") return false;
  const std::string e = extension(path);
  if (e == ".csv" || e == ".json") return true;
  // Only a regular file is sniffed: reading a FIFO or a device here would take bytes the
  // FAP reader never sees (it reads such inputs once, through its own sniffing source).
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  char buf[4096];
  in.read(buf, sizeof buf);
  return sniff_capture(std::string_view(buf, static_cast<size_t>(in.gcount()))) !=
         CaptureFormat::kNone;
}

std::unique_ptr<codec::FapStream> capture_stream(ArkitCapture capture, const ArkitMapping& mapping,
                                                 const std::string& name,
                                                 std::vector<std::string> warnings) {
  auto s = std::make_unique<CaptureStream>(std::move(capture), mapping, name);
  s->add_warnings(std::move(warnings));
  return s;
}

Result<std::unique_ptr<codec::FapStream>> open_any_stream(const std::string& path,
                                                          const codec::ReadSettings& settings) {
  if (!is_capture_file(path)) return codec::open_fap_stream(path, settings);
  CaptureReadSettings cs;
  cs.max_frames = std::min<int64_t>(settings.max_frames, cs.max_frames);
  std::vector<std::string> warnings;
  cs.warn = [&warnings](const std::string& w) { warnings.push_back(w); };
  auto cap = read_capture(path, cs);
  if (!cap.ok()) return cap.error();
  if (settings.strict && !warnings.empty()) {
    Location w;
    w.file = path;
    return make_error(ErrorKind::kInvalid, "strict: " + warnings.front(), w);
  }
  std::unique_ptr<codec::FapStream> s =
      capture_stream(std::move(*cap), ArkitMapping::standard(), path, std::move(warnings));
  return s;
}

}  // namespace m4face::interop
