// Rigid-motion setup derived from the face at load: eyeball centres, the head pivot, the
// jaw hinge, the neck fade and the per-vertex motion class. Load-time code.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry.h"
#include "m4face/face/face_model.h"

namespace m4face::deform {

enum class VertexMotion : uint8_t {
  kStill,    // no DFFD, no rigid motion of its own (upper teeth, undriven regions)
  kDffd,     // skin: weighted DFFD
  kJaw,      // lower teeth: rigid with the jaw
  kDffdJaw,  // tongue: its own DFFD, then carried by the jaw
  kEyeLeft,  // eyeballs: rotation about their centres
  kEyeRight,
};

struct IrisVertex {
  uint32_t vertex = 0;
  float radius = 0;  // distance from the eye centre
  float angle = 0;   // angle from the eye's forward axis, radians
  Vec3 tangent{};    // unit direction away from the axis, perpendicular to it
};

// The jaw hinge's least depth behind the chin per unit of its height above it (see
// make_rigid_setup()).
inline constexpr double kJawDepthPerDrop = 1.0;

struct RigidSetup {
  std::array<Vec3, 2> eye_centre{};  // [0] the face's left eye
  std::array<double, 2> eye_radius{};
  std::array<Vec3, 2> eye_axis{};      // forward (gaze) direction in the neutral pose
  std::array<double, 2> iris_angle{};  // half-angle of the iris seen from the centre
  std::vector<IrisVertex> iris[2];
  Vec3 pivot{};  // head rotation centre (7.1)
  Vec3 hinge{};  // jaw hinge (an x-parallel axis through this point)
  Vec3 chin{};   // FP 2.1, whose downward displacement is jaw_open
  std::array<Vec3, 2> upper_lid{}, lower_lid{};  // FP 3.1/3.2 and 3.3/3.4
  std::array<double, 2> lid_split_y{};           // above: upper lid, below: lower lid
  std::vector<float> head_weight;  // #V: 1 rotates fully with the head, 0 stays (neck base)
  // The largest head angle (rad) the neck takes by bending: beyond it the neck would fold
  // its inner side, and the rest of the turn takes the whole neck, base included.
  double neck_bend = 0;
  std::vector<VertexMotion> motion;  // #V
};

// Sphere fit (algebraic least squares) of the points; falls back to their centroid and
// mean distance when the fit is ill-conditioned. Returns false for no points.
bool fit_sphere(const std::vector<Vec3>& points, Vec3& centre, double& radius);

// Rule (issue 15, jaw and lower lip, sideways): the shares {toward +x, toward -x} of the
// jaw's sideways shift (shift_jaw) that the active point on feature point `fp` (index into
// fapu::feature_points(), or -1) at neutral position `p` rides: less than 1 for the keys
// of the lower lip lines, which must not pass the mouth's corners; {1, 1} for the chin and
// jaw points. The rule is written at the definition.
std::array<double, 2> jaw_shift_shares(const face::FaceModel& face, int fp, const Vec3& p);

// `dffd_region[r]` tells which regions have a DFFD plan.
RigidSetup make_rigid_setup(const face::FaceModel& face,
                            const std::array<bool, face::kNumRegions>& dffd_region);

}  // namespace m4face::deform
