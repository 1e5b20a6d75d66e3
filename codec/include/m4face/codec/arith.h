// The adaptive binary arithmetic coder of the FBA bitstream's predictive mode (spec §6.5:
// an H.263 Annex E-style syntax-based arithmetic coder with adaptive models, from the
// MPEG-4 reference FBA codec [V-com], [V-dec], [V-enc], [V-buf]).
//
// A segment is: ArithDecoder::reset, symbols, ArithDecoder::finish (the encoder's
// ArithEncoder::reset, symbols, flush). Inside a segment a '1' is stuffed after 22
// consecutive zeros so that coded data cannot emulate a start code.
#pragma once

#include <array>
#include <cstdint>

#include "m4face/codec/bit_reader.h"

namespace m4face::codec {

inline constexpr int32_t kArithTop = 65535;
inline constexpr int32_t kArithQ1 = 16384;
inline constexpr int32_t kArithQ2 = 32768;
inline constexpr int32_t kArithQ3 = 49152;
inline constexpr int32_t kArithMaxFrequency = 16383;
inline constexpr int kArithMaxZeroRun = 22;

// An adaptive frequency model over symbols 0..n-1: cumul[0..n] is descending, cumul[0]
// is the total and cumul[n] = 0; symbol s owns [cumul[s+1], cumul[s]). It does not own
// its storage (n + 1 int32_t, kept by the codec in one arena so frames allocate nothing).
class ArithModel {
 public:
  ArithModel() = default;
  // Binds to `storage` (n + 1 entries, n >= 1) and resets to uniform.
  void bind(int32_t* storage, int n) {
    cumul_ = storage;
    n_ = n;
    reset();
  }
  // Uniform: freq[j] = 1, cumul[j] = n - j.
  void reset();
  // After coding `symbol`: halve all frequencies when the total reached
  // kArithMaxFrequency, then count the symbol once more.
  void update(int symbol);
  int size() const { return n_; }
  const int32_t* cumul() const { return cumul_; }

 private:
  int32_t* cumul_ = nullptr;
  int n_ = 0;
};

// The symbol search of ArithDecoder::decode over a model's cumul[0..n]: the smallest s in
// 1..n-1 with cumul[s] <= cum, else n (the decoded symbol is s - 1). The binary search is
// what the decoder uses; the linear scan is the reference pseudo-code (spec §6.5), kept
// and tested against it on random models.
int arith_find_symbol(const int32_t* cumul, int n, int64_t cum);
int arith_find_symbol_reference(const int32_t* cumul, int n, int64_t cum);

class ArithEncoder {
 public:
  // Starts a segment.
  void reset();
  // Codes `symbol` (0 <= symbol < model.size(), checked by the caller).
  void encode(int symbol, const ArithModel& model, BitWriter& out);
  // Ends the segment: two more bits (plus pending follow bits) so that any continuation
  // decodes the same symbols.
  void flush(BitWriter& out);

 private:
  void output(bool bit, BitWriter& out);
  void put_stuffed(bool bit, BitWriter& out);
  int32_t low_ = 0, high_ = kArithTop;
  int32_t opposite_ = 0;
  int zero_run_ = 0;
};

class ArithDecoder {
 public:
  // Starts a segment at the reader's position: reads the 16-bit code register. Bits past
  // the end of the reader's data read as 0, or as set_past_end_bit() says (the look-ahead
  // may run past the last segment).
  void reset(BitReader& in);
  // Decodes one symbol of `model`. Safe on any input: the result is in 0..size-1.
  int decode(const ArithModel& model, BitReader& in);
  // Ends the segment: moves `in` to the exact bit after the encoder's flush bits, found by
  // tracking the stream position of every payload bit read (not a fixed rewind: stuffing
  // bits inside the look-ahead are accounted for). Returns false when that position is
  // past the end of the reader's data (a truncated segment).
  bool finish(BitReader& in);
  // The value look-ahead bits past the end of the data read as (0 by default). A segment
  // that really ends at the end of the data decodes the same whatever follows it (the
  // flush bits select a sub-interval of the last symbol's), so a caller that sees
  // read_past_end() can decode the segment again with ones: different symbols mean the
  // data is cut inside the segment.
  void set_past_end_bit(bool one) { past_end_bit_ = one; }
  // Whether the current segment (since reset) read a bit past the end of the data.
  bool read_past_end() const { return virtual_bits_ > 0; }

 private:
  bool raw_bit(BitReader& in);
  bool bit_in(BitReader& in);
  int32_t low_ = 0, high_ = kArithTop, code_ = 0;
  int zero_run_ = 0;
  int64_t payload_bits_ = 0;
  int64_t virtual_bits_ = 0;   // look-ahead bits past the end of the data
  bool past_end_bit_ = false;  // what they read as
  // Stream bit position after payload bit k is kept at after_[k % 32]; the look-ahead
  // is 14 bits, so 32 entries are plenty.
  std::array<int64_t, 32> after_{};
};

}  // namespace m4face::codec
