// ARKit face captures (the 52 blendshape weights of Apple's face tracking, as Live Link
// Face and similar tools record them) in and out of MPEG-4 FAPs.
//
// Inputs:
// - Live Link Face style CSV: a header line "Timecode,BlendShapeCount,EyeBlinkLeft,...",
//   then one row per frame. Timecode is "HH:MM:SS:FF" or "HH:MM:SS:FF.sss" (FF the frame
//   within the second at the capture rate, .sss a sub-frame fraction), or a plain number
//   of seconds. Columns are found by name (case-insensitive; ARKit's own camelCase names
//   such as "jawOpen" work too), in any order; BlendShapeCount is read and ignored. An
//   unknown column is a warning (its values are skipped); a missing shape is 0. The
//   rotation columns HeadYaw, HeadPitch, HeadRoll, LeftEyeYaw, LeftEyePitch, LeftEyeRoll,
//   RightEyeYaw, RightEyePitch, RightEyeRoll are optional.
// - JSON: {"fps": 60, "frames": [{"time": 0.0, "weights": {"JawOpen": 0.25, ...,
//   "HeadYaw": 0.1}}, ...]} ("fps" optional; without "time" a frame is at index / fps; a
//   top-level array is taken as the frames).
//
// Left and right: Apple names the shapes relative to the face ("eyeBlinkRight refers to
// the face's right eye"; the tracking view shows the camera image mirrored, so the face's
// right eye appears on the right of the screen, which is why the names look mirrored to
// someone watching). MPEG-4's l/r FAPs are the face's own left and right too, so
// EyeBlinkLeft drives close_t_l_eyelid (FAP 19): no swap. Directional shapes read the
// same way: JawLeft and MouthLeft move towards the face's left (+x), EyeLookInLeft turns
// the left eye towards the nose (the face's right).
//
// The mapping (arkit_mapping.cpp documents every row): each shape is a vector of FAP
// values (FAP units) at weight 1; a frame's FAPs are the weighted sum, rounded. Rotation
// columns map to FAPs 48-50 (head) and 23-26 (eyes) through a scale (default: the
// columns are radians, 1e5 AU per radian) and a sign. Eye gaze is said twice in a capture
// (the EyeLook* shapes and the eye rotation columns): when a frame has a non-zero eye
// rotation column the columns give FAPs 23-26 and the EyeLook* shapes' part of them is
// dropped; otherwise the shapes give them.
//
// The inverse (FAP frames to weights) is a box-constrained least squares over the
// mapping's FAPs (non-negative, at most 1), each FAP weighted by a typical size of its
// unit in millimetres so that lips, lids and angles count alike.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/base/log.h"
#include "m4face/codec/fap_frame.h"
#include "m4face/fapu/result.h"

namespace m4face::interop {

inline constexpr int kNumArkitShapes = 52;
inline constexpr int kNumArkitRotations = 9;

// The 52 shapes in Live Link Face's column order, PascalCase ("EyeBlinkLeft").
const std::array<std::string_view, kNumArkitShapes>& arkit_shape_names();
// HeadYaw, HeadPitch, HeadRoll, LeftEyeYaw, LeftEyePitch, LeftEyeRoll, RightEyeYaw,
// RightEyePitch, RightEyeRoll.
const std::array<std::string_view, kNumArkitRotations>& arkit_rotation_names();
// Index of a shape or rotation by name, case-insensitively; rotations come after the
// shapes (52..60).
std::optional<int> arkit_channel(std::string_view name);

struct ArkitFrame {
  double time_s = 0;
  std::array<float, kNumArkitShapes> weights{};
  std::array<float, kNumArkitRotations> rotations{};  // as in the file (see the mapping)
};

struct ArkitCapture {
  double fps = 60;                 // the capture rate (given, or inferred from the timecodes)
  bool has_eye_rotations = false;  // the input has eye rotation columns
  bool has_head_rotations = false;
  std::vector<ArkitFrame> frames;  // times from 0 (the first frame's time subtracted)
};

struct CaptureReadSettings {
  double fps = 0;  // > 0: the capture rate; 0: from the JSON's "fps", else inferred
  int64_t max_frames = 1 << 22;
  int64_t max_bytes = int64_t{1} << 28;
  // Receives each kind of tolerated problem once. May be empty.
  WarnFn warn;  // m4face/base/log.h
};

// CSV in memory; `name` is used in errors ("capture.csv:12:7: ..."). Errors (kSyntax)
// carry the 1-based line and column of the bad field: a number that does not parse or is
// not finite, a bad timecode, a row with more fields than the header; kBadHeader for a
// header without Timecode; kInvalid for times that go backwards; kTruncated for no rows.
Result<ArkitCapture> parse_arkit_csv(std::string_view text, const std::string& name,
                                     const CaptureReadSettings& settings = {});
// JSON in memory. Syntax errors carry nlohmann's byte offset as line:column; other errors
// name the item ("frames[3].weights.JawOpen: expected a number").
Result<ArkitCapture> parse_arkit_json(std::string_view text, const std::string& name,
                                      const CaptureReadSettings& settings = {});

// The format a file's bytes look like: CSV when the first line names Timecode or
// BlendShapeCount or a shape, JSON when it starts with '{' or '[' (after blanks), else
// nothing (a .fap or .fba stream).
enum class CaptureFormat { kNone, kCsv, kJson };
CaptureFormat sniff_capture(std::string_view head);

// One shape's or rotation's contribution.
struct RotationMap {
  int fap = 0;         // 0: ignored
  double scale = 1e5;  // FAP units (AU) per unit of the column
};

class ArkitMapping {
 public:
  // The documented table (arkit_mapping.cpp).
  static ArkitMapping standard();
  // `standard()` with the rows a JSON file replaces:
  //   {"shapes": {"JawOpen": {"open_jaw": 900, "3": 0}, ...},
  //    "rotations": {"HeadYaw": {"fap": 49, "scale": 100000}, ...}}
  // FAPs by name or number (3..68); unknown keys and shapes are errors.
  static Result<ArkitMapping> parse_overrides(std::string_view text, const std::string& name,
                                              const ArkitMapping& base);
  // The same from a file of at most max_bytes (kLimitExceeded naming the file and the
  // limit, checked before reading; a directory or a device is refused unread).
  static constexpr uint64_t kMaxMappingBytes = uint64_t{4} << 20;
  static Result<ArkitMapping> load_overrides(const std::string& path, const ArkitMapping& base,
                                             uint64_t max_bytes = kMaxMappingBytes);

  // FAP values (index fap - 1) of shape s at weight 1.
  const std::array<double, fapu::kNumFaps>& shape(int s) const { return shapes_[s]; }
  void set_shape(int s, const std::array<double, fapu::kNumFaps>& v) { shapes_[s] = v; }
  const RotationMap& rotation(int r) const { return rotations_[r]; }
  void set_rotation(int r, RotationMap m) { rotations_[r] = m; }

  // The FAPs any shape or rotation moves: every frame converted sets these present.
  std::array<bool, fapu::kNumFaps> used_faps() const;

  // One capture frame as a FAP frame (frame_number and time_s are the caller's).
  void to_fap(const ArkitFrame& in, bool eye_columns, codec::FapFrame& out) const;
  // The inverse: weights by box-constrained least squares over the FAPs of `in` that are
  // present; rotation columns straight from FAPs 48-50 and 23-26 (the inverse of the
  // scale). Eye gaze goes to both the EyeLook* weights and the eye columns.
  void to_arkit(const codec::FapFrame& in, ArkitFrame& out) const;

 private:
  void prepare();  // the normal equations of to_arkit
  std::array<std::array<double, fapu::kNumFaps>, kNumArkitShapes> shapes_{};
  std::array<RotationMap, kNumArkitRotations> rotations_{};
  // Normal equations: G = M^T W M (52x52) and the per-FAP weights W.
  std::vector<double> gram_;
  std::array<double, fapu::kNumFaps> fap_weight_{};
};

// Writes a capture as Live Link Face CSV (Timecode HH:MM:SS:FF.mmm at `capture.fps`,
// BlendShapeCount 61, the 52 shapes and 9 rotation columns, 6 decimals).
std::string write_arkit_csv(const ArkitCapture& capture);

}  // namespace m4face::interop
