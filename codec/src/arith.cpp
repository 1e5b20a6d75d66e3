// Spec §6.5. The model, encoder and decoder follow the reference pseudo-code line by line;
// only the segment re-synchronisation differs (exact position tracking, see finish()).
#include "m4face/codec/arith.h"

#include <algorithm>

namespace m4face::codec {

int arith_find_symbol(const int32_t* cumul, int n, int64_t cum) {
  // cumul is descending, so "cumul[s] > cum" holds on a prefix of 1..n-1.
  const int32_t* first = cumul + 1;
  const int32_t* last = cumul + (n > 1 ? n : 1);
  return 1 + static_cast<int>(
                 std::partition_point(first, last, [cum](int32_t c) { return c > cum; }) - first);
}

int arith_find_symbol_reference(const int32_t* cumul, int n, int64_t cum) {
  int s = 1;
  while (s < n && cumul[s] > cum) ++s;
  return s;
}

void ArithModel::reset() {
  for (int j = 0; j <= n_; ++j) cumul_[j] = n_ - j;
}

void ArithModel::update(int symbol) {
  if (cumul_[0] == kArithMaxFrequency) {
    int32_t cum = 0;
    int32_t old_next = 0;  // the old cumul_[i + 1], already overwritten when i is reached
    for (int i = n_ - 1; i >= 0; --i) {
      const int32_t old = cumul_[i];
      cum += (old - old_next + 1) / 2;
      old_next = old;
      cumul_[i] = cum;
    }
    cumul_[n_] = 0;
  }
  for (int i = 0; i <= symbol; ++i) ++cumul_[i];
}

void ArithEncoder::reset() {
  low_ = 0;
  high_ = kArithTop;
  opposite_ = 0;
  zero_run_ = 0;
}

void ArithEncoder::put_stuffed(bool bit, BitWriter& out) {
  if (zero_run_ == kArithMaxZeroRun) {
    out.put_bit(true);
    zero_run_ = 0;
  }
  out.put_bit(bit);
  zero_run_ = bit ? 0 : zero_run_ + 1;
}

void ArithEncoder::output(bool bit, BitWriter& out) {
  put_stuffed(bit, out);
  for (; opposite_ > 0; --opposite_) put_stuffed(!bit, out);
}

void ArithEncoder::encode(int symbol, const ArithModel& model, BitWriter& out) {
  const int32_t* cumul = model.cumul();
  const int64_t len = static_cast<int64_t>(high_) - low_ + 1;
  high_ = static_cast<int32_t>(low_ - 1 + len * cumul[symbol] / cumul[0]);
  low_ = static_cast<int32_t>(low_ + len * cumul[symbol + 1] / cumul[0]);
  for (;;) {
    if (high_ < kArithQ2) {
      output(false, out);
    } else if (low_ >= kArithQ2) {
      output(true, out);
      low_ -= kArithQ2;
      high_ -= kArithQ2;
    } else if (low_ >= kArithQ1 && high_ < kArithQ3) {
      ++opposite_;
      low_ -= kArithQ1;
      high_ -= kArithQ1;
    } else {
      break;
    }
    low_ = 2 * low_;
    high_ = 2 * high_ + 1;
  }
}

void ArithEncoder::flush(BitWriter& out) {
  ++opposite_;
  output(low_ >= kArithQ1, out);
  reset();
}

bool ArithDecoder::raw_bit(BitReader& in) {
  if (in.bits_left() > 0) return in.get_bit();
  ++virtual_bits_;
  return past_end_bit_;
}

bool ArithDecoder::bit_in(BitReader& in) {
  bool b = raw_bit(in);
  if (zero_run_ == kArithMaxZeroRun) {
    // The bit just read is the stuffing '1'; a '0' here is tolerated as the reference
    // decoder does (it only follows from corrupt data, which later checks catch).
    b = raw_bit(in);
    zero_run_ = b ? 0 : 1;
  } else {
    zero_run_ = b ? 0 : zero_run_ + 1;
  }
  after_[static_cast<size_t>(payload_bits_ % 32)] = in.bit_pos() + virtual_bits_;
  ++payload_bits_;
  return b;
}

void ArithDecoder::reset(BitReader& in) {
  zero_run_ = 0;
  code_ = 0;
  low_ = 0;
  high_ = kArithTop;
  payload_bits_ = 0;
  virtual_bits_ = 0;
  for (int i = 0; i < 16; ++i) code_ = 2 * code_ + (bit_in(in) ? 1 : 0);
}

int ArithDecoder::decode(const ArithModel& model, BitReader& in) {
  const int32_t* cumul = model.cumul();
  const int n = model.size();
  const int64_t len = static_cast<int64_t>(high_) - low_ + 1;
  const int64_t cum = ((static_cast<int64_t>(code_) - low_ + 1) * cumul[0] - 1) / len;
  const int s = arith_find_symbol(cumul, n, cum);
  high_ = static_cast<int32_t>(low_ - 1 + len * cumul[s - 1] / cumul[0]);
  low_ = static_cast<int32_t>(low_ + len * cumul[s] / cumul[0]);
  for (;;) {
    if (high_ < kArithQ2) {
    } else if (low_ >= kArithQ2) {
      code_ -= kArithQ2;
      low_ -= kArithQ2;
      high_ -= kArithQ2;
    } else if (low_ >= kArithQ1 && high_ < kArithQ3) {
      code_ -= kArithQ1;
      low_ -= kArithQ1;
      high_ -= kArithQ1;
    } else {
      break;
    }
    low_ = 2 * low_;
    high_ = 2 * high_ + 1;
    code_ = 2 * code_ + (bit_in(in) ? 1 : 0);
  }
  return s - 1;
}

bool ArithDecoder::finish(BitReader& in) {
  // The encoder wrote (renormalisation shifts + 2) payload bits; the decoder has read
  // 16 + shifts. So the segment ends right after payload bit number (read - 14).
  const int64_t end = after_[static_cast<size_t>((payload_bits_ - 15) % 32)];
  if (end > in.end_bit()) return false;
  in.seek(end);
  return !in.failed();
}

}  // namespace m4face::codec
