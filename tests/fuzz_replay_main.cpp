// Replay driver for fuzz targets when libFuzzer is not available (gcc builds, CI).
//   <target>_replay [--mutations N] [--seed S] [--leak-check-each] PATH...
// Runs LLVMFuzzerTestOneInput on every file of each PATH (a file or a folder, its files in
// sorted order, so a run is reproducible), then on N random mutations (bit flips, byte
// changes, truncations, splices, insertions of tokens) of those inputs. Each input is
// copied into an exact-size heap buffer so that over-reads are seen by AddressSanitizer
// builds, and written to "<crash dir>/current-input" before it runs: when an input
// crashes the process (an abort, a sanitizer report, a signal), that file holds it, and
// the driver says where. The crash dir is $M4FACE_FUZZ_CRASH_DIR, else the system's
// temporary folder. Exits 0 when every input ran to completion.
//
// Leaks (LeakSanitizer builds) are not seen when an input runs but when the process ends,
// so the current input then is not the one that leaked. The driver therefore runs
// LeakSanitizer itself after the last input: when it reports a leak, the driver runs
// itself again with --leak-check-each, which checks after every input, and stops at the
// first input after which there is a leak, saved as "<crash dir>/<target>-<pid>-leak-input".
// A leak that does not recur in that run is still a failure (exit 1).
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
// Present in sanitizer builds: called when a sanitizer ends the process after a report.
extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));
// Present in LeakSanitizer builds: reports the leaks now (returns non-zero if any) without
// ending the process.
extern "C" int __lsan_do_recoverable_leak_check(void) __attribute__((weak));

namespace {

// Where the input now running is kept (see the header comment), and a message the crash
// handler prints without allocating.
std::string g_current_path;
char g_crash_message[4200] = "";

extern "C" void on_crash(int sig) {
  const ssize_t n = ::write(STDERR_FILENO, g_crash_message, std::strlen(g_crash_message));
  (void)n;
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

extern "C" void on_sanitizer_death() {
  const ssize_t n = ::write(STDERR_FILENO, g_crash_message, std::strlen(g_crash_message));
  (void)n;
}

// Saves `input` as the current input (overwritten by the next one; left on a crash).
void save_current(const std::vector<uint8_t>& input) {
  if (g_current_path.empty()) return;
  if (std::FILE* f = std::fopen(g_current_path.c_str(), "wb")) {
    std::fwrite(input.data(), 1, input.size(), f);
    std::fclose(f);
  }
}

void run_one(const std::vector<uint8_t>& input) {
  save_current(input);
  std::unique_ptr<uint8_t[]> buf(new uint8_t[input.size() ? input.size() : 1]);
  std::copy(input.begin(), input.end(), buf.get());
  LLVMFuzzerTestOneInput(buf.get(), input.size());
}

// True when LeakSanitizer is present and reports a leak now (the report is printed).
bool leaks_now() {
  return __lsan_do_recoverable_leak_check && __lsan_do_recoverable_leak_check();
}

std::vector<uint8_t> read_file(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::vector<uint8_t> mutate(std::vector<uint8_t> in, const std::vector<std::vector<uint8_t>>& all,
                            std::mt19937_64& rng) {
  auto pick = [&](size_t n) { return n ? static_cast<size_t>(rng() % n) : 0; };
  int rounds = 1 + static_cast<int>(rng() % 4);
  for (int r = 0; r < rounds; ++r) {
    switch (rng() % 6) {
      case 0:
        if (!in.empty()) in[pick(in.size())] ^= static_cast<uint8_t>(1u << (rng() % 8));
        break;
      case 1:
        if (!in.empty()) in[pick(in.size())] = static_cast<uint8_t>(rng());
        break;
      case 2:
        in.resize(pick(in.size() + 1));
        break;
      case 3: {
        const auto& other = all[pick(all.size())];
        if (!other.empty()) {
          size_t a = pick(other.size()), n = pick(other.size() - a + 1);
          in.insert(in.begin() + static_cast<std::ptrdiff_t>(pick(in.size() + 1)),
                    other.begin() + static_cast<std::ptrdiff_t>(a),
                    other.begin() + static_cast<std::ptrdiff_t>(a + n));
        }
        break;
      }
      case 4: {
        // string_views with explicit sizes: a token holding NUL bytes (the FBA start code)
        // is not cut at its first NUL.
        using namespace std::string_view_literals;
        static constexpr std::string_view tokens[] = {"0"sv,
                                                      "-1"sv,
                                                      "99999999999"sv,
                                                      "\n"sv,
                                                      "\r\n"sv,
                                                      " "sv,
                                                      "#"sv,
                                                      "\t"sv,
                                                      "2.1"sv,
                                                      "1e9"sv,
                                                      "nan"sv,
                                                      "\x00\x00\x01\xba"sv,
                                                      "\x00\x00\x01\xbb"sv,
                                                      "\x00\x00\x01\xb1"sv};
        const std::string_view t = tokens[pick(std::size(tokens))];
        in.insert(in.begin() + static_cast<std::ptrdiff_t>(pick(in.size() + 1)), t.begin(),
                  t.end());
        break;
      }
      case 5:
        if (in.size() > 1) {
          size_t a = pick(in.size()), n = pick(in.size() - a + 1);
          in.erase(in.begin() + static_cast<std::ptrdiff_t>(a),
                   in.begin() + static_cast<std::ptrdiff_t>(a + n));
        }
        break;
    }
  }
  return in;
}
}  // namespace

int main(int argc, char** argv) {
  long mutations = 0;
  unsigned long long seed = 1;
  bool check_each = false, leak_seen = false;
  std::vector<std::vector<uint8_t>> inputs;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--leak-check-each") {
      check_each = true;
    } else if (a == "--leak-seen") {  // given by the driver to itself (see the header)
      leak_seen = true;
    } else if (a == "--mutations" && i + 1 < argc) {
      mutations = std::strtol(argv[++i], nullptr, 10);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (std::filesystem::is_directory(a)) {
      std::vector<std::filesystem::path> files;
      for (const auto& e : std::filesystem::recursive_directory_iterator(a))
        if (e.is_regular_file()) files.push_back(e.path());
      std::sort(files.begin(), files.end());  // directory order is the file system's whim
      for (const auto& f : files) inputs.push_back(read_file(f));
    } else {
      inputs.push_back(read_file(a));
    }
  }
  if (inputs.empty()) inputs.emplace_back();
  const char* crash_dir = std::getenv("M4FACE_FUZZ_CRASH_DIR");
  const std::filesystem::path dir = crash_dir && *crash_dir
                                        ? std::filesystem::path(crash_dir)
                                        : std::filesystem::temp_directory_path();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const std::string target = std::filesystem::path(argv[0]).filename().string();
  g_current_path = (dir / (target + "-" + std::to_string(getpid()) + "-current-input")).string();
  std::snprintf(g_crash_message, sizeof g_crash_message,
                "\n%s: the input that crashed is saved in %s\n", target.c_str(),
                g_current_path.c_str());
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGTRAP}) std::signal(sig, on_crash);
  if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(on_sanitizer_death);
  // With --leak-check-each: after input `what`, a leak is that input's; saved, and the end.
  auto check = [&](const std::vector<uint8_t>& input, const std::string& what) {
    if (!check_each || !leaks_now()) return;
    std::remove(g_current_path.c_str());
    g_current_path = (dir / (target + "-" + std::to_string(getpid()) + "-leak-input")).string();
    save_current(input);
    std::fprintf(stderr, "\n%s: %s leaked (report above); it is saved in %s\n", target.c_str(),
                 what.c_str(), g_current_path.c_str());
    std::fflush(nullptr);
    std::_Exit(1);
  };
  for (size_t i = 0; i < inputs.size(); ++i) {
    run_one(inputs[i]);
    check(inputs[i], "corpus input " + std::to_string(i + 1));
  }
  std::mt19937_64 rng(seed);
  for (long m = 0; m < mutations; ++m) {
    std::vector<uint8_t> in = mutate(inputs[m % inputs.size()], inputs, rng);
    run_one(in);
    check(in, "mutation " + std::to_string(m + 1));
  }
  std::remove(g_current_path.c_str());  // nothing crashed
  // From here on no input is current: a sanitizer report is not about the file just removed.
  std::snprintf(g_crash_message, sizeof g_crash_message,
                "\n%s: the report above came after the last input, not from one input\n",
                target.c_str());
  if (!check_each && leaks_now()) {
    // Find the input: the same run again (same inputs, seed and mutations), checking after
    // each input. The report above is the whole process's; the run below names the input.
    std::fprintf(stderr,
                 "\n%s: leaks after the last input (report above); running again with "
                 "--leak-check-each to find the input that leaks\n",
                 target.c_str());
    std::fflush(nullptr);
    std::vector<char*> args(argv, argv + argc);
    args.insert(args.begin() + 1,
                {const_cast<char*>("--leak-check-each"), const_cast<char*>("--leak-seen")});
    args.push_back(nullptr);
    ::execv("/proc/self/exe", args.data());
    std::fprintf(stderr, "%s: cannot run itself again: %s\n", target.c_str(), std::strerror(errno));
    return 1;
  }
  if (leak_seen) {
    std::fprintf(stderr,
                 "%s: the leak of the first run did not recur with a check after each input: "
                 "it is not tied to one input\n",
                 target.c_str());
    return 1;
  }
  std::printf("replayed %zu inputs and %ld mutations\n", inputs.size(), mutations);
  return 0;
}
