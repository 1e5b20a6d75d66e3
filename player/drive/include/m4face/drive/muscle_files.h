// The muscle driver's files: muscle sets, muscle expressions and muscle animations, in
// m4face's JSON and in Waters' own text formats. Every reader takes untrusted text and
// returns a value or an Error with file:line:col (for JSON semantic errors: the line and
// column of the muscle's, expression's or field's key) and what was expected.
//
// Muscle set JSON (overrides or extends a base set, normally the face's default one):
//   {"muscles": [
//     {"name": "Left_Zygomatic_Major", "tension": 1.2},              change fields
//     {"name": "Left_Mentalis", "remove": true},                     remove a muscle
//     {"name": "My_Muscle", "kind": "linear",                        add one
//      "attachment": {"feature_point": "5.3", "offset_fapu": [0.15, 0.05, -0.25]},
//      "insertion": [0.02, 1.49, 0.14],
//      "zone_angle": 30, "falloff_start": 0.06, "falloff_finish": 0.085},
//     {"name": "Lips", "kind": "sphincter", "centre": {"feature_point": "8.1"},
//      "semi_axes": [0.036, 0.024, 0.024], "falloff_start": 0.5, "purse": 0.005}]}
// A position is [x, y, z] in model units or {"feature_point": "N.M", "offset": [model
// units], "offset_fapu": [x in ES0, y in ENS0, z in ES0]} (either offset, or both, or
// none). kind is "linear" (default), "sphincter" or "jaw"; zone_angle (alpha, the half
// angle, degrees, in (0, 180)); falloff_start/falloff_finish (Rs < Rf, model units; for a
// new linear muscle they default to |I - O| and 1.4 |I - O|; for a sphincter the start is
// the fraction of the zone where the fall-off starts, the finish 1); tension > 0;
// sphincters: semi_axes [a, b, d] and purse in model units; lip "upper", "lower" or
// "both" (default): the lip a muscle acts on (MuscleLip in muscles.h).
//
// Waters' muscle file: a count, then per muscle a name line, the head (attachment)
// "x y z", the tail (insertion) "x y z", then "fall-off-start fall-off-finish zone-angle
// tension", positions and fall-offs in the face's model units, the zone angle the half
// angle alpha in degrees. Names and positions are taken as written. Waters' own data has
// his Left_ muscles at negative x, the viewer's left of his model; m4face's Left_ is the
// face's own left (+x). A file of his therefore keeps his names on his geometry: its
// Left_Zygomatic_Major acts at negative x, which on an MPEG-4 face is the face's right
// (`m4face muscles --muscle-set F --json` shows each muscle's side). Files m4face writes
// use its own names and geometry.
//
// Muscle expressions JSON: {"expressions": {"smirk": {"Left_Zygomatic_Major": 1.1}, ...}}.
// Waters' expression-macro file: a count, then per expression a name line (one word)
// followed by lines of "Muscle_Name activation" pairs, several to a line, separated by
// spaces or tabs. Activations are numbers in [0, kMaxContraction]; muscle names must be
// in the set (case-insensitive).
//
// Muscle animation CSV: a header "time" or "frame" then one column per muscle or
// expression name (case-insensitive; a name that is both is the muscle), then one row
// per keyframe: the time in seconds (or the frame number at `fps`) and the values
// (contractions, or expression weights), non-negative, finite, at most kMaxContraction.
// Times strictly increase. Between keyframes values are interpolated linearly; before the
// first they hold the first, after the last the last. Lines starting with '#' and blank
// lines are skipped. Muscle animation JSON:
//   {"fps": 25, "keyframes": [{"time": 0, "happiness": 0}, {"time": 1, "happiness": 1}]}
// (or "frame" instead of "time", at fps); a channel missing from a keyframe is
// interpolated between the keyframes that have it (held before and after).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "m4face/drive/muscles.h"
#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"

namespace m4face::drive {

inline constexpr size_t kMaxMuscles = 1024;
// The loaders' size limit (max_bytes): a muscle set, expressions or animation file larger
// than this, or one that is not a regular file (a FIFO, /dev/zero), is refused before it
// is read (kLimitExceeded, kIo), with the file's name.
inline constexpr uint64_t kMaxMuscleFileBytes = uint64_t{64} << 20;

// Muscle set JSON on top of `base`; `face` resolves feature-point-relative positions.
Result<MuscleSet> parse_muscle_set_json(const std::string& text, const MuscleSet& base,
                                        const face::FaceModel& face, const std::string& file = "");
// Waters' muscle text format (a whole set).
Result<MuscleSet> parse_waters_muscles(const std::string& text, const std::string& file = "");
// The set in Waters' format (linear muscles only; sphincters and the jaw have no place in
// it and are left out), numbers in their shortest exact form (they read back the same).
std::string write_waters_muscles(const MuscleSet& set);
// Reads a muscle set file by content: JSON when its first non-blank character is '{',
// else Waters' format. JSON overrides `base`; a Waters file replaces the muscles of the
// same names and adds the others.
Result<MuscleSet> load_muscle_set(const std::string& path, const MuscleSet& base,
                                  const face::FaceModel& face,
                                  uint64_t max_bytes = kMaxMuscleFileBytes);

Result<MuscleExpressions> parse_muscle_expressions_json(const std::string& text,
                                                        const MuscleSet& set,
                                                        const std::string& file = "");
Result<MuscleExpressions> parse_waters_expressions(const std::string& text, const MuscleSet& set,
                                                   const std::string& file = "");
std::string write_waters_expressions(const MuscleExpressions& e);
// By content, like load_muscle_set.
Result<MuscleExpressions> load_muscle_expressions(const std::string& path, const MuscleSet& set,
                                                  uint64_t max_bytes = kMaxMuscleFileBytes);

// A keyframed muscle animation, resolved against a set and expressions.
class MuscleAnimation {
 public:
  // One channel: a muscle (its index) or an expression (its activations by index).
  struct Channel {
    std::string name;
    std::vector<std::pair<uint32_t, double>> muscles;  // (muscle index, weight)
  };
  std::vector<Channel> channels;
  std::vector<double> times;   // keyframe times, seconds, increasing
  std::vector<double> values;  // times.size() x channels.size(), row per keyframe
  size_t muscle_count = 0;

  // Contractions at time t (seconds) into `out` (muscle_count entries). Allocates nothing.
  void sample(double t, std::span<double> out) const;
  // The last keyframe time (0 for one keyframe).
  double last_time() const { return times.empty() ? 0 : times.back(); }
};

Result<MuscleAnimation> parse_muscle_animation_csv(const std::string& text, const MuscleSet& set,
                                                   const MuscleExpressions& expressions, double fps,
                                                   const std::string& file = "");
Result<MuscleAnimation> parse_muscle_animation_json(const std::string& text, const MuscleSet& set,
                                                    const MuscleExpressions& expressions,
                                                    double fps, const std::string& file = "");
// By extension (.json) or content ('{' first), else CSV.
Result<MuscleAnimation> load_muscle_animation(const std::string& path, const MuscleSet& set,
                                              const MuscleExpressions& expressions, double fps,
                                              uint64_t max_bytes = kMaxMuscleFileBytes);

// "NAME:WEIGHT" (weight optional, default 1) into contractions: the name is an expression
// or a muscle, case-insensitive. kUsage errors.
Status add_named_activation(const std::string& spec, const MuscleSet& set,
                            const MuscleExpressions& expressions, std::span<double> contractions);

}  // namespace m4face::drive
