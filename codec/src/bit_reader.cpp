#include "m4face/codec/bit_reader.h"

namespace m4face::codec {

uint32_t BitReader::get_bits(int n) {
  if (n <= 0) return 0;
  if (failed_ || bits_left() < n) {
    failed_ = true;
    pos_ = static_cast<int64_t>(data_.size()) * 8;
    return 0;
  }
  uint32_t v = peek_bits(n);
  pos_ += n;
  return v;
}

uint32_t BitReader::peek_bits(int n) const {
  uint32_t v = 0;
  const int64_t size_bits = static_cast<int64_t>(data_.size()) * 8;
  for (int i = 0; i < n; ++i) {
    const int64_t p = pos_ + i;
    uint32_t b = 0;
    if (p < size_bits) b = (data_[static_cast<size_t>(p >> 3)] >> (7 - (p & 7))) & 1u;
    v = (v << 1) | b;
  }
  return v;
}

void BitReader::seek(int64_t abs_bit) {
  const int64_t rel = abs_bit - base_bit_;
  if (rel < 0 || rel > static_cast<int64_t>(data_.size()) * 8) {
    failed_ = true;
    pos_ = static_cast<int64_t>(data_.size()) * 8;
    return;
  }
  pos_ = rel;
}

void BitWriter::put_bits(uint32_t value, int n) {
  for (int i = n - 1; i >= 0; --i) {
    acc_ = (acc_ << 1) | ((value >> i) & 1u);
    if (++nbits_ == 8) {
      bytes_.push_back(static_cast<uint8_t>(acc_));
      acc_ = 0;
      nbits_ = 0;
    }
  }
}

}  // namespace m4face::codec
