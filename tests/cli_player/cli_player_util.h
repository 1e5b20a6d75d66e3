// Helpers of the `m4face render` / `m4face play` integration tests: a scratch folder per
// test, running the built program, and synthetic FAP streams.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace m4face::cli_player_test {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// A shell prefix that bounds the memory of the command it runs to about `kb` kilobytes, so
// that a reader that would read a device or a huge file whole fails instead of taking the
// machine: `ulimit -v` (the address space). AddressSanitizer reserves terabytes of address
// space for its shadow memory at startup, which no such limit allows (the sanitize step saw
// "ReserveShadowMemoryRange failed ... Perhaps you're using ulimit -v" and exit 134), so
// there the bound is the runtime's own hard RSS limit instead: the process is ended when its
// resident memory passes it.
inline std::string memory_limit(long kb) {
#if defined(__SANITIZE_ADDRESS__)
  return "export ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}hard_rss_limit_mb=" +
         std::to_string(kb / 1024) + "\";";
#else
  return "ulimit -v " + std::to_string(kb) + ";";
#endif
}

struct Ran {
  int code = -1;
  std::string out, err;
};

// A fresh folder per test under the build tree, removed afterwards.
class CliPlayerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(M4FACE_BINARY_DIR) / "tests_tmp" /
           ("cli_player_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> entries(const std::string& sub = "") const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(sub.empty() ? dir_ : dir_ / sub))
      names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  // Runs `<prefix> m4face <args> [< stdin_file]` through the shell (args already quoted).
  Ran run(const std::string& args, const std::string& stdin_file = "",
          const std::string& prefix = "") {
    const auto out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    std::string cmd = prefix + " " + quote(M4FACE_CLI_PATH) + " " + args + " >" +
                      quote(out.string()) + " 2>" + quote(err.string());
    if (!stdin_file.empty()) cmd += " <" + quote(stdin_file);
    Ran r;
    const int status = std::system(cmd.c_str());
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    std::filesystem::remove(out);
    std::filesystem::remove(err);
    return r;
  }
  std::filesystem::path dir_;
};

// Open jaw (FAP 3) and lip corners (FAP 6, 7) and a head turn (FAP 49, yaw) moving on a
// sine: a .fap 2.1 file of `frames` frames at `fps`, numbered from 0.
inline void write_synthetic_fap(const std::string& path, int frames, double fps = 25) {
  std::ofstream f(path);
  f << "2.1 synthetic " << fps << " " << frames << "\n";
  for (int k = 0; k < frames; ++k) {
    for (int fap = 1; fap <= 68; ++fap)
      f << (fap == 3 || fap == 6 || fap == 7 || fap == 49 ? 1 : 0) << (fap < 68 ? " " : "\n");
    const double s = std::sin(2 * M_PI * k / 20.0);
    const int jaw = static_cast<int>(std::lround(600 * (0.5 + 0.5 * s)));
    const int lip = static_cast<int>(std::lround(300 * s));
    const int yaw = static_cast<int>(std::lround(40000 * s));
    f << k << " " << jaw << " " << lip << " " << lip << " " << yaw << "\n";
  }
}

inline std::filesystem::path shared_sample(const std::string& name) {
  return std::filesystem::path(M4FACE_SHARED_DIR) / "samples/xface" / name;
}

}  // namespace m4face::cli_player_test
