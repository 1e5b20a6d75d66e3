// The sanitizer build's smaller inputs for the slowest tests. In the sanitizer build
// (M4FACE_SANITIZE: Debug at -O0 with ASan + UBSan, .ci/run's sanitize step; it is told
// by the compiler's own definition for -fsanitize=address, so no command line of the
// normal build changes) the same code runs 10-40 times slower than in the normal build,
// and a few tests that repeat one computation over many random frames, prefixes or
// samples took most of the sanitizer suite's time.
//
// What the sanitizers check is each memory access and each arithmetic operation of the
// code that runs: a test that runs the same functions on the same kinds of input with
// fewer repetitions (fewer random frames, every k-th prefix, a less subdivided mesh) gives
// ASan and UBSan the same code to watch. Each use says what it reduces and why the
// smaller input still reaches the code the full one does. The normal build's tests, which
// check the results on the full inputs, are unchanged (the `test` step of the same CI run
// runs them), and no test is skipped or excluded in either build.
#pragma once

namespace m4face {

#if defined(__SANITIZE_ADDRESS__)  // GCC
inline constexpr bool kSanitizerBuild = true;
#elif defined(__has_feature)  // Clang
inline constexpr bool kSanitizerBuild = __has_feature(address_sanitizer);
#else
inline constexpr bool kSanitizerBuild = false;
#endif

// `normal` in the normal build, `sanitized` in the sanitizer build.
template <class T>
constexpr T normal_or_sanitized(T normal, T sanitized) {
  return kSanitizerBuild ? sanitized : normal;
}

}  // namespace m4face
