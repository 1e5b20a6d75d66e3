// Bit-level reading and writing for the binary FBA bitstream (spec §6), MSB first.
//
// BitReader is a small value type over a byte span it does not own (dav1d getbits style):
// it never reads past the span; a read past the end sets a sticky failed() flag and
// returns 0, so callers check once per syntax structure and report bit_pos(). Safe on
// untrusted input. BitWriter owns a growing byte vector.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace m4face::codec {

class BitReader {
 public:
  BitReader() = default;
  // `data` must outlive the reader. `base_bit` is the absolute bit offset of data[0] in
  // the whole stream, so bit_pos() and errors are stream offsets even for a window.
  explicit BitReader(std::span<const uint8_t> data, int64_t base_bit = 0)
      : data_(data), base_bit_(base_bit) {}

  // Reads n bits (0..32), MSB first. Past the end: sets failed() and returns 0.
  uint32_t get_bits(int n);
  bool get_bit() { return get_bits(1) != 0; }
  // The next n bits (0..32) without consuming them; bits past the end read as 0 and do
  // not set failed().
  uint32_t peek_bits(int n) const;

  bool failed() const { return failed_; }
  // Absolute bit position of the next bit to read.
  int64_t bit_pos() const { return base_bit_ + pos_; }
  int64_t end_bit() const { return base_bit_ + static_cast<int64_t>(data_.size()) * 8; }
  int64_t bits_left() const { return static_cast<int64_t>(data_.size()) * 8 - pos_; }
  bool byte_aligned() const { return (pos_ & 7) == 0; }
  // Moves to an absolute bit position inside [base_bit, end_bit]; outside sets failed().
  void seek(int64_t abs_bit);

 private:
  std::span<const uint8_t> data_;
  int64_t base_bit_ = 0;
  int64_t pos_ = 0;  // relative to data_[0]
  bool failed_ = false;
};

class BitWriter {
 public:
  // Appends the low n bits (0..32) of value, MSB first.
  void put_bits(uint32_t value, int n);
  void put_bit(bool b) { put_bits(b ? 1u : 0u, 1); }
  int64_t bit_pos() const { return static_cast<int64_t>(bytes_.size()) * 8 + nbits_; }
  bool byte_aligned() const { return nbits_ == 0; }
  // Whole bytes written so far (a partial last byte is not included).
  const std::vector<uint8_t>& bytes() const { return bytes_; }
  // Removes the whole bytes written so far (after they were sent on); keeps the partial byte.
  void drop_whole_bytes() { bytes_.clear(); }

 private:
  std::vector<uint8_t> bytes_;
  uint32_t acc_ = 0;  // the partial byte, nbits_ bits in its low end
  int nbits_ = 0;
};

}  // namespace m4face::codec
