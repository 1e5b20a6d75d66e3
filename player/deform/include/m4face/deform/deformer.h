// The deformation engine (docs/method.md §3-§4): per functional region, weighted Dirichlet
// free-form deformation with Sibson coordinates, mixed with rigid motion of the head,
// eyeballs, jaw and teeth, and hybrid motion of eyelids and lower lip.
//
// Create once per face (coefficients are computed at load, or read from the cache), then
// call apply() once per frame: it writes into the caller's arrays and allocates nothing.
//
// The weighted DFFD implemented (docs/method.md §4, rational form): for a vertex v of region R
// with Sibson coordinates u_k (CGAL, natural neighbours among R's control points and 8
// fixed box corners enclosing R, pushed outwards by slightly different amounts),
//     v' = v + sum_k w_k u_k dp_k / sum_k w_k u_k,
// w_k = ControlPoint::weight (1 for the box corners). The normalised coefficients
// c_k = w_k u_k / sum_j w_j u_j are computed once per region and stored as compressed
// sparse rows (box and border points, which never move, are dropped). A vertex that is a
// direct control point has u = 1 on it and follows it exactly. Each vertex moves only by
// its own region's points; motion crosses regions only through passive points, which
// take their driver region's DFFD first (regions run in a fixed order, drivers first).
// Then the rigid motion: lower teeth and tongue with the jaw (rotation about an x axis
// through the hinge near the ears, 10.7/10.8), eyeballs about their sphere-fit centres,
// and the whole head about 7.1, faded smoothly to nothing from the chin down to the
// lowest vertex (the neck base stays) when the face has a neck long enough to bend (at
// least 30% of the head's height above the chin); a shorter stub turns with the head.
// A neck vertex turns by its fraction of the head's angle about the head's axis, along an
// arc (so a half turn twists the neck instead of squashing it).
//
// Between the DFFD and the rigid motion, the fold guard relaxes the skin where the frame
// squeezed triangles flat or turned them over (a lip corner pulled past its neighbour, an
// ear or a brow at the range limit), within the regions that moved, the moving feature
// points held; it keeps nothing that folds more than the DFFD did, and its time is
// bounded. Its steps (an untangling pass first, then smooth fills of the displacement
// where skin stays turned over, then the untangler again) and limits are described in
// src/fold_guard.h, the authority as it changes; docs/method.md §4 in brief.
// DeformSettings::fold_guard turns it off.
//
// Thread safety: one Deformer per thread (apply() uses internal scratch arrays).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "m4face/deform/control_points.h"
#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"

namespace m4face::deform {

// Rigid and hybrid motion of one frame, in physical terms (the FAP driver converts FAP
// values and their sign conventions into these). Angles are radians, right-handed about
// the face's axes (x: the face's left, y: up, z: forward), so a positive pitch turns the
// face down, a positive yaw turns it to its left, a positive roll tilts its top to its
// right. Lengths are model units. Index [0] is the face's left, [1] its right.
struct RigidMotion {
  // The head (every part) about the pivot at the top of the spine (feature point 7.1).
  double head_pitch = 0, head_yaw = 0, head_roll = 0;
  // Eyeballs about their centres; thrust along +z; pupil_scale 1 = neutral pupil size.
  std::array<double, 2> eye_yaw{}, eye_pitch{}, eye_thrust{};
  std::array<double, 2> pupil_scale{1, 1};
  // The jaw: `jaw_open` is the downward displacement of the chin point (FP 2.1), realised
  // as a rotation about the jaw hinge that carries the lower teeth, tongue, and (hybrid)
  // the lower lip and chin; thrust along +z and shift along +x translate it.
  double jaw_open = 0, jaw_thrust = 0, jaw_shift = 0;
  // Eyelids (hybrid): downward displacement of the upper lid point (FP 3.1 / 3.2) and
  // upward displacement of the lower lid point (FP 3.3 / 3.4), realised as a rotation of
  // the lid's control points about the eyeball centre; the lid skin follows by DFFD.
  std::array<double, 2> upper_lid_close{}, lower_lid_close{};
};

// One input of Deformer::apply() that a driver moves between two limits (a FAP's range),
// for which the deformer prepares corrective shapes at load (docs/method.md §4, "Corrective
// shapes"): at each limit, the fold guard's correction of that input alone. Per frame the
// shape of each input adds s(t) of itself, t = the input's value / its limit, s(t) = t^2
// up to 1 (held at 1 beyond), before the frame's fold guard, so that the guard's correction
// grows with the motion from the first step of a ramp instead of switching on late.
struct CorrectiveChannel {
  enum class Input : uint8_t {
    kPoint,          // displacements[3 control_point + axis]
    kJawOpen,        // RigidMotion::jaw_open
    kJawThrust,      // RigidMotion::jaw_thrust
    kJawShift,       // RigidMotion::jaw_shift
    kUpperLidClose,  // RigidMotion::upper_lid_close[side]
    kLowerLidClose,  // RigidMotion::lower_lid_close[side]
  };
  Input input = Input::kPoint;
  uint32_t control_point = 0;  // kPoint: an active point of the design
  uint8_t axis = 0;            // kPoint: 0 x, 1 y, 2 z
  uint8_t side = 0;            // lids: 0 the face's left, 1 its right
  // The input's value at its two limits (model units): positive > 0 > negative, or 0 when
  // the input does not go that way.
  double positive = 0, negative = 0;
};

// The channel's input in a frame of Deformer::apply().
double corrective_input(const CorrectiveChannel& channel, std::span<const double> displacements,
                        const RigidMotion& rigid);

// One corrective shape a deformer made at load (Deformer::corrective_shape): the fold
// guard's correction of its channel alone at the channel's positive (negative = false) or
// negative limit, before the rigid motion. A frame adds w times it (w: the shape's weight
// in that frame, Deformer::corrective_weights), the vertices held in that frame excepted,
// and where several shapes meet their sum is capped at the longest of them.
struct CorrectiveShape {
  uint32_t channel = 0;  // index into Deformer::corrective_channels()
  bool negative = false;
  std::span<const uint32_t> vertices;  // the vertices it moves
  std::span<const float> delta;        // 3 per vertex, model units
};

struct DeformSettings {
  // Non-real-time (default): coefficients computed once. Real-time: a region's
  // coefficients are recomputed when one of its control points has moved more than
  // `realtime_threshold` (model units; 0 = 5% of the region's size) since the last
  // computation.
  bool realtime = false;
  double realtime_threshold = 0;
  // Folder for the coefficient cache (keyed by a hash of the face and the design);
  // empty: no cache. A cache file that does not match the face and design, or fails its
  // checksum, is ignored and rewritten; a missing folder is created. The m4face commands
  // pass the user's cache folder ($XDG_CACHE_HOME/m4face, ~/.cache/m4face, --cache-dir).
  std::string cache_dir;
  // Use the plain scalar reference implementation of apply() (per region, in double)
  // instead of the fast path. Real-time mode always uses it. For tests. The fast path
  // computes in float, 4 lanes per vertex (baseline SSE2 or AVX2, chosen per CPU), skips
  // the sums of regions none of whose points moved and the normals none of whose sources
  // moved; it matches the reference within 1e-5 of the head's size in positions and 1e-3
  // in normals (tests/deform), and without rigid motion a direct point's vertex exactly.
  bool scalar_reference = false;
  // One global DFFD over every deformable vertex, with all active, dependent and border
  // points and no regions (passive points are dropped). For comparison benchmarks only.
  bool global_dffd = false;
  // The fold guard (fold_guard.h): relaxes skin that a frame squeezes flat or folds over,
  // before the rigid head motion. Off only to measure what the DFFD alone does.
  bool fold_guard = true;
  // The eye clearance (docs/method.md §4): skin that a frame moves into an eyeball is
  // carried out of it along the eyeball's normal. Off only to measure what the DFFD does.
  bool eye_clearance = true;
  // Inputs to prepare corrective shapes for (used only with the fold guard on). The FAP
  // driver fills them from the standard's FAP ranges (drive::corrective_channels).
  std::vector<CorrectiveChannel> correctives;
};

// The folder next to the face file (FaceModel::source). Empty when the face has no
// source file (a procedural face). The m4face commands no longer keep the coefficient
// cache there (the folder may be read-only or shared); they use the user's cache folder.
std::string cache_dir_next_to(const face::FaceModel& face);

class Deformer {
 public:
  // Computes (or loads from the cache) every region's Sibson coefficients.
  static Result<std::unique_ptr<Deformer>> create(const face::FaceModel& face,
                                                  const ControlPointDesign& design,
                                                  const DeformSettings& settings = {});
  virtual ~Deformer() = default;

  virtual const ControlPointDesign& design() const = 0;
  size_t control_point_count() const { return design().points.size(); }

  // One frame. `displacements`: #C by 3, model units, in the neutral (pre-rigid) frame,
  // indexed like design().points; only kActive entries are read, the others are
  // computed. `positions_out`: #V by 3; `normals_out`: #V by 3, or empty to skip normals.
  // Allocates nothing (in real-time mode a recomputation may allocate).
  // Preconditions: displacements.size() == 3 * #C, positions_out.size() == 3 * #V,
  // normals_out.size() is 0 or 3 * #V; otherwise nothing is written.
  void apply(std::span<const double> displacements, const RigidMotion& rigid,
             std::span<float> positions_out, std::span<float> normals_out) {
    apply(displacements, rigid, displacements, rigid, positions_out, normals_out);
  }
  // The same, with the corrective shapes (DeformSettings::correctives) weighed by
  // `corrective_displacements` (#C by 3) and `corrective_rigid` instead: the part of the
  // motion their channels stand for. A shape is the fold guard's correction of one
  // channel moving alone; a driver that adds motion of another kind on top (the muscle
  // driver's contractions, drive::Driver::apply with `extra`) names only its own FAPs'
  // motion here, so that no shape is added to a pose it was not made for (muscle anger at
  // x2 folded 2 skin triangles that way). Preconditions as above, and
  // corrective_displacements.size() == displacements.size().
  virtual void apply(std::span<const double> displacements, const RigidMotion& rigid,
                     std::span<const double> corrective_displacements,
                     const RigidMotion& corrective_rigid, std::span<float> positions_out,
                     std::span<float> normals_out) = 0;

  // True when create() read the coefficients from the cache instead of computing them.
  virtual bool loaded_from_cache() const { return false; }
  // Real-time mode: how many region coefficient recomputations apply() has done so far.
  virtual int64_t recomputations() const { return 0; }

  // The corrective shapes made (or read) at load (DeformSettings::correctives; none with
  // the fold guard off), their channels, and each shape's weight in the last apply():
  // the frame rule's own (player/deform/src/correctives.h), 0 for a shape that did not act.
  // For exporters that carry the shapes as morph targets (the glTF rig).
  virtual std::span<const CorrectiveChannel> corrective_channels() const { return {}; }
  virtual size_t corrective_shape_count() const { return 0; }
  virtual CorrectiveShape corrective_shape(size_t /*i*/) const { return {}; }
  virtual std::span<const double> corrective_weights() const { return {}; }
};

}  // namespace m4face::deform
