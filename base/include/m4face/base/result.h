// The project's common error and result types, header-only (target m4face::base): every
// module reports errors the same way, and they use nothing but the standard library.
// m4face/fapu/result.h forwards here.
//
// Every function that reads untrusted bytes (files, streams, face descriptions) returns a
// Result<T> or a Status: bad input is a typed value, never an abort, a crash or an
// exception escaping a library. `assert` is for the project's own invariants only.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace m4face {

enum class ErrorKind : uint8_t {
  kIo,             // a file could not be opened, read or written
  kTruncated,      // the input ends before a syntax structure does
  kBadHeader,      // a header is malformed
  kSyntax,         // a token or field is not what the syntax allows
  kOutOfRange,     // a value is outside its allowed range
  kUnsupported,    // valid per the standard but not implemented (e.g. DCT coding mode)
  kTrailingData,   // bytes after the end of the stream (strict mode)
  kLimitExceeded,  // a configured limit (frames, vertices, line length) was exceeded
  kMissing,        // a required item (feature point, part, file) is absent
  kInvalid,        // a semantic error (non-manifold mesh, bad index, ...)
  kUsage,          // a caller passed invalid arguments
};

inline const char* error_kind_name(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kIo:
      return "i/o error";
    case ErrorKind::kTruncated:
      return "truncated";
    case ErrorKind::kBadHeader:
      return "bad header";
    case ErrorKind::kSyntax:
      return "syntax error";
    case ErrorKind::kOutOfRange:
      return "out of range";
    case ErrorKind::kUnsupported:
      return "unsupported";
    case ErrorKind::kTrailingData:
      return "trailing data";
    case ErrorKind::kLimitExceeded:
      return "limit exceeded";
    case ErrorKind::kMissing:
      return "missing";
    case ErrorKind::kInvalid:
      return "invalid";
    case ErrorKind::kUsage:
      return "usage";
  }
  return "error";
}

// Where an error was found. Text inputs fill line/column (1-based), binary inputs fill
// byte/bit (0-based bit offset from the start of the stream); unused fields are -1.
struct Location {
  std::string file;  // file name as given by the user, "-" for stdin, empty if none
  int64_t line = -1;
  int64_t column = -1;
  int64_t bit = -1;  // binary inputs: bit offset; the byte offset is bit / 8
  std::string item;  // a named item (feature point "2.1", part "skin", JSON key, ...)
};

struct Error {
  ErrorKind kind = ErrorKind::kInvalid;
  std::string message;  // what was found and what was expected
  Location where;

  // "file:line:col: message", "file: byte 12 (bit 99): message", "file: 2.1: message".
  // Built by appending only: GCC 12 at -O3 reports a false -Wrestrict on
  // `const char* + std::string&&` once this is inlined (GCC bug 105329).
  std::string to_string() const {
    std::string s = where.file;
    const auto separate = [&s] {
      if (!s.empty()) s += ": ";
    };
    if (where.line >= 0) {
      s += ':';
      s += std::to_string(where.line);
      if (where.column >= 0) {
        s += ':';
        s += std::to_string(where.column);
      }
    } else if (where.bit >= 0) {
      separate();
      s += "byte ";
      s += std::to_string(where.bit / 8);
      s += " (bit ";
      s += std::to_string(where.bit);
      s += ')';
    }
    if (!where.item.empty()) {
      separate();
      s += where.item;
    }
    separate();
    s += message;
    return s;
  }
};

inline Error make_error(ErrorKind kind, std::string message, Location where = {}) {
  return Error{kind, std::move(message), std::move(where)};
}

// A value or an Error. Minimal by design: check ok(), then use value() or error().
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit on purpose
  Result(Error error) : v_(std::move(error)) {}  // NOLINT
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & { return std::get<0>(v_); }
  const T& value() const& { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  T* operator->() { return &std::get<0>(v_); }
  const T* operator->() const { return &std::get<0>(v_); }
  T& operator*() & { return std::get<0>(v_); }
  const Error& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, Error> v_;
};

// Success, or an Error.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : e_(std::move(error)) {}  // NOLINT
  bool ok() const { return !e_.has_value(); }
  explicit operator bool() const { return ok(); }
  const Error& error() const { return *e_; }

 private:
  std::optional<Error> e_;
};

}  // namespace m4face
