// The control-point design of a face (METHOD.md §5): which points drive each functional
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
  int32_t vertex = -1;  // direct point: the global vertex it sits on; -1: indirect
  std::array<double, 3> position{};  // neutral position, model units
  double weight = 1;                 // w_k > 0 in the weighted DFFD
  int feature_point = -1;            // index 0..83 into fapu::feature_points(), or -1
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
Result<ControlPointDesign> design_control_points(const face::FaceModel& face);

}  // namespace m4face::deform
