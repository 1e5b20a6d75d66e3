// Linked into every executable of the sanitizer build (M4FACE_SANITIZE, cmake/M4face.cmake):
// the default LeakSanitizer options, read before LSAN_OPTIONS (which can add to or override
// them). They name the project's suppressions file (cmake/lsan.supp), so that every test,
// fuzz replay and the command itself run with the same suppressions however they are
// started (ctest, a test that runs the command, by hand). print_suppressions=0: the
// statistics of the suppressions that matched are not printed at exit, where they would
// join the command's own stderr that the CLI tests compare (FaceCli, CliRender).
extern "C" const char* __lsan_default_options();
extern "C" const char* __lsan_default_options() {
  return "suppressions=" M4FACE_LSAN_SUPPRESSIONS ":print_suppressions=0";
}

// intercept_tls_get_addr=0: the sanitizer runtime of GCC up to 13 (and LLVM up to 16) takes
// a dynamic TLS block for one with glibc 2.19's header whenever its start lies at that
// header's size past a page boundary, and then reads the two words before it as the block's
// range; since glibc 2.25 there is no such header, so a block that lands there by chance
// gives a bogus range and LeakSanitizer's tracer dies scanning it at exit ("DTLS 12 at
// 0x000000002b3c-0x001800003c3e", "Tracer caught signal 11": seen in CliPlay's third
// `m4face play`, by chance where Mesa's libraries were loaded; google/sanitizers issues 1322
// and 1342). Without the interceptor dynamic TLS is not scanned: a block only a dynamic TLS
// variable points to would be reported as a leak (a false report, never a hidden one).
extern "C" const char* __asan_default_options();
extern "C" const char* __asan_default_options() {
  return "intercept_tls_get_addr=0";
}

// dlclose does nothing in the sanitizer build. LeakSanitizer looks for pointers in the
// globals of the loaded libraries and names the library of each leaked block when it
// reports, at exit. glfwTerminate unloads libGL, and with it Mesa's GLX and driver
// libraries: the blocks their globals held became leaks of "<unknown module>", which no
// suppression can name (seen in test_render_window). Kept loaded to the end (the
// executable's definition wins over libc's for every library; cmake/M4face.cmake exports
// it), those blocks are reachable again and nothing of theirs is reported.
extern "C" int dlclose(void* handle);
extern "C" int dlclose(void* /*handle*/) {
  return 0;
}
