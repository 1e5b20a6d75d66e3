// The standard's tables as data: the 68 FAPs, the 84 feature points, the 15 visemes and
// the 7 expressions (ISO/IEC 14496-2 Annex C; what they mean: docs/formats.md §1, §2,
// §4). Read-only, constexpr-constructed, safe to use from any thread.
//
// Numbering: FAPs are 1-based everywhere in this API (FAP 1 = viseme ... FAP 68 =
// pull_r_ear), as in the standard; arrays indexed by FAP use index fap - 1.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace m4face::fapu {

inline constexpr int kNumFaps = 68;
inline constexpr int kNumGroups = 10;
inline constexpr int kNumFeaturePoints = 84;
inline constexpr int kNumVisemes = 15;
inline constexpr int kNumExpressions = 7;

// The unit a FAP's value is expressed in. kNone for FAPs 1 and 2 (high level).
enum class Unit : uint8_t { kIRISD, kES, kENS, kMNS, kMW, kAU, kNone };
std::string_view unit_name(Unit u);  // "IRISD", "ES", ..., "AU", "na"

// The positive direction of a FAP, in the face's own frame (MPEG-4: y up, the face looks
// along +z, the face's left is +x). kGrow: pupil dilation; kRollUp: tongue roll (concave
// upward).
enum class Direction : uint8_t { kUp, kDown, kLeft, kRight, kForward, kGrow, kRollUp, kNone };
std::string_view direction_name(Direction d);

// How a FAP acts: a translation of a feature point along an axis, or a rotation.
enum class Motion : uint8_t { kTranslate, kRotate, kScale, kHighLevel };

struct FapInfo {
  int number;                    // 1..68
  std::string_view name;         // e.g. "open_jaw"
  std::string_view description;  // e.g. "Vertical jaw displacement (does not affect mouth opening)"
  int group;                     // 1..10
  Unit unit;
  bool unidirectional;  // FAPs 3, 14, 41, 42, 47
  Direction positive;
  Motion motion;
  std::string_view feature_point;  // "2.1"; "" for FAPs 1, 2 and rotations without an FP
  int qp;                          // default quantiser step (QP)
  int i_max;                       // default intra range is [-i_max, i_max] (quantised units)
  int p_max;                       // default predictive range is [-p_max, p_max]
};

// All 68, in FAP order (table()[0] is FAP 1).
std::span<const FapInfo, kNumFaps> fap_table();
// FAP `number` (1..68); precondition checked by assert. Use is_valid_fap() on input.
const FapInfo& fap(int number);
constexpr bool is_valid_fap(int number) {
  return number >= 1 && number <= kNumFaps;
}
// The FAP with this name (e.g. "open_jaw"), if any.
std::optional<int> fap_by_name(std::string_view name);

// Groups 1..10: FAPs first..last inclusive. Sizes 2,16,12,8,4,5,3,10,4,4.
struct FapGroup {
  int number;
  int first_fap;
  int last_fap;
  std::string_view name;  // "visemes and expressions", "jaw, chin, inner lips ...", ...
  int size() const { return last_fap - first_fap + 1; }
};
std::span<const FapGroup, kNumGroups> fap_groups();
const FapGroup& fap_group(int number);  // 1..10

// Left/right counterpart of a FAP for the default interpolation rule (spec §7.1), or 0.
int lr_counterpart(int fap);
// Inner/outer lip counterpart (spec §7.1, Xface rules), or 0.
int lip_counterpart(int fap);

// The 84 feature points, groups 2..11, in the standard's order (lower label first).
struct FeaturePointInfo {
  int group;                     // 2..11
  int index;                     // 1-based within the group
  std::string_view name;         // "2.1"
  std::string_view description;  // "Bottom of the chin"
};
std::span<const FeaturePointInfo, kNumFeaturePoints> feature_points();
// Index 0..83 into feature_points() for a name such as "2.1", if valid.
std::optional<int> feature_point_index(std::string_view name);
std::optional<int> feature_point_index(int group, int index);

struct VisemeInfo {
  int number;                 // 0..14
  std::string_view name;      // "sil", "PP", "FF", ...
  std::string_view phonemes;  // "p, b, m"
  std::string_view examples;  // "put, bed, mill"
};
std::span<const VisemeInfo, kNumVisemes> visemes();

struct ExpressionInfo {
  int number;             // 0..6
  std::string_view name;  // "neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise"
  std::string_view description;
};
std::span<const ExpressionInfo, kNumExpressions> expressions();

}  // namespace m4face::fapu
