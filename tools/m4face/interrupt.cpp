#include "interrupt.h"

#include <atomic>
#include <csignal>
#include <string>

namespace m4face::cli {

namespace {

std::atomic<int> g_signal{0};
std::atomic<bool> g_flag{false};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

struct sigaction g_old_int;
struct sigaction g_old_term;
int g_guards = 0;

extern "C" void on_signal(int sig) {
  int expected = 0;
  if (!g_signal.compare_exchange_strong(expected, sig)) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
  g_flag.store(true);
}

}  // namespace

InterruptGuard::InterruptGuard() {
  if (g_guards++ > 0) return;
  struct sigaction sa = {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptGuard::~InterruptGuard() {
  if (--g_guards > 0) return;
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

int interrupt_signal() { return g_signal.load(std::memory_order_relaxed); }

const std::atomic<bool>* interrupt_flag() { return &g_flag; }

void request_interrupt(int signal_number) {
  g_signal.store(signal_number);
  g_flag.store(true);
}

void clear_interrupt() {
  g_flag.store(false);
  g_signal.store(0);
}

Error explain_interrupt(Error e) {
  if (!interrupt_requested()) return e;
  return interrupted_error();
}

Error interrupted_error() {
  const int sig = interrupt_signal();
  std::string name = sig == SIGINT    ? "SIGINT"
                     : sig == SIGTERM ? "SIGTERM"
                                      : "signal " + std::to_string(sig);
  return make_error(ErrorKind::kIo,
                    "interrupted by " + name + "; the partial output was removed");
}

}  // namespace m4face::cli
