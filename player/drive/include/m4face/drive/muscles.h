// The muscle driver (docs/method.md §6, the seed paper §4.2): Waters' linear muscles, two
// sphincters and the jaw, as a second high-level driver beside FAP streams.
//
// The model. Every muscle acts on points at their neutral positions, and the displacements
// of all muscles add (order does not matter, mirrored muscles give mirrored motion).
//
// Linear muscle (Waters 1987): attachment O (on bone), insertion I (in the skin), zone
// half-angle alpha about O->I, fall-off start Rs and finish Rf (distances from O, model
// units, 0 < Rs < Rf), tension tau (a gain, default 1). A point p at distance D = |p - O|,
// at angle beta from O->I, moves under contraction c by
//     dp = -min(k c tau dA dF, kMaxStrain) (p - O)                      k = kStrain
//     dA = (cos beta - cos alpha) / (1 - cos alpha)   if beta <= alpha, else 0
//     dF = cos((1 - D / Rs) pi/2)                      if D < Rs   (0 at O, 1 at Rs)
//          cos((D - Rs) / (Rf - Rs) pi/2)              if Rs <= D < Rf, else 0
// which is the paper's dp = -delta c (p - O), delta = dA dF, with Waters' own cosine
// radial fall-off in both of his zones, scaled by k = 0.25: at c = 1 a point at the peak
// of the fall-off moves a quarter of its distance towards O, about what the zygomatic
// major does in a broad smile (1 cm of its 5 cm). Contraction c is >= 0; values above 1
// are allowed (Waters' expression files use them) up to kMaxContraction = 3, and the
// strain k c tau dA dF is capped at kMaxStrain = 0.9 so that no point reaches O.
//
// Sphincter (orbicularis oris, orbicularis oculi): an ellipsoidal zone about a centre C
// with semi-axes (a, b, d) along x, y, z; for r = |((p-C).x / a, (p-C).y / b, (p-C).z / d)|
//     f  = 1 if r <= s, cos((r - s) / (1 - s) pi/2) if s < r < 1, else 0   (s = Rs / Rf)
//     dp = -min(k c tau f, kMaxStrain) ((p-C).x, (p-C).y, 0) + c tau f purse (0, 0, 1)
// so the zone draws in towards the centre in the face's plane (the mouth narrows and
// closes, the eye squints) and, with purse > 0, pushes forward (the lips purse).
//
// Jaw: not a muscle but a rigid channel. Contraction c opens the jaw by c x tau model units
// of chin descent (RigidMotion::jaw_open); the default tau is MNS0, so c = 1 is a wide
// opening (FAP 3 open_jaw = 1024).
//
// Two ways to move the skin (MuscleMode):
// - kControlPoints, the paper's: each muscle moves only the active control points of the
//   face's design (deform/control_points.h) inside its zone; the weighted DFFD then moves
//   the skin, through the deformation engine unchanged.
// - kClassicWaters: each muscle moves every skin vertex (parts of kind skin and other) in
//   its zone directly, as Waters did; for comparison and the benchmark. The jaw and any
//   FAPs still go through the engine, and the muscle displacements are added after it (in
//   the model's frame, so under a head rotation they do not turn with the head).
//
// Muscles and FAPs in one frame: both give displacements of the active control points,
// in the neutral frame; the frame's displacement of a point is the sum of the two (a FAP
// stream's speech plus a muscle expression's smile), and the jaw opening is the FAPs'
// open_jaw plus the jaw channel's. Nothing is clamped after the sum; the fold guard of
// the engine still relaxes folded skin.
#pragma once

#include <array>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/drive/driver.h"
#include "m4face/drive/fap_values.h"
#include "m4face/face/face_model.h"
#include "m4face/face/vec3.h"
#include "m4face/fapu/result.h"

namespace m4face::drive {

using Vec3 = face::Vec3;  // m4face/face/vec3.h

inline constexpr double kStrain = 0.25;
inline constexpr double kMaxStrain = 0.9;
inline constexpr double kMaxContraction = 3;

enum class MuscleKind : uint8_t { kLinear, kSphincter, kJaw };
std::string_view muscle_kind_name(MuscleKind k);  // "linear", "sphincter", "jaw"

// Which lip a muscle acts on. The lips touch at rest, so a zone around an upper-lip
// insertion also holds the inner lower lip (2.3 lies about 1 mm below 2.2): pulled up with
// the upper lip while its outer contour stays, the lower lip grew by half its height (the
// swollen lips of the first contact sheet). A muscle of one lip moves no point of the other
// lip's region (face::Region kUpperMouth, or kLowerMouth: lower lip, chin and jaw).
enum class MuscleLip : uint8_t { kBoth, kUpper, kLower };
std::string_view muscle_lip_name(MuscleLip l);  // "both", "upper", "lower"

struct Muscle {
  std::string name;
  MuscleKind kind = MuscleKind::kLinear;
  // Linear: O and I. Sphincter: attachment is the centre C, insertion unused (= C).
  Vec3 attachment{};
  Vec3 insertion{};
  double zone_angle_deg = 40;        // linear: alpha, in (0, 180)
  double falloff_start = 0;          // linear: Rs; sphincter: s x Rf with Rf = 1
  double falloff_finish = 1;         // linear: Rf
  double tension = 1;                // gain tau > 0; the jaw: chin descent at c = 1
  Vec3 semi_axes{1, 1, 1};           // sphincter: (a, b, d), model units
  double purse = 0;                  // sphincter: forward push at c = 1, model units
  MuscleLip lip = MuscleLip::kBoth;  // the lip it acts on (JSON "lip")
};

// Checks one muscle's geometry (finite numbers, alpha in (0, 180), 0 < Rs < Rf,
// attachment != insertion, tension > 0, positive semi-axes). The error names the field.
Status validate_muscle(const Muscle& m);

struct MuscleSet {
  std::vector<Muscle> muscles;
  // Index of the muscle called `name` (case-insensitive), or -1.
  int find(std::string_view name) const;
  size_t size() const { return muscles.size(); }
};

// The displacement of a point at neutral position p when muscle m contracts by c (the
// formulas above; the jaw gives 0). Allocates nothing.
Vec3 muscle_displacement(const Muscle& m, double c, const Vec3& p);
// True when p lies in the muscle's zone (a displacement there is non-zero for c > 0,
// apart from the zone's boundary and O itself).
bool in_muscle_zone(const Muscle& m, const Vec3& p);

// The default muscle set of `face`, computed from its feature points and FAPUs (see
// src/muscle_default.cpp for each muscle's anatomy): Waters' 18 linear muscles by his
// names (Left_/Right_ Zygomatic_Major, Angular_Depressor, Frontalis_Inner,
// Frontalis_Major, Frontalis_Outer, Labi_Nasi, Inner_Labi_Nasi, Lateral_Corigator,
// Secondary_Frontalis), Left_/Right_ Risorius, Depressor_Labii_Inferioris,
// Levator_Labii_Superioris and Mentalis, the sphincters Orbicularis_Oris and
// Left_/Right_Orbicularis_Oculi, and Jaw. Left_ is the face's own left (+x, MPEG-4).
// kMissing when a feature point it needs is absent.
Result<MuscleSet> default_muscle_set(const face::FaceModel& face);

// A muscle expression: contractions of named muscles at full strength.
struct MuscleExpression {
  std::string name;
  std::vector<std::pair<std::string, double>> activations;
};
struct MuscleExpressions {
  std::vector<MuscleExpression> expressions;
  int find(std::string_view name) const;  // case-insensitive, or -1
  // Adds or replaces (by name) every expression of `other`.
  void merge(const MuscleExpressions& other);
};
// happiness, anger, surprise, sadness, fear, disgust (src/muscle_default.cpp), in terms of
// the default set's names.
const MuscleExpressions& builtin_expressions();
// The FAP 2 expression number (spec §4.2: 1 joy .. 6 surprise) of a built-in expression
// name (happiness = joy), or 0.
int fap_expression_number(std::string_view name);

// Adds weight x the expression's activations to `contractions` (indexed like `set`).
// kMissing naming the muscle when the expression uses one the set lacks.
Status add_muscle_expression(const MuscleSet& set, const MuscleExpression& e, double weight,
                             std::span<double> contractions);

enum class MuscleMode : uint8_t { kControlPoints, kClassicWaters };

// FAP driver + muscles, for one face.
class MuscleDriver {
 public:
  // Builds the FAP Driver (control points, deformer) and each muscle's zone lists.
  static Result<std::unique_ptr<MuscleDriver>> create(const face::FaceModel& face, MuscleSet set,
                                                      const DriverSettings& settings = {},
                                                      MuscleMode mode = MuscleMode::kControlPoints);

  // One frame: `contractions` (one per muscle of set(), clamped to 0..kMaxContraction;
  // NaN counts as 0) plus resolved FAP values. `positions_out` #V by 3, `normals_out`
  // #V by 3 or empty. Allocates nothing. contractions.size() must be set().size().
  void apply(std::span<const double> contractions, const FapValues& faps,
             std::span<float> positions_out, std::span<float> normals_out);

  // The muscles' own part of apply(): contractions -> control-point (or, classic, vertex)
  // displacements and the jaw opening, without the deformation engine. Allocates nothing.
  void evaluate(std::span<const double> contractions);

  const MuscleSet& set() const { return set_; }
  MuscleMode mode() const { return mode_; }
  Driver& fap_driver() { return *driver_; }
  // The muscles' part of the last apply(): #C by 3 active control-point displacements
  // (kControlPoints) and the jaw opening.
  std::span<const double> muscle_displacements() const { return muscle_cp_; }
  double muscle_jaw_open() const { return jaw_open_; }
  // The low-level FAP values that best reproduce the last apply()'s muscle motion of the
  // feature points, for --write-fap: least squares per frame over every FAP that
  // translates a feature point (standard_routing()), the eyelid FAPs 19-22 (along y),
  // and open_jaw for the jaw channel.
  // The FAPs of one point move it along orthogonal axes, so the least-squares values are
  // the projections of the point's muscle displacement (pre-rigid: of its active control
  // point, or of its vertex in classic mode) on the FAP axes, divided by the FAPU; what
  // no FAP can express (a lip corner's depth, say) is the residual. Values are in FAP
  // units, not rounded. Allocates nothing.
  void fit_faps(FapValues& out) const;
  // The muscle's zone members: control-point indices (kControlPoints) or vertex indices.
  std::span<const uint32_t> zone(size_t muscle) const;

 private:
  MuscleDriver() = default;
  const face::FaceModel* face_ = nullptr;
  std::unique_ptr<Driver> driver_;
  MuscleSet set_;
  MuscleMode mode_ = MuscleMode::kControlPoints;
  std::vector<Vec3> points_;                 // neutral positions of the candidate points
  std::vector<uint32_t> zone_start_, zone_;  // CSR: muscle -> members (indices into points_)
  std::vector<uint32_t> point_index_;        // points_ -> control point or vertex index
  std::vector<face::Region> point_region_;   // points_ -> the region it lies in
  std::vector<double> muscle_cp_;            // #C by 3
  std::vector<double> vertex_disp_;          // classic: #V by 3 of the last apply()
  double jaw_open_ = 0;
};

// Recomputes area-weighted unit vertex normals of `face`'s triangles at `positions`
// (allocation-free; `normals` #V by 3).
void recompute_normals(const face::FaceModel& face, std::span<const float> positions,
                       std::span<float> normals);

}  // namespace m4face::drive
