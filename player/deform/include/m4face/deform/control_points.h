// The control-point design of a face (docs/method.md §5): which points drive each functional
// region's weighted DFFD. Computed from the feature points and regions for any face, then
// adjusted by the face file's overrides. Pure data: inspectable (`m4face face --json` can
// list it) and built once at load.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"

namespace m4face::deform {

enum class CpRole : uint8_t {
  kActive,     // driven from outside (FAP or muscle driver), usually a feature point
  kDependent,  // on a lip line between key (active) points: moved by Bézier interpolation
               // of the keys' displacements, computed by the deformer
  kBorder,     // on the border between moving and still skin: never moves, stops leaks
  kPassive,    // shared with a neighbouring region (intercrossed): moved by the DFFD of
               // `driver`, then controls `region`
};
std::string_view role_name(CpRole r);

struct ControlPoint {
  std::string name;  // unique in the design: "2.1" for a feature point, else descriptive
  face::Region region = face::Region::kRemainder;  // the region whose DFFD it controls
  CpRole role = CpRole::kActive;
  face::Region driver = face::Region::kCount;  // kPassive only: the region that moves it
  int32_t vertex = -1;               // direct point: the global vertex it sits on; -1: indirect
  std::array<double, 3> position{};  // neutral position, model units
  double weight = 1;                 // w_k > 0 in the weighted DFFD
  int feature_point = -1;            // index 0..83 into fapu::feature_points(), or -1
  // kDependent only: the displacement is sum_j bezier_weights[j] * displacement of point
  // bezier_keys[j] (indices into ControlPointDesign::points of kActive keys on the same
  // lip line, -1 for unused slots). The weights are the cubic Bezier (Catmull-Rom) basis
  // through the keys at the point's curve parameter; they sum to 1.
  std::array<int32_t, 4> bezier_keys{-1, -1, -1, -1};
  std::array<double, 4> bezier_weights{};
};

struct ControlPointDesign {
  std::vector<ControlPoint> points;

  // Index of the point called `name`, or -1.
  int find(std::string_view name) const;
  // Index of the active control point that sits on feature point `fp` (0..83), or -1.
  // The FAP driver moves feature points through this.
  int find_active_feature_point(int fp) const;
};

// Designs the control points of `face` from its feature points and regions, then applies
// FaceModel::control_point_overrides. Errors name the missing feature point or the bad
// override item. Safe on any FaceModel that passed the face loader's validation.
//
// The design (per region; docs/method.md §5):
// - kActive, direct: every feature point a FAP translates (2.1-2.10, 3.1-3.4, 4.x, 5.x,
//   6.x, 8.1-8.8, 9.1-9.3, 10.1-10.4) plus the points that ride a rigid motion (chin and
//   jaw corners 2.11-2.14 ride the jaw, outer lid centres 3.9/3.10/3.13/3.14 the lids).
//   The region is the region of the feature point's vertex. Also on each lid margin, two
//   points ("lid.upper_left.1", ...) at 1/4 and 3/4 of the parabola corner-centre-corner,
//   which take the lid's rotation.
// - kBorder, direct: eye corners (3.7, 3.8, 3.11, 3.12), hairline (11.1-11.3), ear
//   contacts (10.7-10.10), and vertices on the region's border with other regions (not
//   across the lip line, nor between regions joined by passive points), sampled
//   farthest-first at about 1/12 of the region size, away from the moving points, and
//   never in the sweep of a FAP (ahead of its feature point, closer than half the point's
//   travel at the limit of the FAP's range; control_points.cpp, Sweep; seams likewise).
// - kDependent, direct: between consecutive keys of the four lip lines (inner/outer,
//   upper/lower, from the right corner to the left), one point at the curve midpoint,
//   snapped to the nearest free vertex of the line's region; the Cupid's bow points 8.9
//   and 8.10 are dependents of the outer upper line. Likewise between consecutive keys of
//   the two brow lines (4.1-4.3-4.5, 4.2-4.4-4.6, "brow.4.1.1", ...), snapped to the nearest
//   free skin vertex of the forehead.
// - kPassive: between the lip corners and the cheeks (indirect, off the mesh: the chord
//   point between 8.3/8.4 and 5.1/5.2), between the chin corners and the cheeks
//   (indirect), between the eyebrow and the upper lid, the cheek bone and the lower lid,
//   and the upper lip and the nose base (direct, snapped into the driven region).
// Weights: 1 for active, dependent and border points, 0.75 for passive points.
//
// FaceModel::control_point_overrides, when not empty, is a JSON array of items:
//   {"name": "2.2", "weight": 2}                       change fields of a point
//   {"name": "lip.inner_upper.1", "remove": true}      remove a point (and dependents of it)
//   {"name": "my.point", "region": "cheek_left", "role": "border", "vertex": 812}
//   {"name": "p", "region": "cheek_left", "role": "passive", "driver": "upper_mouth",
//    "position": [x, y, z], "weight": 0.5}              add a point
// Fields: region and driver are region names (face::region_name), role is "active",
// "border" or "passive", vertex a vertex index (the position is the vertex's unless
// "position" is given), weight > 0. Unknown names with no region are errors. Errors are
// kSyntax (with the byte offset as Location::bit / 8 = byte) or kInvalid/kOutOfRange with
// Location::item = the point's name.
Result<ControlPointDesign> design_control_points(const face::FaceModel& face);

}  // namespace m4face::deform
