// The standard's tables (ISO/IEC 14496-2 Annex C; docs/formats.md §1-§4). Where sources
// disagree the choice is noted at the row.
#include "m4face/fapu/tables.h"

#include <array>
#include <cassert>

namespace m4face::fapu {
namespace {

// Spec §1.2. Columns: number, name, description, group, unit, unidirectional, positive
// direction, motion, feature point, QP, I-range max, P-range max.
// - Names, descriptions: [V-faps], identical in [G] and [R].
// - Unit: [X] scaleFAPVect cross-checked with [G], except FAP 19 which Xface scales by MNS
//   (a bug, spec §1.3a): IRISD here, as Greta does.
// - Unidirectional set {3, 14, 41, 42, 47}: GPAC's BIFS bounds [P]. Greta treats 41, 42
//   and 47 as bidirectional.
// - Direction: [G] Face.java. Head pitch/yaw/roll, pupil dilation and tongue roll
//   directions are [M] (unverified recollection of the standard).
// - QP and ranges: [V-enc]/[V-dec] tables. FAP 41/42 range: [V] +-600 (Greta: +-900).
//   FAP 47 (tongue_roll) range: [V] +-1080/+-420; Greta uses +-300 and the standard is
//   recalled [M] as +300 (I) / +100 (P) unidirectional (spec §1.3b).
// - FAPs 1 and 2 carry sub-fields; their "ranges" are the select ranges (0..14, 0..6).
// The standard's tables, one row per entry.
// clang-format off
constexpr std::array<FapInfo, kNumFaps> kFaps = {{
    {1, "viseme", "Blend of two visemes (sub-fields select1, select2, blend, def)", 1, Unit::kNone, false, Direction::kNone, Motion::kHighLevel, "", 1, 14, 14},
    {2, "expression", "Blend of two expressions (sub-fields select1, intensity1, select2, intensity2, init_face, def)", 1, Unit::kNone, false, Direction::kNone, Motion::kHighLevel, "", 1, 6, 6},
    {3, "open_jaw", "Vertical jaw displacement (does not affect mouth opening)", 2, Unit::kMNS, true, Direction::kDown, Motion::kTranslate, "2.1", 4, 1080, 360},
    {4, "lower_t_midlip", "Vertical top middle inner lip displacement", 2, Unit::kMNS, false, Direction::kDown, Motion::kTranslate, "2.2", 2, 600, 180},
    {5, "raise_b_midlip", "Vertical bottom middle inner lip displacement", 2, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "2.3", 2, 1860, 600},
    {6, "stretch_l_cornerlip", "Horizontal displacement of left inner lip corner", 2, Unit::kMW, false, Direction::kLeft, Motion::kTranslate, "2.4", 2, 600, 180},
    {7, "stretch_r_cornerlip", "Horizontal displacement of right inner lip corner", 2, Unit::kMW, false, Direction::kRight, Motion::kTranslate, "2.5", 2, 600, 180},
    {8, "lower_t_lip_lm", "Vertical displacement of midpoint between left corner and middle of top inner lip", 2, Unit::kMNS, false, Direction::kDown, Motion::kTranslate, "2.6", 2, 600, 180},
    {9, "lower_t_lip_rm", "Vertical displacement of midpoint between right corner and middle of top inner lip", 2, Unit::kMNS, false, Direction::kDown, Motion::kTranslate, "2.7", 2, 600, 180},
    {10, "raise_b_lip_lm", "Vertical displacement of midpoint between left corner and middle of bottom inner lip", 2, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "2.8", 2, 1860, 600},
    {11, "raise_b_lip_rm", "Vertical displacement of midpoint between right corner and middle of bottom inner lip", 2, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "2.9", 2, 1860, 600},
    {12, "raise_l_cornerlip", "Vertical displacement of left inner lip corner", 2, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "2.4", 2, 600, 180},
    {13, "raise_r_cornerlip", "Vertical displacement of right inner lip corner", 2, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "2.5", 2, 600, 180},
    {14, "thrust_jaw", "Depth displacement of jaw", 2, Unit::kMNS, true, Direction::kForward, Motion::kTranslate, "2.1", 1, 600, 180},
    {15, "shift_jaw", "Side-to-side displacement of jaw", 2, Unit::kMW, false, Direction::kRight, Motion::kTranslate, "2.1", 1, 1080, 360},
    {16, "push_b_lip", "Depth displacement of bottom middle lip", 2, Unit::kMNS, false, Direction::kForward, Motion::kTranslate, "2.3", 1, 1080, 360},
    {17, "push_t_lip", "Depth displacement of top middle lip", 2, Unit::kMNS, false, Direction::kForward, Motion::kTranslate, "2.2", 1, 1080, 360},
    {18, "depress_chin", "Upward and compressing movement of the chin (like in sadness)", 2, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "2.10", 1, 420, 180},
    {19, "close_t_l_eyelid", "Vertical displacement of top left eyelid", 3, Unit::kIRISD, false, Direction::kDown, Motion::kTranslate, "3.1", 1, 1080, 600},
    {20, "close_t_r_eyelid", "Vertical displacement of top right eyelid", 3, Unit::kIRISD, false, Direction::kDown, Motion::kTranslate, "3.2", 1, 1080, 600},
    {21, "close_b_l_eyelid", "Vertical displacement of bottom left eyelid", 3, Unit::kIRISD, false, Direction::kUp, Motion::kTranslate, "3.3", 1, 600, 240},
    {22, "close_b_r_eyelid", "Vertical displacement of bottom right eyelid", 3, Unit::kIRISD, false, Direction::kUp, Motion::kTranslate, "3.4", 1, 600, 240},
    {23, "yaw_l_eyeball", "Horizontal orientation of left eyeball", 3, Unit::kAU, false, Direction::kLeft, Motion::kRotate, "3.5", 128, 1200, 420},
    {24, "yaw_r_eyeball", "Horizontal orientation of right eyeball", 3, Unit::kAU, false, Direction::kLeft, Motion::kRotate, "3.6", 128, 1200, 420},
    {25, "pitch_l_eyeball", "Vertical orientation of left eyeball", 3, Unit::kAU, false, Direction::kDown, Motion::kRotate, "3.5", 128, 900, 300},
    {26, "pitch_r_eyeball", "Vertical orientation of right eyeball", 3, Unit::kAU, false, Direction::kDown, Motion::kRotate, "3.6", 128, 900, 300},
    {27, "thrust_l_eyeball", "Depth displacement of left eyeball", 3, Unit::kES, false, Direction::kForward, Motion::kTranslate, "3.5", 1, 600, 180},
    {28, "thrust_r_eyeball", "Depth displacement of right eyeball", 3, Unit::kES, false, Direction::kForward, Motion::kTranslate, "3.6", 1, 600, 180},
    {29, "dilate_l_pupil", "Dilation of left pupil", 3, Unit::kIRISD, false, Direction::kGrow, Motion::kScale, "3.5", 1, 420, 120},
    {30, "dilate_r_pupil", "Dilation of right pupil", 3, Unit::kIRISD, false, Direction::kGrow, Motion::kScale, "3.6", 1, 420, 120},
    {31, "raise_l_i_eyebrow", "Vertical displacement of left inner eyebrow", 4, Unit::kENS, false, Direction::kUp, Motion::kTranslate, "4.1", 2, 900, 360},
    {32, "raise_r_i_eyebrow", "Vertical displacement of right inner eyebrow", 4, Unit::kENS, false, Direction::kUp, Motion::kTranslate, "4.2", 2, 900, 360},
    {33, "raise_l_m_eyebrow", "Vertical displacement of left middle eyebrow", 4, Unit::kENS, false, Direction::kUp, Motion::kTranslate, "4.3", 2, 900, 360},
    {34, "raise_r_m_eyebrow", "Vertical displacement of right middle eyebrow", 4, Unit::kENS, false, Direction::kUp, Motion::kTranslate, "4.4", 2, 900, 360},
    {35, "raise_l_o_eyebrow", "Vertical displacement of left outer eyebrow", 4, Unit::kENS, false, Direction::kUp, Motion::kTranslate, "4.5", 2, 900, 360},
    {36, "raise_r_o_eyebrow", "Vertical displacement of right outer eyebrow", 4, Unit::kENS, false, Direction::kUp, Motion::kTranslate, "4.6", 2, 900, 360},
    {37, "squeeze_l_eyebrow", "Horizontal displacement of left eyebrow", 4, Unit::kES, false, Direction::kRight, Motion::kTranslate, "4.1", 1, 900, 300},
    {38, "squeeze_r_eyebrow", "Horizontal displacement of right eyebrow", 4, Unit::kES, false, Direction::kLeft, Motion::kTranslate, "4.2", 1, 900, 300},
    {39, "puff_l_cheek", "Horizontal displacement of left cheek", 5, Unit::kES, false, Direction::kLeft, Motion::kTranslate, "5.1", 2, 900, 300},
    {40, "puff_r_cheek", "Horizontal displacement of right cheek", 5, Unit::kES, false, Direction::kRight, Motion::kTranslate, "5.2", 2, 900, 300},
    {41, "lift_l_cheek", "Vertical displacement of left cheek", 5, Unit::kENS, true, Direction::kUp, Motion::kTranslate, "5.3", 2, 600, 180},
    {42, "lift_r_cheek", "Vertical displacement of right cheek", 5, Unit::kENS, true, Direction::kUp, Motion::kTranslate, "5.4", 2, 600, 180},
    {43, "shift_tongue_tip", "Horizontal displacement of tongue tip", 6, Unit::kMW, false, Direction::kRight, Motion::kTranslate, "6.1", 1, 1080, 420},
    {44, "raise_tongue_tip", "Vertical displacement of tongue tip", 6, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "6.1", 1, 1080, 420},
    {45, "thrust_tongue_tip", "Depth displacement of tongue tip", 6, Unit::kMW, false, Direction::kForward, Motion::kTranslate, "6.1", 1, 1080, 420},
    {46, "raise_tongue", "Vertical displacement of tongue", 6, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "6.2", 1, 1080, 420},
    {47, "tongue_roll", "Rolling of the tongue into U shape", 6, Unit::kAU, true, Direction::kRollUp, Motion::kRotate, "6.3", 512, 1080, 420},
    {48, "head_pitch", "Head pitch angle from top of spine", 7, Unit::kAU, false, Direction::kDown, Motion::kRotate, "7.1", 170, 1860, 600},
    {49, "head_yaw", "Head yaw angle from top of spine", 7, Unit::kAU, false, Direction::kLeft, Motion::kRotate, "7.1", 170, 1860, 600},
    {50, "head_roll", "Head roll angle from top of spine", 7, Unit::kAU, false, Direction::kRight, Motion::kRotate, "7.1", 170, 1860, 600},
    {51, "lower_t_midlip_o", "Vertical top middle outer lip displacement", 8, Unit::kMNS, false, Direction::kDown, Motion::kTranslate, "8.1", 2, 600, 180},
    {52, "raise_b_midlip_o", "Vertical bottom middle outer lip displacement", 8, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "8.2", 2, 1860, 600},
    {53, "stretch_l_cornerlip_o", "Horizontal displacement of left outer lip corner", 8, Unit::kMW, false, Direction::kLeft, Motion::kTranslate, "8.3", 2, 600, 180},
    {54, "stretch_r_cornerlip_o", "Horizontal displacement of right outer lip corner", 8, Unit::kMW, false, Direction::kRight, Motion::kTranslate, "8.4", 2, 600, 180},
    {55, "lower_t_lip_lm_o", "Vertical displacement of midpoint between left corner and middle of top outer lip", 8, Unit::kMNS, false, Direction::kDown, Motion::kTranslate, "8.5", 2, 600, 180},
    {56, "lower_t_lip_rm_o", "Vertical displacement of midpoint between right corner and middle of top outer lip", 8, Unit::kMNS, false, Direction::kDown, Motion::kTranslate, "8.6", 2, 600, 180},
    {57, "raise_b_lip_lm_o", "Vertical displacement of midpoint between left corner and middle of bottom outer lip", 8, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "8.7", 2, 1860, 600},
    {58, "raise_b_lip_rm_o", "Vertical displacement of midpoint between right corner and middle of bottom outer lip", 8, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "8.8", 2, 1860, 600},
    {59, "raise_l_cornerlip_o", "Vertical displacement of left outer lip corner", 8, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "8.3", 2, 600, 180},
    {60, "raise_r_cornerlip_o", "Vertical displacement of right outer lip corner", 8, Unit::kMNS, false, Direction::kUp, Motion::kTranslate, "8.4", 2, 600, 180},
    {61, "stretch_l_nose", "Horizontal displacement of left side of nose", 9, Unit::kENS, false, Direction::kLeft, Motion::kTranslate, "9.1", 1, 540, 120},
    {62, "stretch_r_nose", "Horizontal displacement of right side of nose", 9, Unit::kENS, false, Direction::kRight, Motion::kTranslate, "9.2", 1, 540, 120},
    {63, "raise_nose", "Vertical displacement of nose tip", 9, Unit::kENS, false, Direction::kUp, Motion::kTranslate, "9.3", 1, 680, 180},
    {64, "bend_nose", "Horizontal displacement of nose tip", 9, Unit::kENS, false, Direction::kRight, Motion::kTranslate, "9.3", 1, 900, 180},
    {65, "raise_l_ear", "Vertical displacement of left ear", 10, Unit::kENS, false, Direction::kUp, Motion::kTranslate, "10.1", 1, 900, 240},
    {66, "raise_r_ear", "Vertical displacement of right ear", 10, Unit::kENS, false, Direction::kUp, Motion::kTranslate, "10.2", 1, 900, 240},
    {67, "pull_l_ear", "Horizontal displacement of left ear", 10, Unit::kENS, false, Direction::kLeft, Motion::kTranslate, "10.3", 1, 900, 300},
    {68, "pull_r_ear", "Horizontal displacement of right ear", 10, Unit::kENS, false, Direction::kRight, Motion::kTranslate, "10.4", 1, 900, 300},
}};

constexpr std::array<FapGroup, kNumGroups> kGroups = {{
    {1, 1, 2, "visemes and expressions"},
    {2, 3, 18, "jaw, chin, inner lips, lip corners, midlip"},
    {3, 19, 30, "eyeballs, pupils, eyelids"},
    {4, 31, 38, "eyebrows"},
    {5, 39, 42, "cheeks"},
    {6, 43, 47, "tongue"},
    {7, 48, 50, "head rotation"},
    {8, 51, 60, "outer lip positions"},
    {9, 61, 64, "nose"},
    {10, 65, 68, "ears"},
}};

// Spec §3: 84 points, groups 2-11 (sizes 14, 14, 6, 4, 4, 1, 10, 15, 10, 6). Descriptions
// are [M], largely corroborated by a Candide-3 annotation list and Greta.
constexpr std::array<FeaturePointInfo, kNumFeaturePoints> kFeaturePoints = {{
    {2, 1, "2.1", "Bottom of the chin"},
    {2, 2, "2.2", "Middle point of inner upper lip contour"},
    {2, 3, "2.3", "Middle point of inner lower lip contour"},
    {2, 4, "2.4", "Left corner of inner lip contour"},
    {2, 5, "2.5", "Right corner of inner lip contour"},
    {2, 6, "2.6", "Midpoint between FP 2.2 and 2.4 in the inner upper lip contour"},
    {2, 7, "2.7", "Midpoint between FP 2.2 and 2.5 in the inner upper lip contour"},
    {2, 8, "2.8", "Midpoint between FP 2.3 and 2.4 in the inner lower lip contour"},
    {2, 9, "2.9", "Midpoint between FP 2.3 and 2.5 in the inner lower lip contour"},
    {2, 10, "2.10", "Chin boss"},
    {2, 11, "2.11", "Chin left corner"},
    {2, 12, "2.12", "Chin right corner"},
    {2, 13, "2.13", "Left corner of jaw bone"},
    {2, 14, "2.14", "Right corner of jaw bone"},
    {3, 1, "3.1", "Center of upper inner left eyelid"},
    {3, 2, "3.2", "Center of upper inner right eyelid"},
    {3, 3, "3.3", "Center of lower inner left eyelid"},
    {3, 4, "3.4", "Center of lower inner right eyelid"},
    {3, 5, "3.5", "Center of the pupil of left eye"},
    {3, 6, "3.6", "Center of the pupil of right eye"},
    {3, 7, "3.7", "Left corner of left eye"},
    {3, 8, "3.8", "Left corner of right eye"},
    {3, 9, "3.9", "Center of lower outer left eyelid"},
    {3, 10, "3.10", "Center of lower outer right eyelid"},
    {3, 11, "3.11", "Right corner of left eye"},
    {3, 12, "3.12", "Right corner of right eye"},
    {3, 13, "3.13", "Center of upper outer left eyelid"},
    {3, 14, "3.14", "Center of upper outer right eyelid"},
    {4, 1, "4.1", "Right corner of left eyebrow (inner)"},
    {4, 2, "4.2", "Left corner of right eyebrow (inner)"},
    {4, 3, "4.3", "Uppermost point of the left eyebrow"},
    {4, 4, "4.4", "Uppermost point of the right eyebrow"},
    {4, 5, "4.5", "Left corner of left eyebrow (outer)"},
    {4, 6, "4.6", "Right corner of right eyebrow (outer)"},
    {5, 1, "5.1", "Center of the left cheek"},
    {5, 2, "5.2", "Center of the right cheek"},
    {5, 3, "5.3", "Left cheek bone"},
    {5, 4, "5.4", "Right cheek bone"},
    {6, 1, "6.1", "Tip of the tongue"},
    {6, 2, "6.2", "Center of the tongue body"},
    {6, 3, "6.3", "Left border of the tongue"},
    {6, 4, "6.4", "Right border of the tongue"},
    {7, 1, "7.1", "Top of spine (centre of head rotation)"},
    {8, 1, "8.1", "Middle point of outer upper lip contour"},
    {8, 2, "8.2", "Middle point of outer lower lip contour"},
    {8, 3, "8.3", "Left corner of outer lip contour"},
    {8, 4, "8.4", "Right corner of outer lip contour"},
    {8, 5, "8.5", "Midpoint between FP 8.3 and 8.1 in outer upper lip contour"},
    {8, 6, "8.6", "Midpoint between FP 8.4 and 8.1 in outer upper lip contour"},
    {8, 7, "8.7", "Midpoint between FP 8.3 and 8.2 in outer lower lip contour"},
    {8, 8, "8.8", "Midpoint between FP 8.4 and 8.2 in outer lower lip contour"},
    {8, 9, "8.9", "Right high point of Cupid's bow"},
    {8, 10, "8.10", "Left high point of Cupid's bow"},
    {9, 1, "9.1", "Left nostril border"},
    {9, 2, "9.2", "Right nostril border"},
    {9, 3, "9.3", "Nose tip"},
    {9, 4, "9.4", "Bottom right edge of nose"},
    {9, 5, "9.5", "Bottom left edge of nose"},
    {9, 6, "9.6", "Right upper edge of nose bone"},
    {9, 7, "9.7", "Left upper edge of nose bone"},
    {9, 8, "9.8", "Top of the upper teeth"},
    {9, 9, "9.9", "Bottom of the lower teeth"},
    {9, 10, "9.10", "Bottom of the upper teeth"},
    {9, 11, "9.11", "Top of the lower teeth"},
    {9, 12, "9.12", "Middle lower edge of nose bone (or nose bump)"},
    {9, 13, "9.13", "Left lower edge of nose bone"},
    {9, 14, "9.14", "Right lower edge of nose bone"},
    {9, 15, "9.15", "Bottom middle edge of nose"},
    {10, 1, "10.1", "Top of left ear"},
    {10, 2, "10.2", "Top of right ear"},
    {10, 3, "10.3", "Back of left ear"},
    {10, 4, "10.4", "Back of right ear"},
    {10, 5, "10.5", "Bottom of left ear lobe"},
    {10, 6, "10.6", "Bottom of right ear lobe"},
    {10, 7, "10.7", "Lower contact point between left lobe and face"},
    {10, 8, "10.8", "Lower contact point between right lobe and face"},
    {10, 9, "10.9", "Upper contact point between left ear and face"},
    {10, 10, "10.10", "Upper contact point between right ear and face"},
    {11, 1, "11.1", "Middle border between hair and forehead"},
    {11, 2, "11.2", "Right border between hair and forehead"},
    {11, 3, "11.3", "Left border between hair and forehead"},
    {11, 4, "11.4", "Top of skull"},
    {11, 5, "11.5", "Hair thickness over FP 11.4"},
    {11, 6, "11.6", "Back of skull"},
}};

// Spec §4.1 ([V-faps] VisemeNameString; [X] uses the same numbering).
constexpr std::array<VisemeInfo, kNumVisemes> kVisemes = {{
    {0, "sil", "none (neutral face)", ""},
    {1, "PP", "p, b, m", "put, bed, mill"},
    {2, "FF", "f, v", "far, voice"},
    {3, "TH", "T, D", "think, that"},
    {4, "DD", "t, d", "tip, doll"},
    {5, "kk", "k, g", "call, gas"},
    {6, "CH", "tS, dZ, S", "chair, join, she"},
    {7, "SS", "s, z", "sir, zeal"},
    {8, "nn", "n, l", "lot, not"},
    {9, "RR", "r", "red"},
    {10, "aa", "A:", "car"},
    {11, "E", "e", "bed"},
    {12, "ih", "I", "tip"},
    {13, "oh", "Q", "top"},
    {14, "ou", "U", "book"},
}};

// Spec §4.2 ([V-faps] ExpressionNameString; descriptions as in the standard's table).
constexpr std::array<ExpressionInfo, kNumExpressions> kExpressions = {{
    {0, "neutral", "No expression."},
    {1, "joy", "The eyebrows are relaxed. The mouth is open and the mouth corners pulled back "
               "toward the ears."},
    {2, "sadness", "The inner eyebrows are bent upward. The eyes are slightly closed. The mouth "
                   "is relaxed."},
    {3, "anger", "The inner eyebrows are pulled downward and together. The eyes are wide open. "
                 "The lips are pressed against each other or opened to expose the teeth."},
    {4, "fear", "The eyebrows are raised and pulled together. The inner eyebrows are bent "
                "upward. The eyes are tense and alert."},
    {5, "disgust", "The eyebrows and eyelids are relaxed. The upper lip is raised and curled, "
                   "often asymmetrically."},
    {6, "surprise", "The eyebrows are raised. The upper eyelids are wide open, the lower "
                    "relaxed. The jaw is opened."},
}};

// Spec §7.1: [V-faps] FAPs::interpolateLR pairs.
constexpr std::array<std::array<int, 2>, 23> kLrPairs = {{
    {6, 7},   {8, 9},   {10, 11}, {12, 13}, {19, 20}, {21, 22}, {23, 24}, {25, 26},
    {27, 28}, {29, 30}, {31, 32}, {33, 34}, {35, 36}, {37, 38}, {39, 40}, {41, 42},
    {53, 54}, {55, 56}, {57, 58}, {59, 60}, {61, 62}, {65, 66}, {67, 68},
}};

// Spec §7.1: [X] FAPFile::adjustFAPs inner <-> outer lip rules. 12->59 and 13->60 are
// one-directional in Xface (inner to outer only); lip_counterpart() reports them both
// ways and the caller decides (codec/ interpolation fills both ways, as the standard
// recommends).
constexpr std::array<std::array<int, 2>, 10> kLipPairs = {{
    {4, 51}, {5, 52}, {8, 55}, {9, 56}, {10, 57}, {11, 58}, {6, 53}, {7, 54}, {12, 59}, {13, 60},
}};
// clang-format on

constexpr bool check_tables() {
  for (int i = 0; i < kNumFaps; ++i)
    if (kFaps[i].number != i + 1) return false;
  int n = 0;
  for (const FapGroup& g : kGroups) {
    if (g.first_fap != n + 1) return false;
    n = g.last_fap;
    for (int f = g.first_fap; f <= g.last_fap; ++f)
      if (kFaps[f - 1].group != g.number) return false;
  }
  return n == kNumFaps;
}
static_assert(check_tables(), "FAP table out of order or groups inconsistent");

}  // namespace

std::string_view unit_name(Unit u) {
  switch (u) {
    case Unit::kIRISD:
      return "IRISD";
    case Unit::kES:
      return "ES";
    case Unit::kENS:
      return "ENS";
    case Unit::kMNS:
      return "MNS";
    case Unit::kMW:
      return "MW";
    case Unit::kAU:
      return "AU";
    case Unit::kNone:
      return "na";
  }
  return "na";
}

std::string_view direction_name(Direction d) {
  switch (d) {
    case Direction::kUp:
      return "up";
    case Direction::kDown:
      return "down";
    case Direction::kLeft:
      return "left";
    case Direction::kRight:
      return "right";
    case Direction::kForward:
      return "forward";
    case Direction::kGrow:
      return "growing";
    case Direction::kRollUp:
      return "concave upward";
    case Direction::kNone:
      return "na";
  }
  return "na";
}

std::span<const FapInfo, kNumFaps> fap_table() {
  return kFaps;
}

const FapInfo& fap(int number) {
  assert(is_valid_fap(number));
  return kFaps[static_cast<size_t>(number - 1)];
}

std::optional<int> fap_by_name(std::string_view name) {
  for (const FapInfo& f : kFaps)
    if (f.name == name) return f.number;
  return std::nullopt;
}

std::span<const FapGroup, kNumGroups> fap_groups() {
  return kGroups;
}

const FapGroup& fap_group(int number) {
  assert(number >= 1 && number <= kNumGroups);
  return kGroups[static_cast<size_t>(number - 1)];
}

int lr_counterpart(int f) {
  for (const auto& p : kLrPairs) {
    if (p[0] == f) return p[1];
    if (p[1] == f) return p[0];
  }
  return 0;
}

int lip_counterpart(int f) {
  for (const auto& p : kLipPairs) {
    if (p[0] == f) return p[1];
    if (p[1] == f) return p[0];
  }
  return 0;
}

std::span<const FeaturePointInfo, kNumFeaturePoints> feature_points() {
  return kFeaturePoints;
}

std::optional<int> feature_point_index(int group, int index) {
  for (size_t i = 0; i < kFeaturePoints.size(); ++i)
    if (kFeaturePoints[i].group == group && kFeaturePoints[i].index == index)
      return static_cast<int>(i);
  return std::nullopt;
}

std::optional<int> feature_point_index(std::string_view name) {
  for (size_t i = 0; i < kFeaturePoints.size(); ++i)
    if (kFeaturePoints[i].name == name) return static_cast<int>(i);
  return std::nullopt;
}

std::span<const VisemeInfo, kNumVisemes> visemes() {
  return kVisemes;
}
std::span<const ExpressionInfo, kNumExpressions> expressions() {
  return kExpressions;
}

}  // namespace m4face::fapu
