// Short fixed-width vectors for the per-frame fast paths (GCC/Clang vector extensions: on
// x86-64 one SSE register each, elsewhere what the target has, or scalar code).
#pragma once

namespace m4face::deform {

using V4f = float __attribute__((vector_size(16)));  // 4 floats, 16-byte aligned

}  // namespace m4face::deform
