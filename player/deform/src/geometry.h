// Rotation helpers for the deformation engine, on player/face's Vec3 (no allocation).
#pragma once

#include <array>
#include <cmath>
#include <numbers>

#include "m4face/face/vec3.h"

namespace m4face::deform {

// The vector type and its arithmetic are player/face's (m4face/face/vec3.h).
using face::cross;
using face::dot;
using face::norm;
using face::Vec3;
using face::operator+;
using face::operator-;
using face::operator*;
using Mat3 = std::array<double, 9>;  // row-major

inline Vec3 mul(const Mat3& m, const Vec3& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}
inline Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    }
  }
  return r;
}
inline constexpr Mat3 kIdentity{1, 0, 0, 0, 1, 0, 0, 0, 1};

// Right-handed rotations about the face's axes (x: the face's left, y: up, z: forward).
// A positive angle about x turns +z towards -y (the face looks down); about y, +z towards
// +x (the face turns to its left); about z, +y towards -x (the top tilts to its right).
inline Mat3 rotation_x(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {1, 0, 0, 0, c, -s, 0, s, c};
}
inline Mat3 rotation_y(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, 0, s, 0, 1, 0, -s, 0, c};
}
inline Mat3 rotation_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

// The rotation R_y(yaw) R_x(pitch) R_z(roll) as a unit axis and an angle in [0, pi]
// (through quaternions, so that a half turn has a well-defined axis too).
inline void head_axis_angle(double yaw, double pitch, double roll, Vec3* axis, double* angle) {
  using Q = std::array<double, 4>;  // w, x, y, z
  auto mulq = [](const Q& a, const Q& b) {
    return Q{a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
             a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
             a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
             a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
  };
  const Q qy{std::cos(yaw / 2), 0, std::sin(yaw / 2), 0};
  const Q qx{std::cos(pitch / 2), std::sin(pitch / 2), 0, 0};
  const Q qz{std::cos(roll / 2), 0, 0, std::sin(roll / 2)};
  Q q = mulq(qy, mulq(qx, qz));
  if (q[0] < 0) q = {-q[0], -q[1], -q[2], -q[3]};
  const double s = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  *angle = 2 * std::atan2(s, q[0]);
  *axis = s > 0 ? Vec3{q[1] / s, q[2] / s, q[3] / s} : Vec3{1, 0, 0};
}

// Rodrigues: `v` turned by `angle` about the unit `axis`.
inline Vec3 rotate_about(const Vec3& axis, double angle, const Vec3& v) {
  const double c = std::cos(angle), s = std::sin(angle);
  const Vec3 kxv = cross(axis, v);
  const double kv = dot(axis, v);
  return {v[0] * c + kxv[0] * s + axis[0] * kv * (1 - c),
          v[1] * c + kxv[1] * s + axis[1] * kv * (1 - c),
          v[2] * c + kxv[2] * s + axis[2] * kv * (1 - c)};
}

// The angle of a rotation about an x-parallel axis through `centre` that moves `point`'s
// y by `dy`, the solution nearest to zero; clamped to the reachable range.
inline double x_rotation_for_dy(const Vec3& centre, const Vec3& point, double dy) {
  const double y = point[1] - centre[1], z = point[2] - centre[2];
  const double rho = std::hypot(y, z);
  if (rho <= 0 || dy == 0) return 0;
  // y cos(t) - z sin(t) = rho cos(t + psi) with psi = atan2(z, y).
  const double psi = std::atan2(z, y);
  const double c = std::fmax(-1.0, std::fmin(1.0, (y + dy) / rho));
  const double a = std::acos(c);
  const double t1 = a - psi, t2 = -a - psi;
  auto wrap = [](double t) { return std::remainder(t, 2 * std::numbers::pi); };
  const double w1 = wrap(t1), w2 = wrap(t2);
  return std::fabs(w1) <= std::fabs(w2) ? w1 : w2;
}

// The change of `point`'s y under a rotation by `angle` about an x-parallel axis through
// `centre` (the forward map of x_rotation_for_dy).
inline double x_rotation_dy(const Vec3& centre, const Vec3& point, double angle) {
  const double y = point[1] - centre[1], z = point[2] - centre[2];
  return y * std::cos(angle) - z * std::sin(angle) - y;
}

// Rule (issue 15, a lid opening past neutral): the angle a lid turns about the eyeball
// centre to move its centre point `point` (3.1-3.4) by `dy`. Closing (dy towards the
// other lid, `opening` the sign of the opening direction: +1 upper lid, -1 lower lid) the
// lid slides over the globe exactly: x_rotation_for_dy. Opening, the angle grows linearly
// in dy at the slope it has at neutral (dy / -z, z the point's depth in front of the
// centre), so the two join C1 at 0; the rest of dy is the lid's residual translation
// (FrameRigid::lid_residual). The exact slide has no bounded slope there: a lid raised
// towards the top of its circle turns by d(angle)/d(dy) = 1 / (rho sin(angle from the
// top)), which is infinite at the top, and close_*_eyelid's limit (-1080 IRISD) takes
// the default head's upper lid centre 16.7 mm up on a 23 mm circle, to 88 of the 90
// degrees: its last ramp step turned the lid by 10 degrees, seven times its mean (the
// fap.continuity check failed without the fold guard, 6.2x), and the lid's skin above the
// margin swung 30 mm back into the head. Linear, it turns 43 degrees there and the lid's
// points rise the other 3.3 mm.
inline double lid_rotation_for_dy(const Vec3& centre, const Vec3& point, double dy,
                                  double opening) {
  const double z = point[2] - centre[2];
  if (dy * opening <= 0 || !(z > 0)) return x_rotation_for_dy(centre, point, dy);
  return -dy / z;
}

}  // namespace m4face::deform
