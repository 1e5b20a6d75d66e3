// Internals of the control-point design shared by the design and the deformer.
#pragma once

#include <array>
#include <string_view>

#include "m4face/deform/control_points.h"

namespace m4face::deform {

// Regions deformed by DFFD: every region but the rigid eyeballs and teeth.
bool is_dffd_region(face::Region r);

// The four basis weights of a Catmull-Rom segment written as a cubic Bezier, at t in
// [0, 1], for the keys (k[i-1], k[i], k[i+1], k[i+2]); they sum to 1.
std::array<double, 4> catmull_rom_weights(double t);

// Applies the override items of `json_text` (see design_control_points) to `design`.
// Safe on untrusted text.
Status apply_control_point_overrides(std::string_view json_text, const face::FaceModel& face,
                                     ControlPointDesign& design);

}  // namespace m4face::deform
