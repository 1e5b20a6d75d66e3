// Linked into every executable of the sanitizer build (M4FACE_SANITIZE, cmake/M4face.cmake):
// the default LeakSanitizer options, read before LSAN_OPTIONS (which can add to or override
// them). They name the project's suppressions file (cmake/lsan.supp), so that every test,
// fuzz replay and the command itself run with the same suppressions however they are
// started (ctest, a test that runs the command, by hand).
extern "C" const char* __lsan_default_options();
extern "C" const char* __lsan_default_options() {
  return "suppressions=" M4FACE_LSAN_SUPPRESSIONS;
}
