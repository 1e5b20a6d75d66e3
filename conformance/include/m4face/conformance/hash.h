// The decoded frames' canonical serialisation, and the MD5 and CRC-32 over it that
// `m4face check --hash`, `--verify` and `--framecrc` print (conformance/README.md "Frame
// hashes" documents the layout). MD5 is Nettle's md5, CRC-32 zlib's crc32.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "m4face/codec/fap_frame.h"

namespace m4face::conformance {

// One frame as 371 bytes, all integers little-endian:
//   0    int64   frame_number
//   8    68 x u8 mask of FAPs 1..68: 0 absent, 1 present, 2 interpolate
//   76   3 x i32 viseme select1, select2, blend   (0 unless FAP 1 is present)
//   88   u8      viseme_def                       (0 unless FAP 1 is present)
//   89   4 x i32 expression select1, intensity1, select2, intensity2 (0 unless FAP 2)
//   105  u8      init_face, 106 u8 expression_def (0 unless FAP 2 is present)
//   107  66 x i32 values of FAPs 3..68            (0 unless the FAP is present)
// time_s is not part of it (it follows from the frame rate and any time codes).
inline constexpr size_t kFrameRecordBytes = 371;
using FrameRecord = std::array<uint8_t, kFrameRecordBytes>;
FrameRecord frame_record(const codec::FapFrame& frame);

// CRC-32 (ISO-HDLC, as zlib's crc32 and `ffmpeg -f hash -hash crc32`) of `bytes`.
uint32_t crc32(std::span<const uint8_t> bytes);

// Incremental MD5 (RFC 1321). Lower-case hex of the 16-byte digest.
class Md5 {
 public:
  Md5();
  ~Md5();
  Md5(const Md5&) = delete;
  Md5& operator=(const Md5&) = delete;
  void update(std::span<const uint8_t> bytes);
  std::string hex();  // finishes; update() must not be called after it

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// True for 32 hex digits (either case).
bool is_md5_hex(std::string_view s);

}  // namespace m4face::conformance
