// Reading FAP streams of either format, told apart by content (not by file name).
// A stream yields frames one at a time; memory stays constant whatever its length.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "m4face/codec/fap_frame.h"
#include "m4face/fapu/result.h"

namespace m4face::codec {

// Settings shared by both readers. Defaults are for players (lenient); the conformance
// checker and `--strict` use strict mode. Limits are settings so fuzzers can set them low.
struct ReadSettings {
  bool strict = false;                // reject what lenient mode tolerates with a warning
  int64_t max_frames = INT64_C(1) << 40;
  int64_t max_line_length = 1 << 20;  // .fap: bytes per line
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
