// ARKit captures as FAP streams, so that every command that reads a stream reads them
// too, and the one function the commands open streams with.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "m4face/codec/stream.h"
#include "m4face/interop/arkit.h"

namespace m4face::interop {

// Reads a capture file ("-" for stdin), CSV or JSON told apart by content (sniff_capture),
// with the file's extension (.csv, .json) deciding when the content says neither.
Result<ArkitCapture> read_capture(const std::string& path,
                                  const CaptureReadSettings& settings = {});

// True when `path` holds (or, by its extension, claims to hold) an ARKit capture rather
// than a .fap or .fba stream. Reads at most the first 4 KiB of a regular file; false for
// "-" and for a FIFO or device without a .csv/.json extension (never read twice).
bool is_capture_file(const std::string& path);

// The capture as a FapStream: frame k of the capture becomes frame number
// round(time_s * fps) at time frame_number / fps (the capture rate; a row that rounds onto
// the previous row's number is dropped, with a warning), every FAP the mapping uses
// present. info(): format "arkit", the capture's rate, the frame count. `warnings` (the
// reader's) start the stream's warnings().
std::unique_ptr<codec::FapStream> capture_stream(ArkitCapture capture, const ArkitMapping& mapping,
                                                 const std::string& name,
                                                 std::vector<std::string> warnings = {});

// What the player's commands open: an ARKit capture (is_capture_file) through the
// standard mapping, else codec::open_fap_stream (.fap text or the FBA bitstream).
Result<std::unique_ptr<codec::FapStream>> open_any_stream(const std::string& path,
                                                          const codec::ReadSettings& settings = {});

}  // namespace m4face::interop
