// The project's one 3-vector: std::array<T, 3> (x, y, z in [0], [1], [2]) with its
// arithmetic, header-only, constexpr where the standard library allows (not norm and
// normalize: std::sqrt), no allocation. Vec3 (double) is the geometry's type; Vec3f (float)
// is the renderer's and the flat position arrays' precision. Rotations and matrices stay
// with their users (player/deform/src/geometry.h).
//
// The functions live in m4face::face. std::array's namespace is std, so argument-dependent
// lookup never finds them: code in another namespace says `using namespace
// m4face::face::vec3_ops;` (all of this header), or names what it uses with
// using-declarations (`using face::dot; using face::operator-;`), which keep working where
// that namespace declares operators or a dot of its own (a using-directive's names are
// looked up as if declared in m4face, so such a declaration hides them).
//
// Arithmetic is written out in one fixed order (dot: x, then y, then z; normalize as
// a * (1 / |a|), as the local copies this header replaced did), so that a result is the same
// to the bit wherever the header is used.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <type_traits>

namespace m4face::face {

template <class T>
using Vec3T = std::array<T, 3>;
using Vec3 = Vec3T<double>;
using Vec3f = Vec3T<float>;

// The scalar parameters are not deduced (std::type_identity_t), so `2 * v` and `v / 2` work
// for either precision.
template <class T>
constexpr Vec3T<T> operator+(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
template <class T>
constexpr Vec3T<T> operator-(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
template <class T>
constexpr Vec3T<T> operator-(const Vec3T<T>& a) {
  return {-a[0], -a[1], -a[2]};
}
template <class T>
constexpr Vec3T<T> operator*(std::type_identity_t<T> s, const Vec3T<T>& a) {
  return {s * a[0], s * a[1], s * a[2]};
}
template <class T>
constexpr Vec3T<T> operator*(const Vec3T<T>& a, std::type_identity_t<T> s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}
template <class T>
constexpr Vec3T<T> operator/(const Vec3T<T>& a, std::type_identity_t<T> s) {
  return {a[0] / s, a[1] / s, a[2] / s};
}
template <class T>
constexpr Vec3T<T>& operator+=(Vec3T<T>& a, const Vec3T<T>& b) {
  a[0] += b[0];
  a[1] += b[1];
  a[2] += b[2];
  return a;
}
template <class T>
constexpr Vec3T<T>& operator-=(Vec3T<T>& a, const Vec3T<T>& b) {
  a[0] -= b[0];
  a[1] -= b[1];
  a[2] -= b[2];
  return a;
}
template <class T>
constexpr Vec3T<T>& operator*=(Vec3T<T>& a, std::type_identity_t<T> s) {
  a[0] *= s;
  a[1] *= s;
  a[2] *= s;
  return a;
}

template <class T>
constexpr T dot(const Vec3T<T>& a, const Vec3T<T>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
// Right-handed: cross({1, 0, 0}, {0, 1, 0}) is {0, 0, 1}.
template <class T>
constexpr Vec3T<T> cross(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
// The squared length (no square root).
template <class T>
constexpr T norm2(const Vec3T<T>& a) {
  return dot(a, a);
}
template <class T>
T norm(const Vec3T<T>& a) {
  return std::sqrt(dot(a, a));
}
// |a - b|.
template <class T>
T distance(const Vec3T<T>& a, const Vec3T<T>& b) {
  return norm(a - b);
}
// `a` scaled to unit length; `fallback` where |a| is not > 0 (a zero vector, or a NaN
// component), unchanged. A vector whose length overflows to inf gives zeros and NaNs.
template <class T>
Vec3T<T> normalize(const Vec3T<T>& a, const Vec3T<T>& fallback) {
  const T l = norm(a);
  return l > 0 ? a * (T(1) / l) : fallback;
}
// `a` scaled to unit length; the zero vector where |a| is not > 0.
template <class T>
Vec3T<T> normalize(const Vec3T<T>& a) {
  return normalize(a, Vec3T<T>{});
}

// `a` in another precision, component by component (static_cast).
template <class T, class S>
constexpr Vec3T<T> vec3_cast(const Vec3T<S>& a) {
  return {static_cast<T>(a[0]), static_cast<T>(a[1]), static_cast<T>(a[2])};
}

// Conversions at the boundary with flat arrays: vertex `v` of a #V by 3 array `xyz` (a
// span, vector or pointer: FaceModel::positions and the like; `v` < #V is the caller's to
// check), and back.
template <class T = double, class Array>
constexpr Vec3T<T> vertex(const Array& xyz, size_t v) {
  return {static_cast<T>(xyz[3 * v]), static_cast<T>(xyz[3 * v + 1]),
          static_cast<T>(xyz[3 * v + 2])};
}
template <class T, class Array>
constexpr void store(const Vec3T<T>& a, Array&& xyz, size_t v) {
  using S = std::remove_cvref_t<decltype(xyz[0])>;
  xyz[3 * v] = static_cast<S>(a[0]);
  xyz[3 * v + 1] = static_cast<S>(a[1]);
  xyz[3 * v + 2] = static_cast<S>(a[2]);
}

}  // namespace m4face::face

namespace m4face::face::vec3_ops {
using face::cross;
using face::distance;
using face::dot;
using face::norm;
using face::norm2;
using face::normalize;
using face::store;
using face::Vec3;
using face::vec3_cast;
using face::Vec3f;
using face::Vec3T;
using face::vertex;
using face::operator+;
using face::operator-;
using face::operator*;
using face::operator/;
using face::operator+=;
using face::operator-=;
using face::operator*=;
}  // namespace m4face::face::vec3_ops
