// A coefficient cache folder (deform::DeformSettings::cache_dir) shared by the processes of
// one test binary. CTest runs every test of a binary in a process of its own, so a fixture
// "built once per test binary" is built once per test: the deformer's Sibson coefficients
// and its corrective shapes (each channel at each limit through the fold guard) were
// computed again in every test that makes a deformer, 15-20 s of each such test in the
// sanitizer build. With this folder the first test computes and writes them (atomically,
// so concurrent tests never read half a file) and the others read them back, which the
// cache's own tests (tests/deform/test_cache.cpp) prove gives the same deformer bit for bit.
//
// The folder is named after the test binary and its modification time and size, so a
// rebuilt binary (any change to the code it links: the coefficients', the fold guard's,
// the correctives') starts from an empty folder and never reads what an older build wrote;
// the older binaries' folders are removed. Tests that are about computing coefficients, or
// about the cache itself, do not use it. Empty (no cache) when the binary cannot be named.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>
#include <system_error>

namespace m4face {

inline std::string shared_test_cache_dir() {
  static const std::string dir = [] {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return std::string();
    const auto time = fs::last_write_time(exe, ec);
    if (ec) return std::string();
    const auto size = fs::file_size(exe, ec);
    if (ec) return std::string();
    const std::string name = exe.filename().string() + "-";
    const fs::path root = fs::path(M4FACE_BINARY_DIR) / "test_cache";
    const fs::path mine = root / (name + std::to_string(time.time_since_epoch().count()) + "-" +
                                  std::to_string(size));
    for (const fs::directory_entry& e : fs::directory_iterator(root, ec)) {
      const std::string other = e.path().filename().string();
      if (other.rfind(name, 0) == 0 && e.path() != mine) fs::remove_all(e.path(), ec);
    }
    return mine.string();
  }();
  return dir;
}

}  // namespace m4face
