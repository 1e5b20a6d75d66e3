// FBA object decoder, predictive mode: docs/formats.md §6. One parse_*
// function per syntax structure, in the spec's order. Choices on [M] items: fba_syntax.h.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <set>

#include "fba_syntax.h"
#include "m4face/codec/fba.h"

namespace m4face::codec {
namespace {

using namespace fba;

constexpr size_t kWindowBytes = 64 * 1024;
// A plane is parsed from one window; this many bytes after its start are always buffered
// (unless the input ends), which bounds a plane's size (see max_skip_frames).
constexpr size_t kPlaneBytes = 32 * 1024;

class DecoderImpl final : public FbaDecoder {
 public:
  DecoderImpl(InputSource& source, const FbaDecoderSettings& settings)
      : source_(source), settings_(settings), buf_(kWindowBytes) {
    info_.format = "fba";
    info_.fps = kDefaultFrameRate;
  }

  Status open();
  Result<bool> decode(FapFrame& frame) override;
  void flush() override;
  const StreamInfo& info() const override { return info_; }
  const std::vector<std::string>& warnings() const override { return warnings_; }

 private:
  Status fill();
  BitReader reader() const;
  Error error(ErrorKind kind, const std::string& message, int64_t bit) const {
    return make_error(kind, message, Location{settings_.file_name, -1, -1, bit, {}});
  }
  Error truncated(const BitReader& r, const char* what) const {
    return error(ErrorKind::kTruncated, std::string("the stream ends inside ") + what, r.bit_pos());
  }
  // Lenient: records a warning (and tells the observer) and returns ok; strict: returns
  // the error. `name` is the deviation's kind for ReadObserver::deviation.
  Status tolerate(const char* name, ErrorKind kind, const std::string& message, int64_t bit);
  bool peek_start_code(const BitReader& r, uint32_t& code, int& length, bool& zero_stuffed) const;
  bool inside_start_code(const BitReader& r) const;
  Result<bool> next_plane(FapFrame& frame);
  Result<bool> next_plane_unchecked(FapFrame& frame);
  Status resync_after_flush(BitReader& r);
  Status parse_fba_object_plane(BitReader& r, FapFrame& frame);
  Status parse_frame_rate_and_time_code(BitReader& r);
  Status parse_skip_frames(BitReader& r, int64_t& skip);
  Status parse_intra_plane_data(BitReader& r);
  Status parse_new_minmax(BitReader& r, const std::array<bool, 4>& flags);
  Status decode_segments(BitReader& r, bool intra, FapFrame& frame);
  Status check_marker(BitReader& r, const char* where);

  InputSource& source_;
  FbaDecoderSettings settings_;
  StreamInfo info_;
  std::vector<std::string> warnings_;
  std::set<std::string> warned_;

  // Input window: buf_[0, buf_len_) holds stream bytes from byte buf_start_.
  std::vector<uint8_t> buf_;
  size_t buf_len_ = 0;
  int64_t buf_start_ = 0;
  bool eof_ = false;
  int64_t pos_ = 0;  // absolute bit position of the next plane

  // Decoding state, set by intra planes.
  bool have_intra_ = false;
  bool ended_ = false;
  std::optional<Error> failure_;
  bool need_resync_ = false;
  bool have_pending_ = false;
  FapFrame pending_;
  int fap_quant_ = 0;
  std::array<FapMask, fapu::kNumFaps> mask_{};
  bool any_interpolate_ = false;  // some FAP of mask_ is kInterpolate
  Ranges ranges_;
  ModelSet models_;
  ArithDecoder ac_;
  std::array<int64_t, kNumSlots> prev_{};  // reconstructed values, unclamped
  std::vector<int32_t> saved_models_;      // a segment's models, near the end of the data

  // Timing (spec §6.2): frames count planes and skipped frames.
  double rate_ = kDefaultFrameRate;
  int64_t next_frame_ = 0;
  double time_base_s_ = 0;
  int64_t time_base_frame_ = 0;
  bool have_time_code_ = false;
  double time_code_s_ = 0;
  int64_t planes_ = 0;
  FbaPlaneInfo plane_;  // for the observer
};

Status DecoderImpl::tolerate(const char* name, ErrorKind kind, const std::string& message,
                             int64_t bit) {
  if (settings_.strict) return error(kind, message, bit);
  if (settings_.observer) settings_.observer->deviation(name, error(kind, message, bit));
  if (warned_.insert(message).second) {
    Error e = error(kind, message, bit);
    warnings_.push_back(e.to_string());
    if (settings_.warn) settings_.warn(warnings_.back());
  }
  return {};
}

Status DecoderImpl::fill() {
  const size_t consumed = std::min(buf_len_, static_cast<size_t>(pos_ / 8 - buf_start_));
  if (eof_ || buf_len_ - consumed >= kPlaneBytes) return {};
  std::memmove(buf_.data(), buf_.data() + consumed, buf_len_ - consumed);
  buf_len_ -= consumed;
  buf_start_ += static_cast<int64_t>(consumed);
  while (buf_len_ < buf_.size()) {
    Result<size_t> n = source_.read(std::span<uint8_t>(buf_).subspan(buf_len_));
    if (!n) return n.error();
    if (*n == 0) {
      eof_ = true;
      break;
    }
    buf_len_ += *n;
  }
  return {};
}

BitReader DecoderImpl::reader() const {
  BitReader r(std::span<const uint8_t>(buf_.data(), buf_len_), buf_start_ * 8);
  r.seek(pos_);
  return r;
}

// nextbits_bytealigned() == 0x000001xx (spec §6.1, choice 5). On success `code` is the
// 32-bit start code, `length` the bits up to and including it, and `zero_stuffed` tells
// that the stuffing bits were all zero (tolerated in lenient mode only).
bool DecoderImpl::peek_start_code(const BitReader& r, uint32_t& code, int& length,
                                  bool& zero_stuffed) const {
  const int pad = static_cast<int>((8 - (r.bit_pos() & 7)) & 7);
  auto is_start_code = [](uint32_t c) { return (c & 0xFFFFFF00u) == 0x00000100u; };
  BitReader probe = r;
  zero_stuffed = false;
  if (pad == 0) {
    if (probe.peek_bits(8) == 0x7F) {
      BitReader after = probe;
      after.get_bits(8);
      if (after.bits_left() >= 32 && is_start_code(after.peek_bits(32))) {
        code = after.peek_bits(32);
        length = 40;
        return true;
      }
    }
  } else {
    const uint32_t stuffing = probe.get_bits(pad);
    const bool proper = stuffing == (1u << (pad - 1)) - 1;
    if (!proper && (settings_.strict || stuffing != 0)) return false;
    zero_stuffed = !proper;
  }
  if (probe.failed() || probe.bits_left() < 32 || !is_start_code(probe.peek_bits(32))) return false;
  code = probe.peek_bits(32);
  length = pad + 32;
  return true;
}

// True when the input ends within what can only be the start of next_start_code()
// stuffing and a start code (a cut there is a truncation, not a plane).
bool DecoderImpl::inside_start_code(const BitReader& r) const {
  const int pad = static_cast<int>((8 - (r.bit_pos() & 7)) & 7);
  const int64_t left = r.bits_left();
  // `prefix` (bits long) is the stuffing and 00 00 01; the start code has 8 more bits.
  auto matches = [&](uint64_t prefix, int bits) {
    if (left >= bits + 8) return false;
    const int n = static_cast<int>(std::min<int64_t>(left, bits));
    return r.peek_bits(n) == static_cast<uint32_t>(prefix >> (bits - n));
  };
  if (pad == 0) return matches(0x000001u, 24) || matches(0x7F000001u, 32);
  return matches((static_cast<uint64_t>((1u << (pad - 1)) - 1) << 24) | 0x000001u, pad + 24);
}

Status DecoderImpl::open() {
  if (Status s = fill(); !s) return s;
  BitReader r = reader();
  const uint32_t code = r.get_bits(32);
  if (r.failed() || (code != kFbaObjectStartCode && code != 0x00000101u)) {
    return error(ErrorKind::kBadHeader,
                 "expected the fba_object start code 00 00 01 BA at the start of the stream", 0);
  }
  if (code == 0x00000101u) {
    if (Status s = tolerate("legacy-start-code", ErrorKind::kBadHeader,
                            "legacy face_object start code 00 00 01 01", 0);
        !s)
      return s;
  }
  pos_ = r.bit_pos();
  Result<bool> first = next_plane(pending_);
  if (!first) return first.error();
  have_pending_ = *first;
  info_.fps = rate_;
  return {};
}

Result<bool> DecoderImpl::decode(FapFrame& frame) {
  if (have_pending_) {
    have_pending_ = false;
    frame = pending_;
    return true;
  }
  return next_plane(frame);
}

void DecoderImpl::flush() {
  have_pending_ = false;
  have_intra_ = false;
  ended_ = false;
  failure_.reset();
  need_resync_ = true;
  // Offsets keep counting the bytes pulled from the source.
  buf_start_ += static_cast<int64_t>(buf_len_);
  buf_len_ = 0;
  pos_ = buf_start_ * 8;
  eof_ = false;
}

// After flush(): skip to the next byte-aligned plane start code followed by an intra plane.
Status DecoderImpl::resync_after_flush(BitReader& r) {
  for (;;) {
    while (r.bits_left() >= 40) {
      if (r.peek_bits(32) == kFbaPlaneStartCode && (r.peek_bits(33) & 1u) == 1u) {
        r.get_bits(32);
        return {};
      }
      r.get_bits(8);
    }
    if (eof_) return error(ErrorKind::kTruncated, "no intra plane after flush()", r.bit_pos());
    pos_ = r.bit_pos();
    if (Status s = fill(); !s) return s;
    r = reader();
  }
}

// After an error the state is undefined: every later call returns the same error.
Result<bool> DecoderImpl::next_plane(FapFrame& frame) {
  if (failure_) return *failure_;
  Result<bool> r = next_plane_unchecked(frame);
  if (!r) failure_ = r.error();
  return r;
}

Result<bool> DecoderImpl::next_plane_unchecked(FapFrame& frame) {
  if (ended_) return false;
  if (planes_ >= settings_.max_frames) {
    return error(ErrorKind::kLimitExceeded,
                 "more than max_frames (" + std::to_string(settings_.max_frames) + ") planes",
                 pos_);
  }
  if (Status s = fill(); !s) return s.error();
  BitReader r = reader();
  int64_t plane_start_code_bit = -1;
  if (need_resync_) {
    if (Status s = resync_after_flush(r); !s) return s.error();
    plane_start_code_bit = r.bit_pos() - 32;
    need_resync_ = false;
  } else {
    uint32_t code = 0;
    int length = 0;
    bool zero_stuffed = false;
    // User data (any number, before a plane or the end code): skipped; m4face's own
    // "m4face frame_rate=R" gives the rate of a stream without planes.
    while (peek_start_code(r, code, length, zero_stuffed) && code == kUserDataStartCode) {
      const int64_t at = r.bit_pos() + length - 32;
      r.get_bits(length);
      std::string text;
      for (;;) {
        if (r.bits_left() >= 24 && r.peek_bits(24) == 0x000001u) break;
        if (r.bits_left() >= 32 && r.peek_bits(8) == 0x7Fu) {
          BitReader after = r;
          after.get_bits(8);
          if (after.peek_bits(24) == 0x000001u) break;  // stuffing before the next start code
        }
        if (r.bits_left() < 32) {
          if (eof_) return error(ErrorKind::kTruncated, "the stream ends inside user data", at);
          return error(ErrorKind::kLimitExceeded,
                       "user data longer than " + std::to_string(kPlaneBytes) + " bytes", at);
        }
        const char c = static_cast<char>(r.get_bits(8));
        if (text.size() < 64) text += c;
      }
      constexpr std::string_view kRate = "m4face frame_rate=";
      if (text.rfind(kRate, 0) == 0) {
        const std::string value = text.substr(kRate.size());
        char* end = nullptr;
        const double rate = std::strtod(value.c_str(), &end);
        if (end == value.c_str() + value.size() && rate > 0 && rate <= 256) {
          rate_ = rate;
          info_.fps = rate;
        }
      }
      pos_ = r.bit_pos();
      if (Status s = fill(); !s) return s.error();
      r = reader();
    }
    if (peek_start_code(r, code, length, zero_stuffed)) {
      const int64_t at = r.bit_pos() + length - 32;
      if (zero_stuffed) {
        if (Status s = tolerate("zero-stuffing", ErrorKind::kSyntax,
                                "zero stuffing bits before a start code", at);
            !s)
          return s.error();
      }
      if (code == kFbaPlaneStartCode || code == 0x00000103u) {
        plane_start_code_bit = at;
        if (code != kFbaPlaneStartCode) {
          if (Status s = tolerate("legacy-plane-start-code", ErrorKind::kSyntax,
                                  "legacy plane start code 00 00 01 03", at);
              !s)
            return s.error();
        }
        r.get_bits(length);
      } else {
        r.get_bits(length);
        ended_ = true;
        // Any other start code also ends the object: [M] choice 3 in fba_syntax.h.
        if (code != kFbaEndCode) {
          char hex[16];
          std::snprintf(hex, sizeof hex, "%08X", code);
          if (Status s = tolerate("end-start-code", ErrorKind::kSyntax,
                                  std::string("the object ends at start code ") + hex +
                                      " instead of the end code 000001B1",
                                  at);
              !s)
            return s.error();
          return false;
        }
        pos_ = r.bit_pos();
        if (Status s = fill(); !s) return s.error();
        BitReader rest = reader();
        if (rest.bits_left() > 0) {
          if (Status s = tolerate("trailing-data", ErrorKind::kTrailingData,
                                  "data after the end code", pos_);
              !s)
            return s.error();
        }
        return false;
      }
    } else if (eof_ && inside_start_code(r)) {
      return error(ErrorKind::kTruncated, "the stream ends inside a start code", r.bit_pos());
    } else if (eof_ && r.bits_left() < 8) {
      ended_ = true;
      if (Status s = tolerate("missing-end-code", ErrorKind::kTruncated,
                              "the stream ends without the end code 00 00 01 B1", r.bit_pos());
          !s)
        return s.error();
      return false;
    }
  }
  const int64_t plane_start = r.bit_pos();
  plane_ = FbaPlaneInfo{};
  plane_.bit = plane_start;
  plane_.start_code_bit = plane_start_code_bit;
  if (Status s = parse_fba_object_plane(r, frame); !s) {
    if (r.failed() && !eof_ && s.error().kind == ErrorKind::kTruncated) {
      return error(ErrorKind::kLimitExceeded,
                   "a plane is longer than " + std::to_string(kPlaneBytes) + " bytes", plane_start);
    }
    return s.error();
  }
  pos_ = r.bit_pos();
  ++planes_;
  if (settings_.observer) settings_.observer->fba_plane(plane_);
  return true;
}

Status DecoderImpl::check_marker(BitReader& r, const char* where) {
  const int64_t at = r.bit_pos();
  // A '0' marker is an error in strict mode only: [M] choice 8 in fba_syntax.h.
  if (!r.get_bit() && !r.failed())
    return tolerate("marker-bit", ErrorKind::kSyntax, std::string("marker bit is 0 in ") + where,
                    at);
  return {};
}

// fba_object_plane() = header + data (spec §6.2).
Status DecoderImpl::parse_fba_object_plane(BitReader& r, FapFrame& frame) {
  const int64_t start = r.bit_pos();
  const bool is_intra = r.get_bit();
  const uint32_t paramset = r.get_bits(2);
  if (r.failed()) return truncated(r, "a plane header");
  if (paramset & 2u) {
    return error(ErrorKind::kUnsupported,
                 "fba_paramset_mask has the BAP bit set: BAP (body animation) data is not "
                 "supported",
                 start + 1);
  }
  if (paramset == 0) {
    return error(ErrorKind::kSyntax, "fba_paramset_mask is 0 (neither FAPs nor BAPs)", start + 1);
  }
  if (!is_intra && !have_intra_) {
    return error(ErrorKind::kSyntax, "a predictive plane comes before any intra plane", start);
  }
  have_time_code_ = false;
  plane_.intra = is_intra;
  if (is_intra) {
    if (Status s = parse_frame_rate_and_time_code(r); !s) return s;
  }
  int64_t skip = 0;
  if (Status s = parse_skip_frames(r, skip); !s) return s;

  frame = FapFrame{};
  if (is_intra) {
    if (Status s = parse_intra_plane_data(r); !s) return s;
  }
  if (Status s = decode_segments(r, is_intra, frame); !s) return s;
  if (settings_.interpolate && any_interpolate_) fill_interpolated(frame);
  if (settings_.fill_absent_pairs) {
    // What the reference decoders do after every frame (fba_syntax.h choice 13).
    InterpolationSettings lr;
    lr.fill_absent = true;
    lr.inner_outer_lips = false;
    interpolate_faps(frame, lr);
  }

  // Timing: PTS = time code, else NEXT_PTS (spec §6.2).
  const int64_t number = next_frame_;
  if (have_time_code_) {
    time_base_s_ = time_code_s_;
    time_base_frame_ = number;
  }
  frame.frame_number = number;
  frame.time_s = time_base_s_ + static_cast<double>(number - time_base_frame_) / rate_;
  next_frame_ = number + skip + 1;
  return {};
}

// is_frame_rate .. time_code_seconds (spec §6.2), intra planes only.
Status DecoderImpl::parse_frame_rate_and_time_code(BitReader& r) {
  const int64_t at = r.bit_pos();
  if (r.get_bit()) {
    const uint32_t frame_rate = r.get_bits(8);
    const uint32_t seconds = r.get_bits(4);
    const bool offset = r.get_bit();
    if (r.failed()) return truncated(r, "the frame rate");
    // frequency_offset: multiply by 1000/1001 in floating point (the reference decoder's
    // integer 1000/1001 is 0, spec §6.2).
    double rate = (frame_rate + seconds / 16.0) * (offset ? 1000.0 / 1001.0 : 1.0);
    plane_.has_frame_rate = true;
    plane_.fps = rate;
    if (rate <= 0) {
      if (Status s =
              tolerate("frame-rate-0", ErrorKind::kOutOfRange, "frame rate 0; using 30 fps", at);
          !s)
        return s;
      rate = kDefaultFrameRate;
    }
    if (rate != rate_) {
      // Re-base the clock so frames already timed keep their times.
      time_base_s_ += static_cast<double>(next_frame_ - time_base_frame_) / rate_;
      time_base_frame_ = next_frame_;
      rate_ = rate;
    }
  }
  if (r.get_bit()) {
    const int64_t tc_at = r.bit_pos();
    const uint32_t hours = r.get_bits(5);
    const uint32_t minutes = r.get_bits(6);
    if (Status s = check_marker(r, "the time code"); !s) return s;
    const uint32_t seconds = r.get_bits(6);
    if (r.failed()) return truncated(r, "the time code");
    if (minutes > 59 || seconds > 59) {
      if (Status s = tolerate("time-code-range", ErrorKind::kOutOfRange,
                              "time code minutes or seconds above 59", tc_at);
          !s)
        return s;
    }
    have_time_code_ = true;
    plane_.has_time_code = true;
    time_code_s_ = 3600.0 * hours + 60.0 * minutes + seconds;
  }
  if (r.failed()) return truncated(r, "a plane header");
  return {};
}

// skip_frames, number_of_frames_to_skip (spec §6.2). Relies on [M] choice 2 in
// fba_syntax.h: the count is of frames skipped after this one.
Status DecoderImpl::parse_skip_frames(BitReader& r, int64_t& skip) {
  skip = 0;
  const int64_t at = r.bit_pos();
  if (r.get_bit()) {
    uint32_t v = 0;
    do {
      v = r.get_bits(4);
      skip += v;
      if (skip > settings_.max_skip_frames) {
        return error(ErrorKind::kLimitExceeded,
                     "number_of_frames_to_skip above max_skip_frames (" +
                         std::to_string(settings_.max_skip_frames) + ")",
                     at);
      }
    } while (v == 15 && !r.failed());
  }
  if (r.failed()) return truncated(r, "skip_frames");
  return {};
}

// fba_object_plane_data() up to decode_ifap (spec §6.2, §6.3), intra planes.
Status DecoderImpl::parse_intra_plane_data(BitReader& r) {
  fap_quant_ = static_cast<int>(r.get_bits(5));
  for (int g = 0; g < fapu::kNumGroups; ++g) {
    if (Status s = check_marker(r, "a group mask"); !s) return s;
    const uint32_t type = r.get_bits(2);
    plane_.mask_type[static_cast<size_t>(g)] = static_cast<uint8_t>(type);
    for (int fap = kGroupFirst[g]; fap < kGroupFirst[g + 1]; ++fap) {
      FapMask m = FapMask::kAbsent;
      if (type == 3) {
        m = FapMask::kPresent;
      } else if (type == 1 || type == 2) {
        // Type 2's '0' = interpolate: [M] choice 6 in fba_syntax.h.
        if (r.get_bit())
          m = FapMask::kPresent;
        else if (type == 2)
          m = FapMask::kInterpolate;
      }
      mask_[static_cast<size_t>(fap - 1)] = m;
    }
  }
  plane_.fap_quant = fap_quant_;
  plane_.mask = mask_;
  any_interpolate_ = std::find(mask_.begin(), mask_.end(), FapMask::kInterpolate) != mask_.end();
  r.get_bit();  // fba_suggested_gender: no use in FapFrame (polarity [M])
  const int64_t coding_at = r.bit_pos();
  const bool dct = r.get_bit();  // 1 bit: relies on [M] choice 1 in fba_syntax.h
  if (r.failed()) return truncated(r, "an intra plane header");
  if (dct) {
    return error(ErrorKind::kUnsupported,
                 "fba_object_coding_type 1 (DCT coding) is not supported; only predictive "
                 "coding (0) is",
                 coding_at);
  }
  std::array<bool, 4> flags{};  // is_i_new_max, is_i_new_min, is_p_new_max, is_p_new_min
  for (bool& f : flags) f = r.get_bit();
  if (r.failed()) return truncated(r, "an intra plane header");
  if (Status s = parse_new_minmax(r, flags); !s) return s;
  have_intra_ = true;
  return {};
}

// decode_new_minmax (spec §6.3), then the ranges of the FAP 1/2 sub-fields.
Status DecoderImpl::parse_new_minmax(BitReader& r, const std::array<bool, 4>& flags) {
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
    const int s = slot_of_fap(fap);
    const fapu::FapInfo& info = fapu::fap(fap);
    ranges_.imax[s] = default_range(info.i_max, fap_quant_);
    ranges_.imin[s] = -default_range(info.i_max, fap_quant_);
    ranges_.pmax[s] = default_range(info.p_max, fap_quant_);
    ranges_.pmin[s] = -default_range(info.p_max, fap_quant_);
  }
  for (int f = 0; f < 4; ++f) {
    if (!flags[static_cast<size_t>(f)]) continue;
    for (int g = 1; g < fapu::kNumGroups; ++g) {
      for (int fap = kGroupFirst[g]; fap < kGroupFirst[g + 1]; ++fap) {
        if (((fap - kGroupFirst[g]) & 3) == 0) {
          if (Status st = check_marker(r, "decode_new_minmax"); !st) return st;
        }
        if (mask_[static_cast<size_t>(fap - 1)] != FapMask::kPresent) continue;
        const int32_t v = range_from_k(static_cast<int>(r.get_bits(5)), fap_quant_);
        const int s = slot_of_fap(fap);
        switch (f) {
          case 0:
            ranges_.imax[s] = v;
            break;
          case 1:
            ranges_.imin[s] = -v;
            break;
          case 2:
            ranges_.pmax[s] = v;
            break;
          default:
            ranges_.pmin[s] = -v;
            break;
        }
      }
    }
  }
  if (r.failed()) return truncated(r, "decode_new_minmax");
  for (int s = 0; s < 7; ++s) {
    const int32_t m = sub_field_max(s, fap_quant_);
    ranges_.imin[s] = 0;
    ranges_.imax[s] = m;
    ranges_.pmin[s] = -m;
    ranges_.pmax[s] = m;
  }
  models_.build(ranges_);
  return {};
}

// decode_ifap / decode_pfap (spec §6.4): up to three arithmetic-coded segments, each
// followed by the exact re-synchronisation of ArithDecoder::finish (spec §6.5).
Status DecoderImpl::decode_segments(BitReader& r, bool intra, FapFrame& frame) {
  frame.mask = mask_;
  auto code_slot = [&](int s) -> Status {
    const size_t i = static_cast<size_t>(s);
    ArithModel& model = intra ? models_.intra[i] : models_.pred[i];
    const int sym = ac_.decode(model, r);
    const int32_t lo = intra ? ranges_.imin[i] : ranges_.pmin[i];
    const int64_t level = static_cast<int64_t>(sym) + lo;
    const int64_t delta = dequantise(level, slot_step(s, fap_quant_));
    int64_t v = delta;
    if (!intra) {
      model.update(sym);
      v = prev_[i] + delta;
    }
    if (v > INT32_MAX || v < INT32_MIN) {
      return error(ErrorKind::kOutOfRange, "a decoded FAP value overflows 32 bits", r.bit_pos());
    }
    prev_[i] = v;
    return {};
  };
  auto end_segment = [&](const char* what) -> Status {
    if (!ac_.finish(r)) return truncated(r, what);
    return {};
  };
  auto select = [&](int s, int max, const char* name) -> Result<int32_t> {
    const int64_t v = prev_[static_cast<size_t>(s)];
    if (v < 0 || v > max) {
      return error(
          ErrorKind::kOutOfRange,
          std::string(name) + " " + std::to_string(v) + " is outside 0.." + std::to_string(max),
          r.bit_pos());
    }
    return static_cast<int32_t>(v);
  };
  auto level63 = [&](int s) {
    return static_cast<int32_t>(std::clamp<int64_t>(prev_[static_cast<size_t>(s)], 0, 63));
  };

  // A segment's look-ahead reads up to 14 bits past its flush bits; past the end of the
  // data they read as 0. A segment that really ends there decodes the same whatever those
  // bits are, but a segment cut short can decode other symbols that end exactly at the
  // cut (a FAP one quant step off, and no error). So near the end of the data a segment
  // that read past it is decoded again with ones there: the values and the end must agree
  // (every continuation lies between the two, and the decoded intervals are contiguous).
  auto segment = [&](const char* what, std::span<const int> slots, auto&& body) -> Status {
    // No segment of up to kNumSlots symbols reads more than this (<= 16 renormalisation
    // shifts per symbol, one stuffing bit per 22, the 16-bit register): far from the end
    // nothing is saved.
    constexpr int64_t kNear = 20 * (kNumSlots + 2);
    const bool near_end = r.bits_left() < kNear;
    const BitReader start = r;
    const std::array<int64_t, kNumSlots> prev_start = prev_;
    if (near_end && !intra) {  // the predictive models adapt: keep those of `slots`
      saved_models_.clear();
      for (int slot : slots) {
        const std::span<int32_t> c = models_.pred_counts(slot);
        saved_models_.insert(saved_models_.end(), c.begin(), c.end());
      }
    }
    ac_.set_past_end_bit(false);
    if (Status st = body(); !st) return st;
    if (!ac_.read_past_end()) return {};
    auto cut = [&]() -> Status {
      if (!eof_) {
        return error(ErrorKind::kLimitExceeded,
                     "a plane is longer than " + std::to_string(kPlaneBytes) + " bytes",
                     plane_.bit);
      }
      return error(ErrorKind::kTruncated,
                   std::string("the stream ends inside ") + what +
                       " (its last values depend on bits past the end of the data)",
                   r.bit_pos());
    };
    if (!near_end) return cut();  // cannot happen (see kNear); never guess
    const int64_t end_zeros = r.bit_pos();
    const std::array<int64_t, kNumSlots> prev_zeros = prev_;
    r = start;
    prev_ = prev_start;
    if (!intra) {
      auto from = saved_models_.begin();
      for (int slot : slots) {
        const std::span<int32_t> c = models_.pred_counts(slot);
        std::copy(from, from + static_cast<std::ptrdiff_t>(c.size()), c.begin());
        from += static_cast<std::ptrdiff_t>(c.size());
      }
    }
    ac_.set_past_end_bit(true);
    const Status again = body();
    ac_.set_past_end_bit(false);
    if (!again || r.bit_pos() != end_zeros || prev_ != prev_zeros) return cut();
    return {};
  };

  if (mask_[0] == FapMask::kPresent) {
    constexpr std::array<int, 3> kSlots{kSlotVisemeSelect1, kSlotVisemeSelect2, kSlotVisemeBlend};
    if (Status st = segment("the viseme segment", kSlots,
                            [&]() -> Status {
                              ac_.reset(r);
                              for (int s : kSlots)
                                if (Status e = code_slot(s); !e) return e;
                              return end_segment("the viseme segment");
                            });
        !st)
      return st;
    frame.viseme.def = r.get_bit();
    if (r.failed()) return truncated(r, "viseme_def");
    Result<int32_t> s1 = select(kSlotVisemeSelect1, kVisemeSelectMax, "viseme_select1");
    if (!s1) return s1.error();
    Result<int32_t> s2 = select(kSlotVisemeSelect2, kVisemeSelectMax, "viseme_select2");
    if (!s2) return s2.error();
    frame.viseme.select1 = *s1;
    frame.viseme.select2 = *s2;
    frame.viseme.blend = level63(kSlotVisemeBlend);
  }
  if (mask_[1] == FapMask::kPresent) {
    constexpr std::array<int, 4> kSlots{kSlotExprSelect1, kSlotExprIntensity1, kSlotExprSelect2,
                                        kSlotExprIntensity2};
    if (Status st = segment("the expression segment", kSlots,
                            [&]() -> Status {
                              ac_.reset(r);
                              for (int s : kSlots)
                                if (Status e = code_slot(s); !e) return e;
                              return end_segment("the expression segment");
                            });
        !st)
      return st;
    frame.expression.init_face = r.get_bit();
    frame.expression.def = r.get_bit();
    if (r.failed()) return truncated(r, "init_face/expression_def");
    Result<int32_t> s1 = select(kSlotExprSelect1, kExpressionSelectMax, "expression_select1");
    if (!s1) return s1.error();
    Result<int32_t> s2 = select(kSlotExprSelect2, kExpressionSelectMax, "expression_select2");
    if (!s2) return s2.error();
    frame.expression.select1 = *s1;
    frame.expression.select2 = *s2;
    frame.expression.intensity1 = level63(kSlotExprIntensity1);
    frame.expression.intensity2 = level63(kSlotExprIntensity2);
  }
  std::array<int, kNumSlots> fap_slots{};
  size_t n_fap_slots = 0;
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap)
    if (mask_[static_cast<size_t>(fap - 1)] == FapMask::kPresent)
      fap_slots[n_fap_slots++] = slot_of_fap(fap);
  return segment("the FAP segment", std::span<const int>(fap_slots.data(), n_fap_slots),
                 [&]() -> Status {
                   ac_.reset(r);
                   for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
                     if (mask_[static_cast<size_t>(fap - 1)] != FapMask::kPresent) continue;
                     if (Status st = code_slot(slot_of_fap(fap)); !st) return st;
                     frame.value[static_cast<size_t>(fap - 1)] =
                         static_cast<int32_t>(prev_[static_cast<size_t>(slot_of_fap(fap))]);
                   }
                   return end_segment("the FAP segment");
                 });
}

}  // namespace

Result<std::unique_ptr<FbaDecoder>> FbaDecoder::create(InputSource& source,
                                                       const FbaDecoderSettings& settings) {
  auto d = std::make_unique<DecoderImpl>(source, settings);
  if (Status s = d->open(); !s) return s.error();
  return std::unique_ptr<FbaDecoder>(std::move(d));
}

}  // namespace m4face::codec
