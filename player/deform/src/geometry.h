// Small fixed-size vector and rotation helpers for the deformation engine (no allocation).
#pragma once

#include <array>
#include <cmath>
#include <numbers>

namespace m4face::deform {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;  // row-major

inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 operator*(double s, const Vec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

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

}  // namespace m4face::deform
