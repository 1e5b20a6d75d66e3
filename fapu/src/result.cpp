#include "m4face/fapu/result.h"

namespace m4face {

const char* error_kind_name(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kIo: return "i/o error";
    case ErrorKind::kTruncated: return "truncated";
    case ErrorKind::kBadHeader: return "bad header";
    case ErrorKind::kSyntax: return "syntax error";
    case ErrorKind::kOutOfRange: return "out of range";
    case ErrorKind::kUnsupported: return "unsupported";
    case ErrorKind::kTrailingData: return "trailing data";
    case ErrorKind::kLimitExceeded: return "limit exceeded";
    case ErrorKind::kMissing: return "missing";
    case ErrorKind::kInvalid: return "invalid";
    case ErrorKind::kUsage: return "usage";
  }
  return "error";
}

std::string Error::to_string() const {
  std::string s = where.file;
  if (where.line >= 0) {
    s += ":" + std::to_string(where.line);
    if (where.column >= 0) s += ":" + std::to_string(where.column);
  } else if (where.bit >= 0) {
    s += (s.empty() ? "" : ": ") + std::string("byte ") + std::to_string(where.bit / 8) +
         " (bit " + std::to_string(where.bit) + ")";
  }
  if (!where.item.empty()) s += (s.empty() ? "" : ": ") + where.item;
  if (!s.empty()) s += ": ";
  return s + message;
}

}  // namespace m4face
