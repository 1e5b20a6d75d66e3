// The FAP -> motion routing table (docs/method.md §6 step 3-4): for every low-level FAP 3-68,
// what it moves (a feature point's active control point, or a field of
// deform::RigidMotion), along which axis, in which unit, and how its negative values are
// treated. Derived from the FAP table (fapu::fap_table(): feature point, positive
// direction, unit, uni/bidirectional, docs/formats.md §1), so nothing is
// retyped. Pure data: read-only after construction, safe from any thread.
//
// Frame: MPEG-4's, y up, the face looks along +z, the face's own left is +x. "Left" and
// "right" in FAP names are the face's own.
//
// Unidirectional FAPs (3 open_jaw, 14 thrust_jaw, 41/42 lift_cheek, 47 tongue_roll): the
// standard gives them the range 0..max (GPAC's BIFS bounds b_min = 0, Greta's 0..max), so
// they act only in their positive direction. A negative value is outside the standard's
// range; the driver treats it as 0 (the point stays at neutral: a jaw cannot close past
// closed) and warns once per FAP.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "m4face/fapu/fapu.h"
#include "m4face/fapu/tables.h"

namespace m4face::drive {

// What a FAP drives.
enum class Target : uint8_t {
  kPoint,       // translates the active control point on `feature_point` along `axis`
  kJawOpen,     // RigidMotion::jaw_open (component of the motion along -y)
  kJawThrust,   // RigidMotion::jaw_thrust (along +z)
  kJawShift,    // RigidMotion::jaw_shift (along +x)
  kUpperLid,    // RigidMotion::upper_lid_close[side] (along -y)
  kLowerLid,    // RigidMotion::lower_lid_close[side] (along +y)
  kEyeYaw,      // RigidMotion::eye_yaw[side]: rotation about `axis` (right-handed)
  kEyePitch,    // RigidMotion::eye_pitch[side]
  kEyeThrust,   // RigidMotion::eye_thrust[side] (along +z)
  kPupil,       // RigidMotion::pupil_scale[side]
  kHeadPitch,   // RigidMotion::head_pitch: rotation about `axis`
  kHeadYaw,     // RigidMotion::head_yaw
  kHeadRoll,    // RigidMotion::head_roll
  kTongueRoll,  // rotation of 6.3 by +angle and 6.4 by -angle about `axis` through their
                // midpoint: displacements of their control points (a U shape)
};
std::string_view target_name(Target t);

// Physical axis of each RigidMotion field: the field's value is the FAP's motion projected
// on this axis (translations) or its rotation about this axis (rotations).
std::array<double, 3> target_field_axis(Target t);

struct Route {
  int fap = 0;  // 3..68
  Target target = Target::kPoint;
  int feature_point = -1;  // 0..83: the point that moves (and that conformance measures);
                           // for head rotations 7.1 (the pivot), for tongue roll 6.3
  int side = -1;           // 0 the face's left, 1 its right, -1 neither
  // kPoint and rigid translations: the unit vector of the FAP's positive direction.
  // Rotations: the right-handed rotation axis of a positive value. Pupil: unused (0).
  std::array<double, 3> axis{};
  fapu::Unit unit = fapu::Unit::kNone;
  bool unidirectional = false;  // negative values are treated as 0 (see above)
};

// Index fap - 1; entries 0 and 1 (FAPs 1 and 2, high level) have fap = 0 and are unused.
using RoutingTable = std::array<Route, fapu::kNumFaps>;

// The project's routing of every FAP 3-68 by its definition in fapu::fap_table().
// Translations: up (0,1,0), down (0,-1,0), left (1,0,0), right (-1,0,0), forward (0,0,1).
// Rotations (right-handed): eyeball and head yaw "left" about +y, pitch "down" about +x,
// head roll "right" (top towards the face's right) about +z, tongue roll "concave upward"
// about +z for the left border 6.3 (6.4 mirrors it).
const RoutingTable& standard_routing();

// The largest |value| of FAP `fap`'s range (3..68, FAP units): the FAP table's intra range
// i_max for translations, i_max x QP for rotations (the table's ranges are in quantised
// units, spec §1.2), 300 x QP for the tongue roll; conformance's range (conformance_range).
double standard_range(int fap);

// The physical amount of a FAP value: value (FAP units) x FAPU, in model units or
// radians; unidirectional negative values give 0.
double physical_amount(const Route& route, double value, const fapu::Fapus& fapus);

}  // namespace m4face::drive
