// Private to codec/: buffered bytes from a file, stdin or memory, read line by line or
// peeked at, in constant memory (one buffer, bounded by the caller's line-length limit).
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "m4face/fapu/result.h"

namespace m4face::codec {

// A Location naming only a file.
inline Location file_location(std::string file) {
  Location l;
  l.file = std::move(file);
  return l;
}

class ByteSource {
 public:
  // Opens `path` for reading; "-" is stdin (not closed on destruction). Errors: kIo.
  static Result<ByteSource> open_file(const std::string& path);
  // Reads `bytes`, which must outlive the source; `name` is used in error locations.
  static ByteSource from_memory(std::string_view bytes, std::string name);

  ByteSource(ByteSource&&) noexcept = default;
  ByteSource& operator=(ByteSource&&) noexcept = default;

  const std::string& name() const { return name_; }
  // Size of the input in bytes when it is a regular file (stdin too, when redirected
  // from one) or memory, -1 otherwise (pipes, terminals).
  int64_t byte_size() const { return byte_size_; }

  // Up to `n` bytes from the current position without consuming them (fewer at the end).
  Result<std::string_view> peek(size_t n);

  struct Line {
    std::string_view text;  // without the '\n' (a '\r' before it is kept)
    bool newline = false;   // false only for a last line with no final '\n'
  };
  // The next line, or nullopt at the end of the input. `text` stays valid until the next
  // call. A line longer than max_length bytes is kLimitExceeded; read errors are kIo.
  Result<std::optional<Line>> next_line(int64_t max_length);

 private:
  struct FileCloser {
    void operator()(std::FILE* f) const;
  };
  ByteSource() = default;
  // Reads more bytes after the buffered ones; false at the end of the file.
  Result<bool> fill();

  std::string name_;
  int64_t byte_size_ = -1;
  std::unique_ptr<std::FILE, FileCloser> file_;  // null for stdin and memory
  std::FILE* stream_ = nullptr;                  // file_.get(), stdin, or null for memory
  std::vector<char> buf_;
  std::string_view mem_;  // memory input (stream_ == nullptr)
  size_t pos_ = 0;        // next unread byte in buf_ or mem_
  size_t end_ = 0;        // end of valid bytes in buf_
  bool eof_ = false;
};

}  // namespace m4face::codec
