// Stream conformance: the checks `m4face check STREAM` runs on a .fap text stream (report
// kind "stream") or an FBA bitstream (kind "bitstream"). Every check's id, what it reads,
// what it measures and its tolerance are in conformance/README.md ("Stream and bitstream
// checks"); the groups are "syntax", "FAP ranges", "high-level FAPs", "masks", "frame
// numbering", "frame rate", "decoding", "stability" and "portability" (FBA), and "hash"
// (with verify_md5).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "m4face/conformance/report.h"

namespace m4face::conformance {

struct StreamCheckSettings {
  std::string verify_md5;   // 32 hex digits: the "hash" group compares the frames' MD5
  bool frame_crcs = false;  // fill StreamFacts::frame_crcs (and the JSON "framecrc")
  double min_fps = 1.0;     // "frame rate": a sane rate is within [min_fps, max_fps]
  double max_fps = 120.0;
  int64_t max_frames = INT64_C(1) << 24;  // reading stops with an error beyond this
};

struct FrameCrc {
  int64_t frame_number = 0;
  uint32_t crc32 = 0;  // of frame_record() (hash.h)
};

// What the checks found besides the verdicts (the command prints --hash and --framecrc
// from these).
struct StreamFacts {
  std::string format;  // "fap" or "fba" (told apart by content, as `m4face info` does)
  int64_t frames = 0;  // frames read
  bool read_to_end = false;
  std::string md5;                   // MD5 of the frames' records; empty unless read_to_end
  std::vector<FrameCrc> frame_crcs;  // with settings.frame_crcs: every frame read
};

// Checks the stream in `bytes` (the whole input; `name` is how locations name it) and
// appends the checks to `report` (subject and kind are set). Report::json_members gets
// "format", "frames", "md5" and, with frame_crcs, "framecrc". Safe on any input: bad input
// is a failed check with its location, never an exception or a crash.
StreamFacts check_stream(std::span<const uint8_t> bytes, const std::string& name,
                         const StreamCheckSettings& settings, Report& report);

// The largest |value| (FAP units) the standard's range allows low-level FAP `fap`
// (3..68): the Table C-1 intra maximum times the FAP's quantiser step QP, which is what a
// decoder using the default ranges represents at fap_quant 1 (spec §1.1, §1.3e).
// Unidirectional FAPs (3, 14, 41, 42, 47) also have 0 as their minimum.
int64_t fap_range_limit(int fap);

}  // namespace m4face::conformance
