// The .fap text reader (spec §5.1; tolerances documented in m4face/codec/fap_text.h).
// One line at a time: a line is split into token views in a fixed array, parsed, and
// forgotten; nothing grows with the file.
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "fap_text_reader.h"
#include "m4face/codec/fap_text.h"

namespace m4face::codec {
namespace {

// Deviations lenient mode tolerates (each warned once) and strict mode rejects.
enum Deviation : int {
  kCrlf,
  kTab,
  kTrailingBlank,
  kNoFinalNewline,
  kNameWithSpaces,
  kMask69,
  kMaskValue,
  kFap1Single,
  kFap2Single,
  kTrailingComment,
  kNoHeader,
  kNumberHeader,
  kFloatValue,
  kFrameCount,
  kNumDeviations
};

// The deviations' names for ReadObserver::deviation, in Deviation order.
// Sized by its initialisers and checked, so a new Deviation without its name does not compile
// (a missing one shifted the names and left the last null).
constexpr const char* kDeviationNames[] = {
    "crlf",      "tab",           "trailing-blank", "no-final-newline", "name-with-spaces",
    "mask-69",   "mask-value",    "fap1-single",    "fap2-single",      "trailing-comment",
    "no-header", "number-header", "float-value",    "frame-count"};
static_assert(std::size(kDeviationNames) == kNumDeviations);

// A data line holds at most 1 + 4 + 6 + 66 = 77 tokens; one more shows the excess.
constexpr size_t kMaxTokens = 78;

struct Token {
  std::string_view text;
  int64_t column = 0;  // 1-based
};

bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

// A token as it can be shown in a message: printable ASCII, at most 24 bytes.
std::string show(std::string_view t) {
  std::string s = "'";
  for (size_t i = 0; i < t.size() && i < 24; ++i) {
    unsigned char c = static_cast<unsigned char>(t[i]);
    if (c >= 0x20 && c < 0x7f) {
      s += static_cast<char>(c);
    } else {
      static const char* hex = "0123456789abcdef";
      s += "\\x";
      s += hex[c >> 4];
      s += hex[c & 15];
    }
  }
  if (t.size() > 24) s += "...";
  return s + "'";
}

// [+-]?[0-9]+ into int64 without overflow.
bool parse_int(std::string_view t, int64_t& out) {
  size_t i = 0;
  bool neg = false;
  if (i < t.size() && (t[i] == '-' || t[i] == '+')) neg = t[i++] == '-';
  if (i == t.size()) return false;
  uint64_t v = 0;
  for (; i < t.size(); ++i) {
    unsigned d = static_cast<unsigned char>(t[i]) - '0';
    if (d > 9) return false;
    if (v >= UINT64_C(100000000000000000)) return false;  // 1e17: far beyond any accepted value
    v = v * 10 + d;
  }
  out = neg ? -static_cast<int64_t>(v) : static_cast<int64_t>(v);
  return true;
}

// A decimal floating-point token (digits, '.', exponent; no "nan"/"inf").
bool parse_float(std::string_view t, double& out) {
  if (t.empty()) return false;
  for (char c : t)
    if (!((c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == '+' || c == '-'))
      return false;
  if (t[0] == '+') t.remove_prefix(1);
  auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  return ec == std::errc() && end == t.data() + t.size() && std::isfinite(out);
}

enum class Num { kInt, kFloat, kBad, kRange };

Num parse_value(std::string_view t, int32_t& out, double& as_float) {
  int64_t i = 0;
  if (parse_int(t, i)) {
    if (i < std::numeric_limits<int32_t>::min() || i > std::numeric_limits<int32_t>::max())
      return Num::kRange;
    out = static_cast<int32_t>(i);
    return Num::kInt;
  }
  if (!parse_float(t, as_float)) return Num::kBad;
  double r = std::nearbyint(as_float);
  if (!(r >= std::numeric_limits<int32_t>::min() && r <= std::numeric_limits<int32_t>::max()))
    return Num::kRange;
  out = static_cast<int32_t>(r);
  return Num::kFloat;
}

class FapTextReader final : public FapStream {
 public:
  FapTextReader(ByteSource source, const ReadSettings& settings)
      : src_(std::move(source)), settings_(settings) {
    info_.format = "fap";
    info_.byte_size = src_.byte_size();
  }

  Status read_header();
  const StreamInfo& info() const override { return info_; }
  Result<bool> next(FapFrame& frame) override;
  const std::vector<std::string>& warnings() const override { return warnings_; }

 private:
  Error error(ErrorKind kind, int64_t column, std::string message) const {
    return make_error(kind, std::move(message), Location{src_.name(), line_no_, column, -1, {}});
  }
  // Lenient: records the warning the first time this kind is seen. Strict: the error.
  // `what` is a string literal, or a callable building the message: messages are only
  // built when reported, so that tolerated deviations cost no allocation per line.
  template <class What>
  Status deviation(Deviation d, ErrorKind strict_kind, int64_t line, int64_t column, What&& what) {
    if (!settings_.strict && warned_[d] && !settings_.observer) return {};
    std::string message;
    if constexpr (std::is_invocable_v<What>)
      message = what();
    else
      message = what;
    Location where{src_.name(), line, column, -1, {}};
    if (settings_.strict)
      return make_error(strict_kind, message + " (rejected in strict mode)", where);
    if (settings_.observer)
      settings_.observer->deviation(kDeviationNames[d], make_error(strict_kind, message, where));
    if (warned_[d]) return {};
    warned_[d] = true;
    warnings_.push_back(make_error(strict_kind, message + " (tolerated)", where).to_string());
    if (settings_.warn) settings_.warn(warnings_.back());
    return {};
  }
  // Reads the next line that holds tokens into toks_ (blank and whole-line comment lines
  // are skipped). False at the end of the input.
  Result<bool> next_line();
  int64_t end_column() const { return static_cast<int64_t>(text_.size()) + 1; }
  Status check_frame_count();
  // The current line has 68 or 69 integer tokens.
  bool is_mask_line() const {
    bool all_int = ntok_ == 68 || ntok_ == 69;
    for (size_t i = 0; all_int && i < ntok_; ++i) {
      int64_t v;
      all_int = parse_int(toks_[i].text, v);
    }
    return all_int;
  }
  Status parse_mask(std::array<bool, fapu::kNumFaps>& mask);
  Result<int32_t> value(const Token& t);
  Result<int32_t> sub_value(const Token& t, const char* field, int32_t max);

  ByteSource src_;
  ReadSettings settings_;
  StreamInfo info_;
  std::vector<std::string> warnings_;
  std::array<bool, kNumDeviations> warned_{};

  std::string_view text_;  // the current line without '\r\n'
  bool newline_ = true;    // the current line ends with '\n'
  int64_t line_no_ = 0;
  std::array<Token, kMaxTokens> toks_;
  size_t ntok_ = 0;  // tokens on the line (may exceed kMaxTokens; only those are kept)
  Token last_[2];    // the line's last two tokens (for the header)

  bool pending_mask_ = false;  // no header: the first line is already in toks_
  bool done_ = false;
  int64_t header_line_ = -1;
  int64_t frames_column_ = -1;
  int64_t frames_ = 0;
  int64_t last_frame_number_ = -1;
};

Result<bool> FapTextReader::next_line() {
  for (;;) {
    auto got = src_.next_line(settings_.max_line_length);
    if (!got.ok()) {
      Error e = got.error();
      e.where.line = line_no_ + 1;
      return e;
    }
    if (!got->has_value()) return false;
    ++line_no_;
    const ByteSource::Line& line = **got;
    text_ = line.text;
    newline_ = line.newline;
    if (!text_.empty() && text_.back() == '\r') {
      text_.remove_suffix(1);
      if (Status s = deviation(kCrlf, ErrorKind::kSyntax, line_no_, end_column(),
                               "CRLF line ending, expected LF");
          !s.ok())
        return s.error();
    }
    if (!newline_) {
      if (Status s = deviation(kNoFinalNewline, ErrorKind::kSyntax, line_no_, end_column(),
                               "no newline at the end of the file");
          !s.ok())
        return s.error();
    }
    ntok_ = 0;
    bool comment = false;
    size_t i = 0;
    const size_t n = text_.size();
    while (i < n) {
      const char c = text_[i];
      if (is_blank(c)) {
        if (c == '\t') {
          if (Status s = deviation(kTab, ErrorKind::kSyntax, line_no_, static_cast<int64_t>(i) + 1,
                                   "tab separator, expected a space");
              !s.ok())
            return s.error();
        }
        ++i;
        continue;
      }
      if (c == '#') {
        comment = true;
        if (ntok_ > 0) {
          if (Status s = deviation(kTrailingComment, ErrorKind::kSyntax, line_no_,
                                   static_cast<int64_t>(i) + 1,
                                   "comment after the values of a line, expected '#' comments "
                                   "on lines of their own");
              !s.ok())
            return s.error();
        }
        break;
      }
      size_t start = i;
      while (i < n && !is_blank(text_[i])) ++i;
      Token t{text_.substr(start, i - start), static_cast<int64_t>(start) + 1};
      if (ntok_ < kMaxTokens) toks_[ntok_] = t;
      last_[0] = last_[1];
      last_[1] = t;
      ++ntok_;
    }
    if (!comment && n > 0 && is_blank(text_[n - 1])) {
      if (Status s = deviation(kTrailingBlank, ErrorKind::kSyntax, line_no_,
                               static_cast<int64_t>(n), "blank at the end of the line");
          !s.ok())
        return s.error();
    }
    if (ntok_ > 0) return true;
  }
}

Status FapTextReader::read_header() {
  auto got = next_line();
  if (!got.ok()) return got.error();
  if (!*got)
    return make_error(ErrorKind::kTruncated,
                      "empty input; expected a .fap header line \"<version> <name> <frame_rate> "
                      "<number_of_frames>\"",
                      Location{src_.name(), line_no_ + 1, 1, -1, {}});
  // A first line of 68 or 69 integers is a mask line: the file has no header.
  if (is_mask_line()) {
    if (Status s = deviation(kNoHeader, ErrorKind::kBadHeader, line_no_, 1,
                             "no header line, expected \"<version> <name> <frame_rate> "
                             "<number_of_frames>\"; assuming version 2.1 at 25 fps");
        !s.ok())
      return s;
    info_.version = "2.1";
    info_.fps = 25.0;
    pending_mask_ = true;
    return {};
  }
  // A first line of one number and nothing else, followed by a mask line (one producer
  // writes that): what the number means is not known, so it is set aside and the frames
  // read as in a file without a header.
  double lone = 0;
  if (ntok_ == 1 && parse_float(toks_[0].text, lone)) {
    const std::string number = show(toks_[0].text);
    const int64_t number_line = line_no_, number_end = end_column();
    auto mask = next_line();
    if (!mask.ok()) return mask.error();
    if (*mask && is_mask_line()) {
      if (Status s = deviation(kNumberHeader, ErrorKind::kBadHeader, number_line, 1,
                               "first line is the single number " + number +
                                   ", expected a header \"<version> <name> <frame_rate> "
                                   "<number_of_frames>\"; ignored, assuming version 2.1 at "
                                   "25 fps");
          !s.ok())
        return s;
      info_.version = "2.1";
      info_.fps = 25.0;
      pending_mask_ = true;
      return {};
    }
    return make_error(ErrorKind::kBadHeader,
                      "header has 1 token, expected \"<version> <name> <frame_rate> "
                      "<number_of_frames>\"",
                      Location{src_.name(), number_line, number_end, -1, {}});
  }
  if (ntok_ < 4)
    return error(ErrorKind::kBadHeader, end_column(),
                 "header has " + std::to_string(ntok_) +
                     " tokens, expected \"<version> <name> <frame_rate> <number_of_frames>\"");
  const Token& ver = toks_[0];
  if (ver.text == "2.0" || ver.text == "2.1" || ver.text == "2.2") {
    info_.version = std::string(ver.text);
  } else {
    double v;
    if (parse_float(ver.text, v))
      return error(ErrorKind::kUnsupported, ver.column,
                   "unknown .fap version " + show(ver.text) + ", expected 2.0, 2.1 or 2.2");
    return error(ErrorKind::kBadHeader, ver.column,
                 "expected a version number (2.0, 2.1 or 2.2), found " + show(ver.text));
  }
  const Token& fps = last_[0];
  const Token& count = last_[1];
  double rate = 0;
  if (!parse_float(fps.text, rate) || !(rate > 0 && rate <= 1000))
    return error(ErrorKind::kBadHeader, fps.column,
                 "expected a frame rate (a number > 0 and <= 1000), found " + show(fps.text));
  int64_t declared = 0;
  if (!parse_int(count.text, declared) || declared < 0)
    return error(ErrorKind::kBadHeader, count.column,
                 "expected the number of frames (an integer >= 0), found " + show(count.text));
  size_t name_begin = static_cast<size_t>(ver.column - 1) + ver.text.size();
  size_t name_end = static_cast<size_t>(fps.column - 1);
  std::string_view name = text_.substr(name_begin, name_end - name_begin);
  while (!name.empty() && is_blank(name.front())) name.remove_prefix(1);
  while (!name.empty() && is_blank(name.back())) name.remove_suffix(1);
  if (ntok_ > 4) {
    if (Status s = deviation(kNameWithSpaces, ErrorKind::kBadHeader, line_no_,
                             static_cast<int64_t>(name_begin) + 2,
                             "header name contains spaces, expected a single token");
        !s.ok())
      return s;
  }
  info_.name = std::string(name);
  info_.fps = rate;
  info_.declared_frames = declared;
  header_line_ = line_no_;
  frames_column_ = count.column;
  return {};
}

Status FapTextReader::check_frame_count() {
  if (info_.declared_frames < 0 || frames_ == info_.declared_frames) return {};
  return deviation(
      kFrameCount,
      frames_ < info_.declared_frames ? ErrorKind::kTruncated : ErrorKind::kTrailingData,
      header_line_, frames_column_,
      "the header declares " + std::to_string(info_.declared_frames) + " frames, the file has " +
          std::to_string(frames_));
}

Status FapTextReader::parse_mask(std::array<bool, fapu::kNumFaps>& mask) {
  if (ntok_ != 68 && ntok_ != 69)
    return error(
        ErrorKind::kSyntax, ntok_ > 69 ? toks_[69].column : end_column(),
        "expected a mask line of 68 values (0 or 1), found " + std::to_string(ntok_) + " tokens");
  if (ntok_ == 69) {
    const Token& extra = toks_[68];
    if (extra.text != "0")
      return error(ErrorKind::kSyntax, extra.column,
                   "69th mask entry must be 0 (there is no FAP 69), found " + show(extra.text));
    if (Status s = deviation(kMask69, ErrorKind::kSyntax, line_no_, extra.column,
                             "mask line has 69 entries, expected 68");
        !s.ok())
      return s;
  }
  for (size_t i = 0; i < 68; ++i) {
    const Token& t = toks_[i];
    if (t.text.size() == 1 && (t.text[0] == '0' || t.text[0] == '1')) {
      mask[i] = t.text[0] == '1';
      continue;
    }
    int64_t v;
    if (!parse_int(t.text, v))
      return error(ErrorKind::kSyntax, t.column,
                   "expected a mask value (0 or 1) for FAP " + std::to_string(i + 1) + ", found " +
                       show(t.text));
    if (Status s = deviation(kMaskValue, ErrorKind::kSyntax, line_no_, t.column,
                             [&] {
                               return "mask value " + show(t.text) +
                                      ", expected 0 or 1 (non-zero read as 1)";
                             });
        !s.ok())
      return s;
    mask[i] = v != 0;
  }
  return {};
}

Result<int32_t> FapTextReader::value(const Token& t) {
  int32_t v = 0;
  double f = 0;
  switch (parse_value(t.text, v, f)) {
    case Num::kInt:
      return v;
    case Num::kFloat:
      if (Status s = deviation(kFloatValue, ErrorKind::kSyntax, line_no_, t.column,
                               [&] {
                                 return "value " + show(t.text) +
                                        " is not an integer (rounded to " + std::to_string(v) + ")";
                               });
          !s.ok())
        return s.error();
      return v;
    case Num::kRange:
      return error(ErrorKind::kOutOfRange, t.column,
                   "value " + show(t.text) + " is outside the 32-bit integer range");
    case Num::kBad:
      break;
  }
  return error(ErrorKind::kSyntax, t.column, "expected an integer value, found " + show(t.text));
}

Result<int32_t> FapTextReader::sub_value(const Token& t, const char* field, int32_t max) {
  auto v = value(t);
  if (!v.ok()) return v;
  if (*v < 0 || *v > max)
    return error(
        ErrorKind::kOutOfRange, t.column,
        std::string(field) + " must be 0.." + std::to_string(max) + ", found " + show(t.text));
  return v;
}

Result<bool> FapTextReader::next(FapFrame& frame) {
  if (done_) return false;
  if (pending_mask_) {
    pending_mask_ = false;
  } else {
    auto got = next_line();
    if (!got.ok()) return got.error();
    if (!*got) {
      done_ = true;
      if (Status s = check_frame_count(); !s.ok()) return s.error();
      return false;
    }
  }
  if (info_.declared_frames >= 0 && frames_ == info_.declared_frames && settings_.strict)
    return error(ErrorKind::kTrailingData, 1,
                 "more frames than the " + std::to_string(info_.declared_frames) +
                     " the header declares (rejected in strict mode)");
  if (frames_ >= settings_.max_frames)
    return error(ErrorKind::kLimitExceeded, 1,
                 "more than " + std::to_string(settings_.max_frames) + " frames (max_frames)");

  std::array<bool, fapu::kNumFaps> mask{};
  if (Status s = parse_mask(mask); !s.ok()) return s.error();
  const int64_t mask_line = line_no_;

  auto got = next_line();
  if (!got.ok()) return got.error();
  if (!*got)
    return error(ErrorKind::kTruncated, end_column(),
                 "the input ends after the mask line at line " + std::to_string(mask_line) +
                     ", expected its data line");

  int64_t number = 0;
  if (!parse_int(toks_[0].text, number) || number < 0)
    return error(ErrorKind::kSyntax, toks_[0].column,
                 "expected a frame number (an integer >= 0), found " + show(toks_[0].text));
  if (number <= last_frame_number_)
    return error(ErrorKind::kInvalid, toks_[0].column,
                 "frame number " + std::to_string(number) +
                     " does not increase (the previous frame is " +
                     std::to_string(last_frame_number_) + ")");

  // The value count decides between 4/6 sub-values and a single value for FAP 1/FAP 2.
  size_t low = 0;
  for (int i = 2; i < fapu::kNumFaps; ++i) low += mask[static_cast<size_t>(i)];
  const size_t found = ntok_ - 1;
  size_t n1 = mask[0] ? 4 : 0, n2 = mask[1] ? 6 : 0;
  const size_t expected = n1 + n2 + low;
  if (found != expected) {
    bool matched = false;
    for (size_t a : {n1, size_t{mask[0] ? 1u : 0u}})
      for (size_t b : {n2, size_t{mask[1] ? 1u : 0u}})
        if (!matched && a + b + low == found) {
          matched = true;
          n1 = a;
          n2 = b;
        }
    if (!matched) {
      std::string what =
          "frame " + std::to_string(number) + ": expected " + std::to_string(expected) +
          " values for the FAPs set in the mask at line " + std::to_string(mask_line) +
          " (4 for FAP 1, 6 for FAP 2, one per other FAP), found " + std::to_string(found);
      if (found < expected)
        return error(newline_ ? ErrorKind::kSyntax : ErrorKind::kTruncated, end_column(), what);
      return error(ErrorKind::kSyntax, toks_[expected + 1].column, what);  // expected <= 76
    }
    if (mask[0] && n1 == 1) {
      if (Status s = deviation(kFap1Single, ErrorKind::kSyntax, line_no_, toks_[1].column,
                               "FAP 1 (viseme) written as a single value, expected 4 "
                               "(select1 select2 blend def); read as select1 with blend 63");
          !s.ok())
        return s.error();
    }
    if (mask[1] && n2 == 1) {
      if (Status s = deviation(kFap2Single, ErrorKind::kSyntax, line_no_, toks_[1 + n1].column,
                               "FAP 2 (expression) written as a single value, expected 6 "
                               "(select1 intensity1 select2 intensity2 init_face def); read as "
                               "select1 with intensity1 63");
          !s.ok())
        return s.error();
    }
  }

  frame = FapFrame{};
  frame.frame_number = number;
  frame.time_s = static_cast<double>(number) / info_.fps;
  size_t k = 1;
  if (mask[0]) {
    frame.mask[0] = FapMask::kPresent;
    Viseme& v = frame.viseme;
    auto s1 = sub_value(toks_[k++], "viseme_select1", 14);
    if (!s1.ok()) return s1.error();
    v.select1 = *s1;
    if (n1 == 1) {
      v.blend = 63;
    } else {
      auto s2 = sub_value(toks_[k++], "viseme_select2", 14);
      if (!s2.ok()) return s2.error();
      auto bl = sub_value(toks_[k++], "viseme_blend", 63);
      if (!bl.ok()) return bl.error();
      auto df = sub_value(toks_[k++], "viseme_def", 1);
      if (!df.ok()) return df.error();
      v.select2 = *s2;
      v.blend = *bl;
      v.def = *df != 0;
    }
  }
  if (mask[1]) {
    frame.mask[1] = FapMask::kPresent;
    Expression& e = frame.expression;
    auto s1 = sub_value(toks_[k++], "expression_select1", 6);
    if (!s1.ok()) return s1.error();
    e.select1 = *s1;
    if (n2 == 1) {
      e.intensity1 = 63;
    } else {
      auto i1 = sub_value(toks_[k++], "expression_intensity1", 63);
      if (!i1.ok()) return i1.error();
      auto s2 = sub_value(toks_[k++], "expression_select2", 6);
      if (!s2.ok()) return s2.error();
      auto i2 = sub_value(toks_[k++], "expression_intensity2", 63);
      if (!i2.ok()) return i2.error();
      auto in = sub_value(toks_[k++], "init_face", 1);
      if (!in.ok()) return in.error();
      auto df = sub_value(toks_[k++], "expression_def", 1);
      if (!df.ok()) return df.error();
      e.intensity1 = *i1;
      e.select2 = *s2;
      e.intensity2 = *i2;
      e.init_face = *in != 0;
      e.def = *df != 0;
    }
  }
  for (size_t i = 2; i < static_cast<size_t>(fapu::kNumFaps); ++i) {
    if (!mask[i]) continue;
    auto v = value(toks_[k++]);
    if (!v.ok()) return v.error();
    frame.mask[i] = FapMask::kPresent;
    frame.value[i] = *v;
  }
  if (settings_.observer) {
    std::array<int64_t, fapu::kNumFaps> column{};
    size_t t = 1;
    for (size_t i = 0; i < static_cast<size_t>(fapu::kNumFaps); ++i) {
      if (!mask[i]) continue;
      column[i] = toks_[t].column;
      t += i == 0 ? n1 : i == 1 ? n2 : 1;
    }
    settings_.observer->text_frame(mask_line, line_no_, column);
  }
  last_frame_number_ = number;
  ++frames_;
  return true;
}

}  // namespace

Result<std::unique_ptr<FapStream>> open_fap_text(ByteSource source, const ReadSettings& settings) {
  auto reader = std::make_unique<FapTextReader>(std::move(source), settings);
  if (Status s = reader->read_header(); !s.ok()) return s.error();
  return std::unique_ptr<FapStream>(std::move(reader));
}

Result<std::unique_ptr<FapStream>> open_fap_text(const std::string& path,
                                                 const ReadSettings& settings) {
  auto src = ByteSource::open_file(path);
  if (!src.ok()) return src.error();
  return open_fap_text(std::move(*src), settings);
}

Result<std::unique_ptr<FapStream>> open_fap_text_memory(std::string_view bytes, std::string name,
                                                        const ReadSettings& settings) {
  return open_fap_text(ByteSource::from_memory(bytes, std::move(name)), settings);
}

}  // namespace m4face::codec
