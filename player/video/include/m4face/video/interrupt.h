// Ctrl-C, SIGTERM, SIGHUP and SIGQUIT for long runs: a handler that only sets a flag,
// which the frame pipeline and the writers poll, so an interrupted render removes its
// temporary files and returns an Error instead of dying with a half-written output.
#pragma once

#include "m4face/fapu/result.h"

namespace m4face::video {

// Installs SIGINT, SIGTERM, SIGHUP and SIGQUIT handlers for its lifetime and restores the
// previous ones on destruction. The handler records the signal; a second signal while the first is
// pending restores the default action and re-raises it (a user pressing Ctrl-C twice
// means "now"). Guards nest; only one should be alive per process at a time.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

// The pending signal number, or 0. Async-signal-safe, cheap enough to poll per frame.
int interrupt_signal();
inline bool interrupt_requested() { return interrupt_signal() != 0; }

// Sets the flag as the handler would (tests; a window's close button). Thread-safe.
void request_interrupt(int signal_number);
// Clears the flag (after the interrupted work has been cleaned up, or between tests).
void clear_interrupt();

// The error returned by work stopped by the flag: kIo, "interrupted by SIGINT; ...".
Error interrupted_error();

}  // namespace m4face::video
