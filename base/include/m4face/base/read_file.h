// Reading a whole input into memory with a size limit, for the readers of what users give
// (captures, mappings, PNG images). The limit is checked before reading wherever the size
// is known: a regular file larger than the limit is refused without a byte read. A pipe,
// FIFO or standard input ("-") has no size to ask: it is read once, in chunks, and refused
// as soon as it passes the limit (never read to its end: `yes | m4face ...` stops). Other
// kinds of file (a directory, /dev/zero and other devices) are refused before reading.
// Header-only, standard library only (m4face::base).
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <string_view>

#include "m4face/base/result.h"

namespace m4face {

namespace read_file_detail {

inline Error file_error(ErrorKind kind, const std::string& path, std::string message) {
  Location where;
  where.file = path;
  return make_error(kind, std::move(message), std::move(where));
}

inline std::string over_limit(std::string_view what, uint64_t max_bytes) {
  std::string s = "more than the ";
  s += what;
  s += " limit of ";
  s += std::to_string(max_bytes);
  s += " bytes";
  return s;
}

// Appends `in` to `text` in chunks until its end, or until text passes max_bytes.
inline Status read_bounded(std::istream& in, std::string& text, uint64_t max_bytes,
                           const std::string& path, std::string_view what) {
  char chunk[65536];
  for (;;) {
    in.read(chunk, sizeof chunk);
    const auto got = in.gcount();
    if (got > 0) text.append(chunk, static_cast<size_t>(got));
    if (text.size() > max_bytes)
      return file_error(ErrorKind::kLimitExceeded, path, over_limit(what, max_bytes));
    if (!in) break;
  }
  if (in.bad()) return file_error(ErrorKind::kIo, path, "cannot read the " + std::string(what));
  return {};
}

// The type of `path` as stat(2) gives it (links followed), or kIo "no such file" / "cannot
// be read: ..." naming it: the one status lookup of regular_file_size and read_whole_file.
inline Result<std::filesystem::file_type> file_type(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found)
    return file_error(ErrorKind::kIo, path, "no such file");
  if (ec) return file_error(ErrorKind::kIo, path, "cannot be read: " + ec.message());
  return st.type();
}

}  // namespace read_file_detail

// The size of `path`, a regular file of at most max_bytes, asked before anything is read:
// the one size check of the readers that need a regular file (a library opens it by its
// name, or it is read more than once). Errors name the file: kIo "no such file", "not a
// regular file" (a FIFO, /dev/zero, a directory), "cannot be read: ..."; kLimitExceeded
// "N bytes, more than the <what> limit of M bytes".
inline Result<uint64_t> regular_file_size(const std::string& path, uint64_t max_bytes,
                                          std::string_view what) {
  using read_file_detail::file_error;
  namespace fs = std::filesystem;
  auto type = read_file_detail::file_type(path);
  if (!type.ok()) return type.error();
  if (*type != fs::file_type::regular)
    return file_error(ErrorKind::kIo, path, "not a regular file");
  std::error_code ec;
  const uint64_t size = fs::file_size(path, ec);
  if (ec) return file_error(ErrorKind::kIo, path, "cannot be read: " + ec.message());
  if (size > max_bytes)
    return file_error(
        ErrorKind::kLimitExceeded, path,
        std::to_string(size) + " bytes, " + read_file_detail::over_limit(what, max_bytes));
  return size;
}

// The bytes of `path`, a regular file of at most max_bytes (regular_file_size, then at
// most max_bytes read even if the file grows meanwhile): for side files that are never a
// stream (a texture, a face description).
inline Result<std::string> read_regular_file(const std::string& path, uint64_t max_bytes,
                                             std::string_view what) {
  auto size = regular_file_size(path, max_bytes, what);
  if (!size.ok()) return size.error();
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return read_file_detail::file_error(ErrorKind::kIo, path,
                                        "cannot open the " + std::string(what));
  std::string text;
  text.reserve(static_cast<size_t>(*size));
  if (Status s = read_file_detail::read_bounded(in, text, max_bytes, path, what); !s.ok())
    return s.error();
  return text;
}

// The bytes of `path` ("-": standard input), at most max_bytes of them. Errors name the file:
// kLimitExceeded "N bytes, more than the <what> limit of M bytes" (a regular file, before
// reading) or "more than the <what> limit of M bytes" (a stream, once past it); kIo "no
// such file", "not a regular file or a pipe", "cannot open ..." and "cannot read ...".
// `what` names the kind of file in messages ("capture", "ARKit mapping", "PNG image").
inline Result<std::string> read_whole_file(const std::string& path, uint64_t max_bytes,
                                           std::string_view what) {
  using read_file_detail::file_error;
  std::string text;
  if (path == "-") {
    if (Status s = read_file_detail::read_bounded(std::cin, text, max_bytes, path, what); !s.ok())
      return s.error();
    return text;
  }
  namespace fs = std::filesystem;
  auto type = read_file_detail::file_type(path);
  if (!type.ok()) return type.error();
  if (*type == fs::file_type::regular) return read_regular_file(path, max_bytes, what);
  if (*type != fs::file_type::fifo && *type != fs::file_type::socket)
    return file_error(ErrorKind::kIo, path, "not a regular file or a pipe");
  std::ifstream in(path, std::ios::binary);
  if (!in) return file_error(ErrorKind::kIo, path, "cannot open the " + std::string(what));
  if (Status s = read_file_detail::read_bounded(in, text, max_bytes, path, what); !s.ok())
    return s.error();
  return text;
}

}  // namespace m4face
