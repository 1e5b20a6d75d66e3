// The .fap text format (spec §5.1): a streaming reader that accepts what real producers
// write, and a writer of canonical version 2.1 files.
//
// Format: an optional header line "<version> <name> <frame_rate> <number_of_frames>",
// then per frame a mask line (68 tokens 0/1, FAP 1..68) and a data line
// "<frame_number> <values of the masked FAPs, in FAP order>", where FAP 1 takes 4 values
// (viseme select1 select2 blend def) and FAP 2 takes 6 (expression select1 intensity1
// select2 intensity2 init_face def). Low-level values are integers in FAP units.
//
// Both modes accept: versions 2.0, 2.1 and 2.2 (values are returned as written; no
// version-dependent scaling), whole-line '#' comments and blank lines anywhere (the
// reference encoder's get_line() skips them and its own output starts with one), leading
// blanks, fractional frame rates, masks that change between frames, and frame numbers
// that start anywhere and have gaps (the reference encoder allows missing frames).
//
// Lenient mode (the default) also accepts, warning once per kind: CRLF line endings,
// tab separators, trailing blanks, no final newline, spaces inside the header name (the
// name is everything between the version and the last two tokens), a 69th mask entry
// (Greta; it must be 0), mask values other than 0/1 (non-zero means present, as in Xface
// and VREng), FAP 1 or FAP 2 written as a single value (told apart by the data line's
// token count; read as select1 = v with blend / intensity1 = 63, our choice: no source
// says what such producers mean), a '#' comment after the tokens of a line, no header
// line (version "2.1", name "", 25 fps are assumed), a first line holding one number and
// nothing else before the first mask line (one producer writes that; the number is ignored
// and the file read as one without a header), floats in value positions (rounded
// to the nearest integer), and a frame count that differs from the header's.
// Strict mode rejects each of these with an error.
//
// Never tolerated: unknown versions (kUnsupported), malformed headers (kBadHeader), wrong
// token counts, non-numeric tokens, values outside int32 or outside the FAP 1/2 sub-field
// ranges (kSyntax, kOutOfRange), frame numbers that do not increase (kInvalid), a mask
// line with no data line (kTruncated), limits of ReadSettings (kLimitExceeded).
//
// Frame time: FapFrame::time_s = frame_number / frame_rate (so a file numbered from 1
// starts at 1/fps). Absent FAPs have value 0 and FapMask::kAbsent; the text format has
// no kInterpolate.
//
// Every error carries the file name, the 1-based line and column (of the offending token,
// or one past the line's end for a missing one) and says what was expected. All
// functions here are safe on untrusted input: memory stays bounded by
// ReadSettings::max_line_length whatever the input's length.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>

#include "m4face/codec/fap_frame.h"
#include "m4face/codec/stream.h"
#include "m4face/fapu/result.h"

namespace m4face::codec {

// Opens a .fap text file ("-" for stdin) and reads its header. Errors: kIo, kBadHeader,
// kUnsupported, kTruncated (empty input), kLimitExceeded.
Result<std::unique_ptr<FapStream>> open_fap_text(const std::string& path,
                                                 const ReadSettings& settings = {});

// The same over bytes in memory, which must outlive the stream; `name` is used in errors.
Result<std::unique_ptr<FapStream>> open_fap_text_memory(std::string_view bytes, std::string name,
                                                        const ReadSettings& settings = {});

// The canonical header line, "2.1 <name> <fps> <frame_count>\n". Whitespace, control
// characters and a leading '#' in `info.name` become '_'; an empty name is written as
// "m4face". The frame rate is written as an integer when it is one, else in its shortest
// exact decimal form.
std::string fap_text_header(const StreamInfo& info, int64_t frame_count);

// Appends one frame's canonical mask line and data line (single spaces, LF) to `out`.
// kInterpolate is written as 0 (the text format cannot say it). Errors (kInvalid): a
// negative frame number, FAP 1/2 sub-fields outside their ranges (select 0..14 / 0..6,
// blend and intensities 0..63).
Status append_fap_text_frame(const FapFrame& frame, std::string& out);

// Writes a .fap file in constant memory without knowing the frame count in advance:
// frames go to a temporary file next to the destination (or in the system's temporary
// folder for "-", stdout); commit() writes the header and the frames to a second
// temporary file and renames it over `path` (or copies them to stdout). A writer that is
// destroyed without commit() removes its temporary files and leaves `path` untouched.
// Reading the committed file gives back the written frames as the reader returns them
// (absent FAPs 0, time_s = frame_number / fps): read(write(frames)) == frames.
class FapTextWriter {
 public:
  // Errors: kIo when the temporary file cannot be created.
  static Result<std::unique_ptr<FapTextWriter>> open(const std::string& path, StreamInfo info);
  ~FapTextWriter();
  FapTextWriter(const FapTextWriter&) = delete;
  FapTextWriter& operator=(const FapTextWriter&) = delete;

  // Errors: those of append_fap_text_frame, kInvalid when the frame number does not
  // increase, kIo on a write error.
  Status write(const FapFrame& frame);
  // Errors: kIo. After commit() (successful or not) the writer accepts nothing more.
  Status commit();
  int64_t frames_written() const { return frames_; }
  // The temporary files the writer uses (unique names, some not created yet), for a
  // caller that removes them when a signal ends the process.
  std::array<std::string, 2> temporary_paths() const { return {body_path_, tmp_path_}; }

 private:
  FapTextWriter() = default;
  void discard();

  std::string path_, body_path_, tmp_path_;
  StreamInfo info_;
  std::FILE* body_ = nullptr;
  std::string line_;  // reused per frame
  int64_t frames_ = 0;
  int64_t last_frame_number_ = -1;
  bool done_ = false;
};

}  // namespace m4face::codec
