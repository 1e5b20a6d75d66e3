#include "interrupt.h"

#include <atomic>
#include <csignal>
#include <iterator>
#include <string>

namespace m4face::cli {

namespace {

std::atomic<int> g_signal{0};
std::atomic<bool> g_flag{false};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

// Every signal that ends a process by default and can be caught (SIGPIPE aside: a write
// to a closed pipe is an error the writer reports).
constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};
struct sigaction g_old[std::size(kSignals)];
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
  for (size_t i = 0; i < std::size(kSignals); ++i) sigaction(kSignals[i], &sa, &g_old[i]);
}

InterruptGuard::~InterruptGuard() {
  if (--g_guards > 0) return;
  for (size_t i = 0; i < std::size(kSignals); ++i) sigaction(kSignals[i], &g_old[i], nullptr);
}

int interrupt_signal() {
  return g_signal.load(std::memory_order_relaxed);
}

const std::atomic<bool>* interrupt_flag() {
  return &g_flag;
}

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
                     : sig == SIGHUP  ? "SIGHUP"
                     : sig == SIGQUIT ? "SIGQUIT"
                                      : "signal " + std::to_string(sig);
  return make_error(ErrorKind::kIo, "interrupted by " + name + "; the partial output was removed");
}

}  // namespace m4face::cli
