// Bit reader/writer and the adaptive arithmetic coder (spec §6.5) on their own.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "m4face/codec/arith.h"
#include "m4face/codec/bit_reader.h"

namespace m4face::codec {
namespace {

TEST(BitReader, ReadsMsbFirstAndNeverPastTheEnd) {
  const std::vector<uint8_t> bytes = {0xA5, 0x0F};
  BitReader r(bytes, 80);
  EXPECT_EQ(r.bit_pos(), 80);
  EXPECT_EQ(r.get_bits(3), 0b101u);
  EXPECT_EQ(r.peek_bits(5), 0b00101u);
  EXPECT_EQ(r.get_bits(9), 0b001010000u);
  EXPECT_FALSE(r.failed());
  EXPECT_EQ(r.bits_left(), 4);
  EXPECT_EQ(r.peek_bits(8), 0xF0u);  // zeros past the end, no failure
  EXPECT_FALSE(r.failed());
  EXPECT_EQ(r.get_bits(5), 0u);  // past the end
  EXPECT_TRUE(r.failed());
  EXPECT_EQ(r.get_bits(1), 0u);  // sticky
  EXPECT_TRUE(r.failed());
  EXPECT_EQ(r.bit_pos(), 96);

  BitReader s(bytes);
  s.seek(9);
  EXPECT_EQ(s.get_bits(3), 0b000u);
  s.seek(17);
  EXPECT_TRUE(s.failed());
}

TEST(BitWriter, RoundTripsWithTheReader) {
  std::mt19937 rng(3);
  BitWriter w;
  std::vector<std::pair<uint32_t, int>> items;
  for (int i = 0; i < 1000; ++i) {
    const int n = static_cast<int>(rng() % 33);
    const uint32_t v =
        n == 32 ? static_cast<uint32_t>(rng()) : static_cast<uint32_t>(rng()) & ((1u << n) - 1);
    items.emplace_back(v, n);
    w.put_bits(v, n);
  }
  while (!w.byte_aligned()) w.put_bit(false);
  BitReader r(w.bytes());
  for (auto [v, n] : items) ASSERT_EQ(r.get_bits(n), v);
  EXPECT_FALSE(r.failed());
}

struct Segment {
  int n;
  std::vector<int> symbols;
};

// Encodes segments with raw marker bits between them, as the FBA planes do, then decodes
// them: symbols equal, and finish() lands exactly on each raw marker.
void round_trip(const std::vector<Segment>& segments, bool adapt) {
  BitWriter w;
  ArithEncoder enc;
  std::vector<int32_t> store_e(4000), store_d(4000);
  for (const Segment& seg : segments) {
    ArithModel m;
    m.bind(store_e.data(), seg.n);
    enc.reset();
    for (int s : seg.symbols) {
      enc.encode(s, m, w);
      if (adapt) m.update(s);
    }
    enc.flush(w);
    w.put_bits(0b101, 3);
  }
  w.put_bits(0x000001B1, 32);
  while (!w.byte_aligned()) w.put_bit(false);
  BitReader r(w.bytes());
  ArithDecoder dec;
  for (const Segment& seg : segments) {
    ArithModel m;
    m.bind(store_d.data(), seg.n);
    dec.reset(r);
    for (int s : seg.symbols) {
      ASSERT_EQ(dec.decode(m, r), s);
      if (adapt) m.update(s);
    }
    ASSERT_TRUE(dec.finish(r));
    ASSERT_EQ(r.get_bits(3), 0b101u);
  }
  EXPECT_EQ(r.get_bits(32), 0x000001B1u);
  EXPECT_FALSE(r.failed());
}

TEST(Arith, RandomSegmentsRoundTrip) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Segment> segs;
    for (int k = 0; k < 3; ++k) {
      Segment s{1 + static_cast<int>(rng() % 3721), {}};
      const int count = static_cast<int>(rng() % 70);
      for (int i = 0; i < count; ++i) s.symbols.push_back(static_cast<int>(rng() % s.n));
      segs.push_back(s);
    }
    round_trip(segs, trial % 2 == 0);
  }
}

// The last symbol owns the bottom of the interval, so once the adaptive model is skewed
// towards it, coding it again and again emits long runs of zeros: this exercises the stuffing bit
// and the re-sync across stuffing bits inside the 14-bit look-ahead.
TEST(Arith, StuffingAfter22Zeros) {
  for (int count : {10, 100, 1000, 20000}) {
    Segment s{64, std::vector<int>(static_cast<size_t>(count), 63)};
    round_trip({s, s}, true);
    BitWriter w;
    ArithEncoder enc;
    std::vector<int32_t> store(65);
    ArithModel m;
    m.bind(store.data(), 64);
    enc.reset();
    for (int i = 0; i < count; ++i) {
      enc.encode(63, m, w);
      m.update(63);
    }
    enc.flush(w);
    while (!w.byte_aligned()) w.put_bit(true);
    BitReader r(w.bytes());
    int run = 0, longest = 0;
    while (r.bits_left() > 0) {
      run = r.get_bit() ? 0 : run + 1;
      longest = std::max(longest, run);
    }
    EXPECT_LE(longest, kArithMaxZeroRun) << count;
    if (count >= 1000) {
      EXPECT_EQ(longest, kArithMaxZeroRun) << "no stuffing exercised";
    }
  }
}

TEST(ArithModel, HalvesAtMaxFrequency) {
  std::vector<int32_t> store(4);
  ArithModel m;
  m.bind(store.data(), 3);
  EXPECT_EQ(store, (std::vector<int32_t>{3, 2, 1, 0}));
  m.update(1);
  EXPECT_EQ(store, (std::vector<int32_t>{4, 3, 1, 0}));
  while (m.cumul()[0] < kArithMaxFrequency) m.update(2);
  // freq = {1, 2, 16380}: halving gives {1, 1, 8190}, then symbol 0 counts once more.
  m.update(0);
  EXPECT_EQ(store, (std::vector<int32_t>{8193, 8191, 8190, 0}));
}

TEST(Arith, SymbolSearchMatchesTheReference) {
  std::mt19937 rng(21);
  std::vector<int32_t> store(3722);
  for (int trial = 0; trial < 300; ++trial) {
    ArithModel m;
    const int n = 1 + static_cast<int>(rng() % (trial % 3 == 0 ? 4 : 3721));
    m.bind(store.data(), n);
    const int updates = static_cast<int>(rng() % 20000);
    for (int u = 0; u < updates; ++u)
      m.update(static_cast<int>(rng() % static_cast<unsigned>(n)) / (1 + u % 3));
    for (int q = 0; q < 200; ++q) {
      const int64_t cum = static_cast<int64_t>(rng() % static_cast<unsigned>(m.cumul()[0] + 4)) - 2;
      ASSERT_EQ(arith_find_symbol(m.cumul(), n, cum),
                arith_find_symbol_reference(m.cumul(), n, cum))
          << "n " << n << " cum " << cum;
    }
  }
}

TEST(Arith, DecoderIsSafeOnGarbage) {
  std::mt19937 rng(5);
  std::vector<int32_t> store(100);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> bytes(static_cast<size_t>(rng() % 16));
    for (auto& b : bytes) b = static_cast<uint8_t>(rng());
    BitReader r(bytes);
    ArithDecoder d;
    ArithModel m;
    m.bind(store.data(), 1 + static_cast<int>(rng() % 99));
    d.reset(r);
    for (int i = 0; i < 50; ++i) {
      const int s = d.decode(m, r);
      ASSERT_GE(s, 0);
      ASSERT_LT(s, m.size());
      m.update(s);
    }
    d.finish(r);
  }
}

}  // namespace
}  // namespace m4face::codec
