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
