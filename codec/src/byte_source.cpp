#include "byte_source.h"

#include <sys/stat.h>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace m4face::codec {
namespace {
constexpr size_t kChunk = 64 * 1024;
}

void ByteSource::FileCloser::operator()(std::FILE* f) const {
  std::fclose(f);
}

Result<ByteSource> ByteSource::open_file(const std::string& path) {
  ByteSource s;
  s.name_ = path;
  if (path == "-") {
    s.stream_ = stdin;
    struct stat st {};
    if (fstat(fileno(stdin), &st) == 0 && S_ISREG(st.st_mode)) s.byte_size_ = st.st_size;
  } else {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
      return make_error(ErrorKind::kIo, "is a directory, expected a FAP stream file",
                        file_location(path));
    s.file_.reset(std::fopen(path.c_str(), "rb"));
    if (!s.file_)
      return make_error(ErrorKind::kIo, std::string("cannot open: ") + std::strerror(errno),
                        file_location(path));
    s.stream_ = s.file_.get();
    if (std::filesystem::is_regular_file(path, ec)) {
      auto size = std::filesystem::file_size(path, ec);
      if (!ec) s.byte_size_ = static_cast<int64_t>(size);
    }
  }
  s.buf_.resize(kChunk);
  return s;
}

ByteSource ByteSource::from_memory(std::string_view bytes, std::string name) {
  ByteSource s;
  s.name_ = std::move(name);
  s.mem_ = bytes;
  s.end_ = bytes.size();
  s.byte_size_ = static_cast<int64_t>(bytes.size());
  s.eof_ = true;
  return s;
}

Result<bool> ByteSource::fill() {
  if (eof_) return false;
  if (pos_ > 0) {  // keep the unread tail at the front of the buffer
    std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
    end_ -= pos_;
    pos_ = 0;
  }
  if (end_ == buf_.size()) buf_.resize(buf_.size() * 2);
  size_t n = std::fread(buf_.data() + end_, 1, buf_.size() - end_, stream_);
  end_ += n;
  if (n == 0) {
    if (std::ferror(stream_))
      return make_error(ErrorKind::kIo, std::string("read error: ") + std::strerror(errno),
                        file_location(name_));
    eof_ = true;
    return false;
  }
  return true;
}

Result<std::string_view> ByteSource::peek(size_t n) {
  if (!stream_) return mem_.substr(pos_, n);
  while (end_ - pos_ < n) {
    auto more = fill();
    if (!more.ok()) return more.error();
    if (!*more) break;
  }
  size_t avail = end_ - pos_;
  return std::string_view(buf_.data() + pos_, avail < n ? avail : n);
}

Result<std::optional<ByteSource::Line>> ByteSource::next_line(int64_t max_length) {
  const size_t limit = max_length < 0 ? 0 : static_cast<size_t>(max_length);
  auto too_long = [&] {
    return make_error(ErrorKind::kLimitExceeded,
                      "line longer than " + std::to_string(limit) + " bytes (max_line_length)",
                      file_location(name_));
  };
  if (!stream_) {
    if (pos_ >= mem_.size()) return std::optional<Line>{};
    const char* begin = mem_.data() + pos_;
    size_t avail = mem_.size() - pos_;
    const void* nl = std::memchr(begin, '\n', avail < limit + 1 ? avail : limit + 1);
    if (!nl) {
      if (avail > limit) return too_long();
      pos_ = mem_.size();
      return std::optional<Line>(Line{std::string_view(begin, avail), false});
    }
    size_t len = static_cast<size_t>(static_cast<const char*>(nl) - begin);
    pos_ += len + 1;
    return std::optional<Line>(Line{std::string_view(begin, len), true});
  }
  size_t scanned = 0;  // bytes after pos_ already known to hold no '\n'
  for (;;) {
    size_t avail = end_ - pos_;
    if (avail > scanned) {
      const char* from = buf_.data() + pos_ + scanned;
      const void* nl = std::memchr(from, '\n', avail - scanned);
      if (nl) {
        size_t len = static_cast<size_t>(static_cast<const char*>(nl) - (buf_.data() + pos_));
        if (len > limit) return too_long();
        std::string_view text(buf_.data() + pos_, len);
        pos_ += len + 1;
        return std::optional<Line>(Line{text, true});
      }
      scanned = avail;
    }
    if (scanned > limit) return too_long();
    auto more = fill();
    if (!more.ok()) return more.error();
    if (!*more) {
      if (end_ == pos_) return std::optional<Line>{};
      std::string_view text(buf_.data() + pos_, end_ - pos_);
      pos_ = end_;
      return std::optional<Line>(Line{text, false});
    }
  }
}

}  // namespace m4face::codec
