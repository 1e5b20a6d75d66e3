// The one 3-vector (m4face/face/vec3.h): orientation, precision, zero vectors, flat arrays.
#include "m4face/face/vec3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <span>
#include <vector>

namespace m4face::face {
namespace {

// Compile-time: the arithmetic is constexpr.
static_assert(cross(Vec3{1, 0, 0}, Vec3{0, 1, 0}) == Vec3{0, 0, 1});
static_assert(cross(Vec3f{0, 1, 0}, Vec3f{0, 0, 1}) == Vec3f{1, 0, 0});
static_assert(dot(Vec3{1, 2, 3}, Vec3{4, -5, 6}) == 12);
static_assert(norm2(Vec3{2, 3, 6}) == 49);
static_assert(Vec3{1, 2, 3} + Vec3{1, 1, 1} - Vec3{2, 3, 4} == Vec3{0, 0, 0});
static_assert(2 * Vec3{1, 2, 3} == Vec3{1, 2, 3} * 2.0);
static_assert(Vec3f{2, 4, 6} / 2 == Vec3f{1, 2, 3});
static_assert(-Vec3{1, -2, 0} == Vec3{-1, 2, 0});

template <class T>
class Vec3Test : public ::testing::Test {};
using Precisions = ::testing::Types<float, double>;
TYPED_TEST_SUITE(Vec3Test, Precisions);

TYPED_TEST(Vec3Test, CrossIsRightHanded) {
  using V = Vec3T<TypeParam>;
  const V x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
  EXPECT_EQ(cross(x, y), z);
  EXPECT_EQ(cross(y, z), x);
  EXPECT_EQ(cross(z, x), y);
  EXPECT_EQ(cross(y, x), -z);
  // Perpendicular to both factors, with the parallelogram's area as its length.
  const V a{1, 2, 3}, b{-2, 0.5, 4};
  const V c = cross(a, b);
  EXPECT_NEAR(dot(c, a), 0, 1e-5);
  EXPECT_NEAR(dot(c, b), 0, 1e-5);
  const TypeParam cos = dot(a, b) / (norm(a) * norm(b));
  EXPECT_NEAR(norm(c), norm(a) * norm(b) * std::sqrt(1 - cos * cos), 1e-4);
  EXPECT_EQ(cross(a, a), (V{0, 0, 0}));
}

TYPED_TEST(Vec3Test, Arithmetic) {
  using V = Vec3T<TypeParam>;
  V a{1, 2, 3};
  const V b{0.5, -1, 4};
  EXPECT_EQ(a + b, (V{1.5, 1, 7}));
  EXPECT_EQ(a - b, (V{0.5, 3, -1}));
  EXPECT_EQ(a * 2, (V{2, 4, 6}));
  EXPECT_EQ(2 * a, a * 2);
  EXPECT_EQ(a / 2, (V{0.5, 1, 1.5}));
  EXPECT_EQ(dot(a, b), 10.5);
  EXPECT_EQ(norm(V{2, 3, 6}), 7);
  EXPECT_EQ(distance(V{1, 1, 1}, V{3, 4, 7}), 7);
  a += b;
  EXPECT_EQ(a, (V{1.5, 1, 7}));
  a -= b;
  EXPECT_EQ(a, (V{1, 2, 3}));
  a *= 3;
  EXPECT_EQ(a, (V{3, 6, 9}));
}

TYPED_TEST(Vec3Test, NormalizeGivesUnitLengthOrTheFallback) {
  using V = Vec3T<TypeParam>;
  const V n = normalize(V{3, 0, -4});
  EXPECT_NEAR(n[0], 0.6, 1e-6);
  EXPECT_NEAR(n[2], -0.8, 1e-6);
  EXPECT_NEAR(norm(normalize(V{1e-15f, 2e-15f, -1e-15f})), 1, 1e-6);
  // The documented result of a vector with no direction: zero, or the caller's fallback.
  EXPECT_EQ(normalize(V{0, 0, 0}), (V{0, 0, 0}));
  EXPECT_EQ(normalize(V{0, 0, 0}, V{0, 0, 1}), (V{0, 0, 1}));
  const TypeParam nan = std::numeric_limits<TypeParam>::quiet_NaN();
  EXPECT_EQ(normalize(V{nan, 1, 0}, V{0, 1, 0}), (V{0, 1, 0}));
  // Scaled by the reciprocal of the length, to the bit (the old local copies did this).
  const V a{0.3f, -0.7f, 1.1f};
  const TypeParam l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  EXPECT_EQ(normalize(a), (V{a[0] * (1 / l), a[1] * (1 / l), a[2] * (1 / l)}));
}

TYPED_TEST(Vec3Test, FlatArraysAtTheBoundary) {
  using V = Vec3T<TypeParam>;
  std::vector<float> xyz = {0, 0, 0, 1.5f, -2, 3, 4, 5, 6};
  EXPECT_EQ(vertex<TypeParam>(xyz, 1), (V{1.5, -2, 3}));
  EXPECT_EQ(vertex<TypeParam>(xyz.data(), 2), (V{4, 5, 6}));
  store(V{7, 8, 9}, xyz, 0);
  EXPECT_EQ(xyz, (std::vector<float>{7, 8, 9, 1.5f, -2, 3, 4, 5, 6}));
  std::span<float> view(xyz);
  store(V{-1, -1, -1}, view, 2);
  EXPECT_EQ(xyz[6], -1);
  EXPECT_EQ(xyz[8], -1);
}

TEST(Vec3, DoubleFromFloatVerticesByDefault) {
  const float xyz[3] = {0.1f, 0.2f, 0.3f};
  const Vec3 v = vertex(xyz, 0);
  EXPECT_EQ(v[0], static_cast<double>(0.1f));
}

}  // namespace
}  // namespace m4face::face
