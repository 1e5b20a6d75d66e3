// m4face check STREAM [--verify MD5] [--hash] [--framecrc] [--json]: stream and
// bitstream conformance (conformance/stream.h; the checks are defined in
// conformance/README.md). STREAM is a file or "-" (stdin, read once); the format is told
// apart by content, as `m4face info` does.
//
// Output: --hash prints "MD5  <hex>" and --framecrc one line per frame
// ("0, <frame>, <frame>, 1, 371, 0x<crc32>" after a '#' header line, as FFmpeg's framecrc
// muxer lays its lines out) on stdout, before the summary. With --json nothing is printed
// but the JSON object, which carries "md5" always and "framecrc" with --framecrc.
#include <cstdio>
#include <iostream>
#include <vector>

#include "cmd_player_check.h"
#include "command.h"
#include "m4face/conformance/hash.h"
#include "m4face/conformance/stream.h"
#include "m4face/fapu/result.h"

namespace m4face::cli {
namespace {

constexpr size_t kMaxInputBytes = size_t{1} << 30;

// The whole input, read once ("-": stdin).
Result<std::vector<uint8_t>> read_all(const std::string& path) {
  std::FILE* f = path == "-" ? stdin : std::fopen(path.c_str(), "rb");
  if (!f)
    return make_error(ErrorKind::kIo, "cannot open for reading", Location{path, -1, -1, -1, {}});
  std::vector<uint8_t> bytes;
  uint8_t buf[1 << 16];
  size_t n = 0;
  bool too_big = false;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
    if (bytes.size() + n > kMaxInputBytes) {
      too_big = true;
      break;
    }
    bytes.insert(bytes.end(), buf, buf + n);
  }
  const bool bad = std::ferror(f) != 0;
  if (f != stdin) std::fclose(f);
  if (too_big)
    return make_error(ErrorKind::kLimitExceeded, "input larger than 1 GiB",
                      Location{path, -1, -1, -1, {}});
  if (bad) return make_error(ErrorKind::kIo, "read error", Location{path, -1, -1, -1, {}});
  return bytes;
}

}  // namespace

int check_stream(const CheckOptions& opts, conformance::Report& report) {
  if (!opts.verify_md5.empty() && !conformance::is_md5_hex(opts.verify_md5)) {
    std::cerr << "m4face check: --verify: '" << opts.verify_md5
              << "' is not an MD5 (32 hex digits)\n";
    return kExitUsage;
  }
  Result<std::vector<uint8_t>> bytes = read_all(opts.stream);
  if (!bytes) return fail("check", bytes.error().to_string());
  conformance::StreamCheckSettings s;
  s.verify_md5 = opts.verify_md5;
  s.frame_crcs = opts.framecrc;
  const conformance::StreamFacts facts = conformance::check_stream(*bytes, opts.stream, s, report);
  if (opts.json) return kExitOk;
  if (opts.framecrc) {
    std::printf("#framecrc %s: stream_index, frame, frame, duration, size, crc32\n",
                opts.stream.c_str());
    for (const conformance::FrameCrc& c : facts.frame_crcs)
      std::printf("0, %10lld, %10lld, %8d, %8zu, 0x%08x\n", static_cast<long long>(c.frame_number),
                  static_cast<long long>(c.frame_number), 1, conformance::kFrameRecordBytes,
                  c.crc32);
  }
  if (opts.hash) {
    if (facts.md5.empty())
      std::printf("MD5  (none: the stream does not read to the end)\n");
    else
      std::printf("MD5  %s\n", facts.md5.c_str());
  }
  std::fflush(stdout);
  return kExitOk;
}

}  // namespace m4face::cli
