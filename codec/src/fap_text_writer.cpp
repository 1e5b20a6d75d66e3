// The canonical version 2.1 .fap writer (spec §5.1): single spaces, LF, 68-entry masks,
// 4/6 sub-values for FAP 1/FAP 2.
#include <unistd.h>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "byte_source.h"
#include "m4face/codec/fap_text.h"

namespace m4face::codec {
namespace {

void append_int(std::string& out, int64_t v) {
  char buf[24];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

Error io_error(const std::string& path, const std::string& what) {
  return make_error(ErrorKind::kIo, what + ": " + std::strerror(errno), file_location(path));
}

// A temporary file name next to `target`, unique per process and writer.
std::string temp_name(const std::filesystem::path& folder, const std::string& stem,
                      const char* kind) {
  static std::atomic<int> counter{0};
  return (folder / ("." + stem + "." + kind + "-" + std::to_string(getpid()) + "-" +
                    std::to_string(++counter)))
      .string();
}

}  // namespace

std::string fap_text_header(const StreamInfo& info, int64_t frame_count) {
  std::string name = info.name.empty() ? "m4face" : info.name;
  for (char& c : name)
    if (static_cast<unsigned char>(c) <= ' ' || c == 0x7f) c = '_';
  if (name[0] == '#') name[0] = '_';
  std::string out = "2.1 " + name + " ";
  double fps = info.fps;
  if (fps == std::floor(fps) && std::fabs(fps) < 1e15) {
    append_int(out, static_cast<int64_t>(fps));
  } else {
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, fps);
    out.append(buf, r.ptr);
  }
  out += ' ';
  append_int(out, frame_count);
  out += '\n';
  return out;
}

Status append_fap_text_frame(const FapFrame& frame, std::string& out) {
  auto bad = [&](const std::string& what, int32_t v, int32_t max) -> Status {
    return make_error(ErrorKind::kInvalid, "frame " + std::to_string(frame.frame_number) + ": " +
                                               what + " = " + std::to_string(v) + ", expected 0.." +
                                               std::to_string(max));
  };
  if (frame.frame_number < 0)
    return make_error(ErrorKind::kInvalid,
                      "frame number " + std::to_string(frame.frame_number) + " is negative");
  const bool v = frame.mask[0] == FapMask::kPresent, e = frame.mask[1] == FapMask::kPresent;
  if (v) {
    const Viseme& x = frame.viseme;
    if (x.select1 < 0 || x.select1 > 14) return bad("viseme_select1", x.select1, 14);
    if (x.select2 < 0 || x.select2 > 14) return bad("viseme_select2", x.select2, 14);
    if (x.blend < 0 || x.blend > 63) return bad("viseme_blend", x.blend, 63);
  }
  if (e) {
    const Expression& x = frame.expression;
    if (x.select1 < 0 || x.select1 > 6) return bad("expression_select1", x.select1, 6);
    if (x.intensity1 < 0 || x.intensity1 > 63)
      return bad("expression_intensity1", x.intensity1, 63);
    if (x.select2 < 0 || x.select2 > 6) return bad("expression_select2", x.select2, 6);
    if (x.intensity2 < 0 || x.intensity2 > 63)
      return bad("expression_intensity2", x.intensity2, 63);
  }
  for (int i = 0; i < fapu::kNumFaps; ++i) {
    out += frame.mask[static_cast<size_t>(i)] == FapMask::kPresent ? '1' : '0';
    out += i + 1 < fapu::kNumFaps ? ' ' : '\n';
  }
  append_int(out, frame.frame_number);
  auto put = [&](int64_t x) {
    out += ' ';
    append_int(out, x);
  };
  if (v) {
    const Viseme& x = frame.viseme;
    put(x.select1), put(x.select2), put(x.blend), put(x.def);
  }
  if (e) {
    const Expression& x = frame.expression;
    put(x.select1), put(x.intensity1), put(x.select2), put(x.intensity2), put(x.init_face),
        put(x.def);
  }
  for (size_t i = 2; i < static_cast<size_t>(fapu::kNumFaps); ++i)
    if (frame.mask[i] == FapMask::kPresent) put(frame.value[i]);
  out += '\n';
  return {};
}

Result<std::unique_ptr<FapTextWriter>> FapTextWriter::open(const std::string& path,
                                                           StreamInfo info) {
  std::unique_ptr<FapTextWriter> w(new FapTextWriter());
  w->path_ = path;
  w->info_ = std::move(info);
  std::filesystem::path target(path);
  std::filesystem::path folder =
      path == "-" ? std::filesystem::temp_directory_path() : target.parent_path();
  std::string stem = path == "-" ? "m4face-stdout" : target.filename().string();
  w->body_path_ = temp_name(folder.empty() ? "." : folder, stem, "body");
  if (path != "-") {
    const std::filesystem::path out_folder = target.parent_path();
    w->tmp_path_ =
        temp_name(out_folder.empty() ? "." : out_folder, target.filename().string(), "tmp");
  }
  w->body_ = std::fopen(w->body_path_.c_str(), "wb");
  if (!w->body_) return io_error(w->body_path_, "cannot create a temporary file");
  return w;
}

FapTextWriter::~FapTextWriter() {
  discard();
}

void FapTextWriter::discard() {
  if (body_) std::fclose(body_);
  body_ = nullptr;
  if (!body_path_.empty()) std::remove(body_path_.c_str());
  body_path_.clear();
  done_ = true;
}

Status FapTextWriter::write(const FapFrame& frame) {
  if (done_) return make_error(ErrorKind::kUsage, "write() after commit()", file_location(path_));
  if (frame.frame_number <= last_frame_number_)
    return make_error(ErrorKind::kInvalid,
                      "frame number " + std::to_string(frame.frame_number) +
                          " does not increase (the previous frame is " +
                          std::to_string(last_frame_number_) + ")",
                      file_location(path_));
  line_.clear();
  if (Status s = append_fap_text_frame(frame, line_); !s.ok()) return s;
  if (std::fwrite(line_.data(), 1, line_.size(), body_) != line_.size())
    return io_error(body_path_, "cannot write");
  last_frame_number_ = frame.frame_number;
  ++frames_;
  return {};
}

Status FapTextWriter::commit() {
  if (done_) return make_error(ErrorKind::kUsage, "commit() called twice", file_location(path_));
  if (std::fclose(body_) != 0) {
    body_ = nullptr;
    Error e = io_error(body_path_, "cannot write");
    discard();
    return e;
  }
  body_ = nullptr;
  std::FILE* in = std::fopen(body_path_.c_str(), "rb");
  if (!in) {
    Error e = io_error(body_path_, "cannot reopen");
    discard();
    return e;
  }
  const bool to_stdout = path_ == "-";
  std::string final_path;
  std::FILE* out = stdout;
  if (!to_stdout) {
    final_path = tmp_path_;
    out = std::fopen(final_path.c_str(), "wb");
    if (!out) {
      std::fclose(in);
      Error e = io_error(final_path, "cannot create a temporary file");
      discard();
      return e;
    }
  }
  const std::string header = fap_text_header(info_, frames_);
  bool ok = std::fwrite(header.data(), 1, header.size(), out) == header.size();
  char buf[64 * 1024];
  for (size_t n; ok && (n = std::fread(buf, 1, sizeof buf, in)) > 0;)
    ok = std::fwrite(buf, 1, n, out) == n;
  ok = ok && !std::ferror(in);
  std::fclose(in);
  ok = (to_stdout ? std::fflush(out) == 0 : std::fclose(out) == 0) && ok;
  Status result;
  if (!ok) {
    result = io_error(to_stdout ? std::string("-") : final_path, "cannot write");
    if (!to_stdout) std::remove(final_path.c_str());
  } else if (!to_stdout) {
    std::error_code ec;
    std::filesystem::rename(final_path, path_, ec);
    if (ec) {
      result = make_error(ErrorKind::kIo, "cannot rename " + final_path + ": " + ec.message(),
                          file_location(path_));
      std::remove(final_path.c_str());
    }
  }
  discard();
  return result;
}

}  // namespace m4face::codec
