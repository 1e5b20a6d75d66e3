#include "phase_timings.h"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

namespace m4face::cli {
namespace {

int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

// utime + stime of a /proc stat line, in seconds (fields 14 and 15, after the name in
// parentheses, which may hold spaces).
double stat_cpu_seconds(const std::string& line) {
  const size_t close = line.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream in(line.substr(close + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && in >> field; ++i) {
    if (i >= 14) ticks += std::strtod(field.c_str(), nullptr);
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

std::string read_line(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);
  return line;
}

// The calling thread's CPU at its previous mark().
thread_local double t_last_cpu_ms = 0;

}  // namespace

double PhaseTimings::thread_cpu_ms() {
  return static_cast<double>(clock_ns(CLOCK_THREAD_CPUTIME_ID)) * 1e-6;
}

PhaseTimings::PhaseTimings() {
  const char* v = std::getenv("M4FACE_TIMINGS");
  enabled_ = v != nullptr && *v != '\0' && std::strcmp(v, "0") != 0;
  origin_ns_ = clock_ns(CLOCK_MONOTONIC);
  before_main_cpu_ms_ = static_cast<double>(clock_ns(CLOCK_PROCESS_CPUTIME_ID)) * 1e-6;
  t_last_cpu_ms = thread_cpu_ms();
}

double PhaseTimings::now_ms() const {
  return static_cast<double>(clock_ns(CLOCK_MONOTONIC) - origin_ns_) * 1e-6;
}

void PhaseTimings::mark(const std::string& phase) {
  if (!enabled_) return;
  const double t = now_ms();
  const double cpu = thread_cpu_ms();
  std::lock_guard lock(mutex_);
  phases_.push_back({phase, last_ms_, t, cpu - t_last_cpu_ms, false});
  last_ms_ = t;
  t_last_cpu_ms = cpu;
}

void PhaseTimings::add_parallel(const std::string& phase, double start_ms, double end_ms,
                                double cpu_ms) {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  phases_.push_back({phase, start_ms, end_ms, cpu_ms, true});
}

PhaseTimings::CpuSample PhaseTimings::sample_cpu() {
  CpuSample s;
  s.wall_s = static_cast<double>(clock_ns(CLOCK_MONOTONIC)) * 1e-9;
  s.process_cpu_s = static_cast<double>(clock_ns(CLOCK_PROCESS_CPUTIME_ID)) * 1e-9;
  {
    std::istringstream cpu(read_line("/proc/stat"));
    std::string label;
    cpu >> label;  // "cpu": user nice system idle iowait irq softirq steal ...
    uint64_t v = 0;
    for (int i = 0; cpu >> v; ++i) {
      s.machine_total += v;
      if (i == 3 || i == 4) s.machine_idle += v;
    }
  }
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    const std::string tid = task.path().filename().string();
    const bool main_thread = tid == std::to_string(getpid());
    const std::string name =
        read_line(task.path() / "comm") + " (" + tid + (main_thread ? ", main: renders" : "") + ")";
    s.threads.emplace_back(name, stat_cpu_seconds(read_line(task.path() / "stat")));
  }
  return s;
}

void PhaseTimings::begin_loop() {
  if (!enabled_) return;
  loop_start_ = sample_cpu();
}

void PhaseTimings::end_loop() {
  if (!enabled_) return;
  loop_end_ = sample_cpu();
  loop_done_ = true;
}

void PhaseTimings::print(const char* cmd, std::FILE* out) const {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  std::fprintf(out, "m4face %s: timing: %-56s %7.1f ms CPU (dynamic loading, libraries' init)\n",
               cmd, "before main", before_main_cpu_ms_);
  // In the order they ended; the phases of other threads overlap this thread's.
  std::vector<Phase> phases = phases_;
  std::stable_sort(phases.begin(), phases.end(),
                   [](const Phase& a, const Phase& b) { return a.end_ms < b.end_ms; });
  for (const Phase& p : phases) {
    std::fprintf(out, "m4face %s: timing: %-56s %7.1f ms, CPU %6.1f ms (%s %.1f ms)\n", cmd,
                 p.name.c_str(), p.end_ms - p.start_ms, p.cpu_ms,
                 p.parallel ? "another thread, ends at" : "at", p.end_ms);
  }
  if (!loop_done_) return;
  const double wall = loop_end_.wall_s - loop_start_.wall_s;
  const double cpu = loop_end_.process_cpu_s - loop_start_.process_cpu_s;
  const unsigned cores = std::max(1U, std::thread::hardware_concurrency());
  const double machine_total =
      static_cast<double>(loop_end_.machine_total - loop_start_.machine_total);
  const double machine_idle =
      static_cast<double>(loop_end_.machine_idle - loop_start_.machine_idle);
  std::fprintf(out,
               "m4face %s: timing: frame loop %.2f s: this process used %.2f CPU s = %.0f%% of "
               "%u cores (idle to it: %.0f%%); the machine was idle %.0f%% of the time\n",
               cmd, wall, cpu, wall > 0 ? 100 * cpu / (wall * cores) : 0.0, cores,
               wall > 0 ? std::max(0.0, 100 * (1 - cpu / (wall * cores))) : 0.0,
               machine_total > 0 ? 100 * machine_idle / machine_total : 0.0);
  std::map<std::string, double> before(loop_start_.threads.begin(), loop_start_.threads.end());
  for (const auto& [name, seconds] : loop_end_.threads) {
    auto it = before.find(name);
    const double used = seconds - (it == before.end() ? 0.0 : it->second);
    std::fprintf(out, "m4face %s: timing:   thread %-30s %6.2f CPU s in the loop (%.0f%%)\n", cmd,
                 name.c_str(), used, wall > 0 ? 100 * used / wall : 0.0);
  }
}

}  // namespace m4face::cli
