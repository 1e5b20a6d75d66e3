// M4FACE_TIMINGS=1: `m4face render` says on stderr where its time went: each phase before
// the first frame (library loading before main, stream, face, encoder and audio, driver
// and coefficients, GL context, shaders, first frame), the frame loop, the finish, and
// over the frame loop the CPU of each thread and how idle the cores were (this process's
// share of the cores, and the whole machine's idle time from /proc/stat, which tells a
// busy machine from an idle pipeline). Process state (the environment, /proc), so it lives
// in the command; the phases are marked by the command itself.
#pragma once

#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

namespace m4face::cli {

class PhaseTimings {
 public:
  // Enabled when M4FACE_TIMINGS is set to anything but "" or "0". Construct it first in
  // the command: the CPU time the process used before (the dynamic loader and the
  // libraries' static initialisers, on one thread) is the first phase.
  PhaseTimings();
  bool enabled() const { return enabled_; }

  // Ends the phase running since the previous mark (or since construction) and names it,
  // with the CPU the calling thread used since its own previous mark. Thread-safe.
  void mark(const std::string& phase);
  // A phase that ran on another thread, overlapping the others: its name, its start and
  // end in now_ms() terms and the CPU that thread used for it. Thread-safe.
  void add_parallel(const std::string& phase, double start_ms, double end_ms, double cpu_ms);
  // The calling thread's CPU time so far.
  static double thread_cpu_ms();
  // Milliseconds since construction (steady clock).
  double now_ms() const;

  // The frame loop: starts sampling CPU (process, threads, machine) at begin_loop and
  // ends at end_loop (call it while the threads to report still run, e.g. as the last
  // frame is written, from any thread); the report shows the idle fractions and each
  // thread's CPU.
  void begin_loop();
  void end_loop();

  // Prints the phases and the loop figures to `out`, each line "m4face <cmd>: timing: ...".
  void print(const char* cmd, std::FILE* out = stderr) const;

 private:
  struct Phase {
    std::string name;
    double start_ms = 0, end_ms = 0;
    double cpu_ms = 0;  // of the thread that ran it; with a busy machine, wall > CPU
    bool parallel = false;
  };
  struct CpuSample {
    double wall_s = 0;
    double process_cpu_s = 0;
    uint64_t machine_idle = 0, machine_total = 0;         // /proc/stat jiffies
    std::vector<std::pair<std::string, double>> threads;  // name (tid), CPU s
  };
  static CpuSample sample_cpu();

  bool enabled_ = false;
  double before_main_cpu_ms_ = 0;
  int64_t origin_ns_ = 0;
  double last_ms_ = 0;
  mutable std::mutex mutex_;
  std::vector<Phase> phases_;
  CpuSample loop_start_, loop_end_;
  bool loop_done_ = false;
};

}  // namespace m4face::cli
