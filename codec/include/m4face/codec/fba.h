// The binary MPEG-4 FBA bitstream (ISO/IEC 14496-2 fba_object, predictive coding mode):
// encoder and streaming decoder (docs/formats.md §6); the choices made where the
// standard's description is ambiguous ([M] in the notes it was rebuilt from) are listed at the top
// of codec/src/fba_syntax.h.
//
// Stream layout written by the encoder:
//   0x000001BA, then planes; with seek_points, every intra plane but the first is
//   preceded by next_start_code() stuffing and the plane start code 0x000001BB (optional
//   in the syntax; the reference encoder never writes one); after the last plane
//   next_start_code() and the end code 0x000001B1.
// Interoperability (measured against a port of the MPEG-4 reference FBA codec, issue 13):
// with the default settings every FAP the encoder transmits or leaves to interpolation
// decodes the same in reference decoders. The two opt-in settings trade that away:
// interpolate_inner_outer (reference decoders fill only left/right pairs, so they leave
// the inner/outer lip FAPs it leaves out stale) and seek_points (reference decoders lose
// or stop on frames next to a plane start code in some streams).
// Values: FapFrame values are FAP units; each FAP i is coded with step QP[i] * fap_quant,
// so it comes back within +-floor(QP[i] * fap_quant / 2) (exactly when fap_quant is 0).
// The largest codable magnitude is about 1860 * QP[i] (1860 when fap_quant is 0).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "m4face/base/log.h"
#include "m4face/codec/fap_frame.h"
#include "m4face/codec/stream.h"
#include "m4face/fapu/result.h"

namespace m4face::codec {

inline constexpr uint32_t kFbaObjectStartCode = 0x000001BA;
inline constexpr uint32_t kFbaPlaneStartCode = 0x000001BB;
inline constexpr uint32_t kFbaEndCode = 0x000001B1;
// MPEG-4 Visual user_data_start_code: bytes up to the next start code, which decoders
// skip. The encoder writes "m4face frame_rate=<fps>" there for a stream of no frames
// (whose rate no plane header carries); the decoder reads it back.
inline constexpr uint32_t kUserDataStartCode = 0x000001B2;

// Where the decoder pulls bytes from.
class InputSource {
 public:
  virtual ~InputSource() = default;
  // Fills up to out.size() bytes; returns how many (0 only at the end of the input).
  virtual Result<size_t> read(std::span<uint8_t> out) = 0;
};

// Where the encoder pushes bytes to.
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual Status write(std::span<const uint8_t> bytes) = 0;
};

// A source over bytes the caller keeps alive for the source's lifetime.
std::unique_ptr<InputSource> memory_input(std::span<const uint8_t> bytes);
// A source reading `path` ("-" for stdin) in chunks. Error kIo if it cannot be opened.
Result<std::unique_ptr<InputSource>> file_input(const std::string& path);

// A sink collecting everything in memory.
class VectorSink final : public OutputSink {
 public:
  Status write(std::span<const uint8_t> bytes) override {
    out.insert(out.end(), bytes.begin(), bytes.end());
    return {};
  }
  std::vector<uint8_t> out;
};

struct FbaEncoderSettings {
  int fap_quant = 1;        // 0..31; 0 = no quantisation (exact, magnitudes up to 1860)
  int intra_every = 250;    // 1..4096: at most this many planes from one intra plane to the next
  double fps = 25.0;        // written in every intra plane header; (0, 255.9375], or a
                            // 1000/1001 multiple of such a value (29.97...)
  bool time_codes = false;  // write a time code (whole seconds of FapFrame::time_s) in
                            // every intra plane header
  bool gender = false;      // fba_suggested_gender bit (polarity not established, [M])
  // Interpolated pairs (spec §6.2 fap_mask_type 2, §7.1): a FAP with a left/right
  // counterpart that, in every frame from one intra plane to the next, is within its
  // tolerance of the counterpart's reconstructed value is not coded; its group is sent
  // with fap_mask_type 2 and the bit '0' (interpolate), and a decoder that applies the
  // §7.1 rules (FbaDecoderSettings::interpolate, and every reference decoder, which fills
  // the 23 left/right pairs after each frame) restores it. Only chosen when the decoder's
  // fill gives back every frame as fba_decoded_frame describes (no untransmitted FAP gets
  // filled that the input did not transmit). Off: every transmitted FAP is coded.
  bool interpolate_pairs = true;
  // Also leave out inner/outer lip FAPs equal to their counterpart (4<->51 ... 13->60).
  // m4face's decoder restores them; reference decoders do not (they fill left/right pairs
  // only), so those FAPs come out stale there. Needs interpolate_pairs.
  bool interpolate_inner_outer = false;
  // Write next_start_code() and the plane start code 0x000001BB before every intra plane
  // but the first, so a decoder can seek and re-synchronise there (FbaDecoder::flush).
  // Costs 5 bytes per intra plane, and reference decoders lose or stop on frames next to
  // such a start code in some streams (at fap_quant >= 2 with short intra_every).
  bool seek_points = false;
};

// Encodes FapFrames into an FBA object. Frames are buffered from one intra plane to the
// next (at most intra_every frames): the encoder looks ahead over that segment to choose
// the intra and predictive min/max it sends, so no value can fall outside them. A new
// intra plane starts when the mask changes, after intra_every planes, or when a
// predictive difference would not fit even the widest range (see fba_encoder.cpp).
// Frame numbers must increase; gaps become skip_frames. Not thread-safe.
class FbaEncoder {
 public:
  // Error kUsage for settings out of range. `sink` must outlive the encoder.
  static Result<std::unique_ptr<FbaEncoder>> create(const FbaEncoderSettings& settings,
                                                    OutputSink& sink);
  virtual ~FbaEncoder() = default;
  // Errors: kOutOfRange for a value that cannot be coded at this fap_quant (naming the
  // frame and FAP), or for FAP 1/2 sub-fields outside their ranges; kInvalid for frame
  // numbers that do not increase; errors of the sink.
  virtual Status encode(const FapFrame& frame) = 0;
  // Codes the buffered frames and writes the end code. Call once, last.
  virtual Status finish() = 0;
};

struct FbaDecoderSettings {
  bool strict = false;                    // reject what lenient mode tolerates (with a warning)
  int64_t max_frames = INT64_C(1) << 40;  // decoded planes
  int64_t max_skip_frames = 1 << 16;      // number_of_frames_to_skip total per plane
  std::string file_name;                  // for error locations and warnings
  // Fill FAPs marked kInterpolate (fap_mask_type 2) by the §7.1 default rules
  // (interpolate_faps with default InterpolationSettings: left/right pairs, then
  // inner/outer lips) after each plane, as the reference decoder fills left/right pairs
  // after every frame [V-dec]; filled FAPs are reported kPresent. Off: kInterpolate FAPs
  // are reported as such, with value 0.
  bool interpolate = true;
  // Also fill an untransmitted FAP (kAbsent or kInterpolate) whose left/right counterpart
  // was transmitted, by a straight copy, as the reference decoders do after every frame
  // whatever the group's mask type ([V-faps] FAPs::interpolateLR). Off by default: in
  // m4face a '0' bit of a fap_mask_type 1 group means "not transmitted" (the player holds
  // or resets the FAP, as for a .fap file), which keeps types 1 and 2 distinct and an
  // .fba decoding to the frames of the .fap it was encoded from. `m4face check` reports
  // the FAPs a reference decoder would fill (portability).
  bool fill_absent_pairs = false;
  ReadObserver* observer = nullptr;  // not owned (see stream.h)
  WarnFn warn;  // told each new warning as warnings() gets it; may be empty (base/log.h)
};

// Decodes an FBA object plane by plane, pulling the input from a InputSource in chunks
// (constant memory: a 64 KiB window plus the models). Safe on untrusted input: every
// error is an Error with the bit offset (kTruncated, kBadHeader, kSyntax, kOutOfRange,
// kUnsupported for BAP data and the DCT coding type, kTrailingData, kLimitExceeded).
// Not thread-safe.
class FbaDecoder {
 public:
  // Reads the fba_object start code and the first plane. `source` must outlive the decoder.
  static Result<std::unique_ptr<FbaDecoder>> create(InputSource& source,
                                                    const FbaDecoderSettings& settings = {});
  virtual ~FbaDecoder() = default;
  // The next frame: true when one was decoded, false at the end code. Frame numbers count
  // planes and skipped frames from 0; time_s follows the frame rate and any time code.
  // Untransmitted FAPs have mask kAbsent (group mask type 0/1) or kInterpolate (type 2,
  // when the interpolate setting is off or no counterpart was transmitted) and value 0.
  virtual Result<bool> decode(FapFrame& frame) = 0;
  // Drops the prediction state and all buffered input (for seeking: reposition the
  // source, then call decode()). The next decode() scans forward from the source's
  // position for a byte-aligned intra plane with a plane start code (streams written
  // with FbaEncoderSettings::seek_points have one before every intra plane but the first). Frame
  // numbers and times then count on from the last decoded frame (only time codes say where a stream
  // position lies in time).
  virtual void flush() = 0;
  // fps from the first plane (30 if it has none, as the reference decoder), byte_size -1.
  virtual const StreamInfo& info() const = 0;
  // Deviations tolerated in lenient mode, each kind once.
  virtual const std::vector<std::string>& warnings() const = 0;
};

// The mask as an FBA stream can carry it: a group's mask type says whether its
// untransmitted FAPs are absent (type 1) or to be interpolated (type 2), so in a group
// with any kInterpolate FAP every untransmitted FAP becomes kInterpolate. With
// interpolate_pairs off the encoder codes this mask, and a decoder with interpolate off
// returns it.
std::array<FapMask, fapu::kNumFaps> fba_coded_mask(const std::array<FapMask, fapu::kNumFaps>& mask);

// What the default decoder returns for a frame the default encoder was given: the frame
// with fba_coded_mask applied and its kInterpolate FAPs filled by the §7.1 rules (as
// FbaDecoderSettings::interpolate does), values within fba_tolerance of it. The one
// freedom left to the encoder (interpolate_pairs): a FAP that is kAbsent here may come
// back kInterpolate (value 0, still untransmitted) when its group carries an
// interpolated pair. Allocates nothing; safe on any frame.
FapFrame fba_decoded_frame(const FapFrame& frame);

// The coding tolerance for low-level FAP `fap` (3..68): floor(QP * fap_quant / 2); for
// FAP 1/2 blends and intensities use fap = 1 (QP 1).
int32_t fba_tolerance(int fap, int fap_quant);

// Whole-buffer conveniences over the classes above.
Result<std::vector<uint8_t>> encode_fba(std::span<const FapFrame> frames,
                                        const FbaEncoderSettings& settings);
Result<std::vector<FapFrame>> decode_fba(std::span<const uint8_t> bytes,
                                         const FbaDecoderSettings& settings = {});

// The FapStream over an FBA file (used by open_fap_stream). info().format is "fba" and
// byte_size is the file size when known.
Result<std::unique_ptr<FapStream>> open_fba_stream(const std::string& path,
                                                   const ReadSettings& settings = {});

}  // namespace m4face::codec
