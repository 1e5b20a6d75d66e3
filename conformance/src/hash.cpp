#include "m4face/conformance/hash.h"

#include <algorithm>
#include <cctype>

#include <zlib.h>

#include <nettle/md5.h>

namespace m4face::conformance {
namespace {

struct Writer {
  FrameRecord& out;
  size_t pos = 0;
  void u8(uint32_t v) { out[pos++] = static_cast<uint8_t>(v); }
  void i32(int32_t v) {
    const uint32_t u = static_cast<uint32_t>(v);
    for (int b = 0; b < 4; ++b) u8(u >> (8 * b));
  }
  void i64(int64_t v) {
    const uint64_t u = static_cast<uint64_t>(v);
    for (int b = 0; b < 8; ++b) u8(static_cast<uint32_t>(u >> (8 * b)));
  }
};

}  // namespace

FrameRecord frame_record(const codec::FapFrame& f) {
  FrameRecord r{};
  Writer w{r};
  w.i64(f.frame_number);
  for (codec::FapMask m : f.mask) w.u8(static_cast<uint32_t>(m));
  const bool v = f.has(1), e = f.has(2);
  w.i32(v ? f.viseme.select1 : 0);
  w.i32(v ? f.viseme.select2 : 0);
  w.i32(v ? f.viseme.blend : 0);
  w.u8(v && f.viseme.def);
  w.i32(e ? f.expression.select1 : 0);
  w.i32(e ? f.expression.intensity1 : 0);
  w.i32(e ? f.expression.select2 : 0);
  w.i32(e ? f.expression.intensity2 : 0);
  w.u8(e && f.expression.init_face);
  w.u8(e && f.expression.def);
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap) w.i32(f.has(fap) ? f.get(fap) : 0);
  return r;
}

uint32_t crc32(std::span<const uint8_t> bytes) {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  const uint8_t* p = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {  // zlib takes uInt lengths
    const uInt n = static_cast<uInt>(std::min<size_t>(left, 1u << 30));
    crc = ::crc32(crc, p, n);
    p += n;
    left -= n;
  }
  return static_cast<uint32_t>(crc);
}

struct Md5::Impl {
  md5_ctx ctx;
};

Md5::Md5() : impl_(std::make_unique<Impl>()) {
  md5_init(&impl_->ctx);
}

Md5::~Md5() = default;

void Md5::update(std::span<const uint8_t> bytes) {
  md5_update(&impl_->ctx, bytes.size(), bytes.data());
}

std::string Md5::hex() {
  uint8_t d[MD5_DIGEST_SIZE];
  md5_digest(&impl_->ctx, sizeof d, d);
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (uint8_t b : d) {
    s += digits[b >> 4];
    s += digits[b & 15];
  }
  return s;
}

bool is_md5_hex(std::string_view s) {
  if (s.size() != 32) return false;
  for (char c : s)
    if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

}  // namespace m4face::conformance
