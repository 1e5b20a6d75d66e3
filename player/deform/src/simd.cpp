#include "simd.h"

namespace m4face::deform {
namespace {

SimdLevel detect() {
#if M4FACE_HAVE_AVX2_PATH
  return __builtin_cpu_supports("avx2") ? SimdLevel::kAvx2 : SimdLevel::kBaseline;
#else
  return SimdLevel::kBaseline;
#endif
}

SimdLevel& cap() {
  static SimdLevel c = SimdLevel::kAvx2;
  return c;
}

}  // namespace

SimdLevel simd_level() {
  static const SimdLevel detected = detect();
  return static_cast<int>(detected) < static_cast<int>(cap()) ? detected : cap();
}

void set_simd_level_cap(SimdLevel c) {
  cap() = c;
}

}  // namespace m4face::deform
