// Reading FAP streams of either format, told apart by content (not by file name).
// A stream yields frames one at a time; memory stays constant whatever its length.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/base/log.h"
#include "m4face/codec/fap_frame.h"
#include "m4face/fapu/result.h"

namespace m4face::codec {

// What a reader reads, as the conformance checker (`m4face check`) needs it: every
// tolerated deviation (warnings() keeps only the first of each kind) and where each frame
// and FBA plane was read. Callbacks run inside next() (and open); a reader without an
// observer does none of this work.
struct FbaPlaneInfo {
  int64_t bit = 0;              // first bit of fba_object_plane_header (after a start code)
  int64_t start_code_bit = -1;  // bit of the plane start code before it, -1 if none
  bool intra = false;
  // Intra planes only:
  bool has_frame_rate = false;
  double fps = 0;  // as coded (0 when has_frame_rate is false)
  bool has_time_code = false;
  int fap_quant = 0;
  std::array<uint8_t, fapu::kNumGroups> mask_type{};  // fap_mask_type of groups 1..10
  std::array<FapMask, fapu::kNumFaps> mask{};         // as coded (before any fill)
};

class ReadObserver {
 public:
  virtual ~ReadObserver() = default;
  // A deviation lenient reading tolerates, every occurrence. `kind` is a stable short
  // name ("crlf", "tab", "marker-bit", ...), `e` says where and what (strict mode rejects
  // it with the same location).
  virtual void deviation(std::string_view kind, const Error& e) {
    (void)kind;
    (void)e;
  }
  // .fap: the frame next() returns was read from these lines; column[i] is the column of
  // FAP i + 1's first value on the data line (0 when absent).
  virtual void text_frame(int64_t mask_line, int64_t data_line,
                          const std::array<int64_t, fapu::kNumFaps>& column) {
    (void)mask_line;
    (void)data_line;
    (void)column;
  }
  // FBA: the plane the frame next() returns was decoded from.
  virtual void fba_plane(const FbaPlaneInfo& plane) { (void)plane; }
};

// Settings shared by both readers. Defaults are for players (lenient); the conformance
// checker and `--strict` use strict mode. Limits are settings so fuzzers can set them low.
struct ReadSettings {
  bool strict = false;  // reject what lenient mode tolerates with a warning
  int64_t max_frames = INT64_C(1) << 40;
  int64_t max_line_length = 1 << 20;  // .fap: bytes per line
  // FBA only: fill an untransmitted FAP whose left/right counterpart was transmitted, as
  // the reference decoders do after every frame (FbaDecoderSettings::fill_absent_pairs).
  bool fill_absent_pairs = false;
  ReadObserver* observer = nullptr;  // not owned; must outlive the stream
  // Told each tolerated deviation as it is read, the first time of each kind (the same
  // messages warnings() collects), so a player can report it before the stream ends.
  // May be empty. See m4face/base/log.h.
  WarnFn warn;
};

class FapStream {
 public:
  virtual ~FapStream() = default;
  // Header facts; valid after open.
  virtual const StreamInfo& info() const = 0;
  // Reads the next frame into `frame`. Returns true when a frame was read, false at the
  // end of the stream, or an Error (with file and line/column or bit position).
  virtual Result<bool> next(FapFrame& frame) = 0;
  // Deviations tolerated so far in lenient mode, each kind once ("file:line: ...").
  virtual const std::vector<std::string>& warnings() const = 0;
};

// Opens `path` ("-" for stdin) and sniffs its format: an FBA bitstream starts with the
// fba_object start code 0x000001BA, anything else is read as .fap text.
Result<std::unique_ptr<FapStream>> open_fap_stream(const std::string& path,
                                                   const ReadSettings& settings = {});

}  // namespace m4face::codec
