// Short fixed-width vectors for the per-frame fast paths (GCC/Clang vector extensions: on
// x86-64 one SSE register each, elsewhere what the target has, or scalar code), and the
// choice of instruction set for the hot loops.
#pragma once

namespace m4face::deform {

using V4f = float __attribute__((vector_size(16)));  // 4 floats, 16-byte aligned

// On x86-64 with GCC or Clang, each hot loop is compiled twice from one body: for the
// baseline (SSE2) and for AVX2. No explicit FMA, and the project builds in ISO mode (no
// implicit contraction), so both give the same results up to the compiler's ordering.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define M4FACE_HAVE_AVX2_PATH 1
#define M4FACE_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define M4FACE_HAVE_AVX2_PATH 0
#define M4FACE_TARGET_AVX2
#endif

enum class SimdLevel { kBaseline, kAvx2 };

// The level the hot loops use: the best this CPU runs, capped by set_simd_level_cap().
SimdLevel simd_level();
// Lowers (or restores) the level, so that tests can run the baseline loops on any CPU
// (as dav1d's CPU flags mask does). Not to be called while another thread deforms.
void set_simd_level_cap(SimdLevel cap);

}  // namespace m4face::deform
