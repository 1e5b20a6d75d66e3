// Output checks, signal cleanup and the stdout check of the m4face commands.
#include "cli_output.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <system_error>

namespace m4face::cli {
namespace {

namespace fs = std::filesystem;

Error usage_error(const std::string& message) {
  return make_error(ErrorKind::kUsage, message);
}

}  // namespace

bool same_file(const std::string& a, const std::string& b) {
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

Result<OutputTarget> resolve_output(const std::string& given,
                                    const std::vector<std::string>& inputs) {
  OutputTarget t;
  t.given = given;
  if (given.empty()) return usage_error("-o names no file (an empty path)");
  if (given == "-") {
    t.to_stdout = true;
    t.path = given;
    return t;
  }
  // A name that leads to a FIFO, a device or a socket is written in place as given:
  // following its links by hand can end in no path at all (/dev/stdout on a pipe is
  // /proc/self/fd/1, whose link reads "pipe:[N]").
  struct stat st {};
  if (::stat(given.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
    t.path = given;
    t.direct = true;
  } else {
    // Follow symbolic links, also dangling ones, so that the link stays and the file it
    // names is written.
    fs::path p(given);
    for (int hops = 0;; ++hops) {
      std::error_code ec;
      const fs::file_status ls = fs::symlink_status(p, ec);
      if (ec || !fs::is_symlink(ls)) break;
      if (hops == 40) return usage_error(given + ": more than 40 symbolic links");
      fs::path target = fs::read_symlink(p, ec);
      if (ec) break;
      p = target.is_absolute() ? target : p.parent_path() / target;
    }
    t.path = p.string();
    if (::stat(t.path.c_str(), &st) == 0) {
      if (S_ISDIR(st.st_mode))
        return usage_error(given + ": is a folder; -o names the file to write");
      t.direct = !S_ISREG(st.st_mode);
    }
  }
  for (const std::string& in : inputs) {
    if (in.empty() || in == "-") continue;
    if (same_file(t.path, in))
      return usage_error("-o " + given + " is the input " + in +
                         "; refusing to overwrite an input (choose another output)");
  }
  return t;
}

Status use_stdout_for(const OutputTarget& target) {
  if (!target.direct) return {};
  const int fd = ::open(target.path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0)
    return make_error(ErrorKind::kIo,
                      std::string("cannot open for writing: ") + std::strerror(errno),
                      Location{target.given, -1, -1, -1, {}});
  std::fflush(stdout);
  std::cout.flush();
  const bool ok = ::dup2(fd, STDOUT_FILENO) >= 0;
  const int why = errno;
  ::close(fd);
  if (!ok)
    return make_error(ErrorKind::kIo, std::string("cannot write to it: ") + std::strerror(why),
                      Location{target.given, -1, -1, -1, {}});
  return {};
}

namespace {

// The handler's view: fixed buffers, a count published after the path is complete.
std::array<std::array<char, 4096>, RemoveOnSignal::kMaxFiles> g_files;
std::atomic<int> g_count{0};
constexpr std::array<int, 4> kSignals = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};
std::array<struct sigaction, 4> g_old;

extern "C" void remove_and_reraise(int sig) {
  const int n = g_count.load();
  for (int i = 0; i < n; ++i) ::unlink(g_files[static_cast<size_t>(i)].data());
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

RemoveOnSignal::RemoveOnSignal() {
  g_count.store(0);
  struct sigaction sa = {};
  sa.sa_handler = remove_and_reraise;
  sigemptyset(&sa.sa_mask);
  for (int s : kSignals) sigaddset(&sa.sa_mask, s);  // one handler at a time
  for (size_t i = 0; i < kSignals.size(); ++i) sigaction(kSignals[i], &sa, &g_old[i]);
}

RemoveOnSignal::~RemoveOnSignal() {
  for (size_t i = 0; i < kSignals.size(); ++i) sigaction(kSignals[i], &g_old[i], nullptr);
  g_count.store(0);
}

void RemoveOnSignal::add(const std::string& path) {
  const int n = g_count.load();
  if (path.empty() || n >= kMaxFiles || path.size() >= g_files[0].size()) return;
  std::memcpy(g_files[static_cast<size_t>(n)].data(), path.c_str(), path.size() + 1);
  g_count.store(n + 1);
}

Status flush_stdout() {
  std::cout.flush();
  const bool cpp_ok = !std::cout.fail();
  errno = 0;
  const bool c_ok = std::fflush(stdout) == 0 && !std::ferror(stdout);
  int why = errno;
  if (!c_ok && why == 0) {
    // The failure happened in an earlier write; try once more for the reason.
    std::clearerr(stdout);
    errno = 0;
    if (std::fflush(stdout) != 0) why = errno;
    if (why == 0 && ::write(STDOUT_FILENO, "\n", 1) < 0) why = errno;  // the report is lost anyway
  }
  if (cpp_ok && c_ok) return {};
  return make_error(ErrorKind::kIo,
                    std::string("cannot write to stdout") +
                        (why != 0 ? std::string(": ") + std::strerror(why) : std::string()));
}

}  // namespace m4face::cli
