// Ctrl-C, SIGTERM, SIGHUP and SIGQUIT for long runs: a handler that only sets a flag, which
// the command hands to the libraries as their cancel flag (video::PipelineSettings::cancel,
// video::Mp4Settings::cancel), so an interrupted render removes its temporary files and
// returns an Error instead of dying with a half-written output. Signals are process state:
// they live in the command, never in a library.
#pragma once

#include <atomic>

#include "m4face/base/result.h"

namespace m4face::cli {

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
inline bool interrupt_requested() {
  return interrupt_signal() != 0;
}
// The same as a flag for the libraries' cancel settings: true once a signal is pending.
const std::atomic<bool>* interrupt_flag();

// Sets the flag as the handler would (tests; a window's close button). Thread-safe.
void request_interrupt(int signal_number);
// Clears the flag (after the interrupted work has been cleaned up, or between tests).
void clear_interrupt();

// The error returned by work stopped by the flag: kIo, "interrupted by SIGINT; ...".
Error interrupted_error();
// `e` when no signal is pending, else interrupted_error() (a library's "cancelled" error
// told as the signal that caused it).
Error explain_interrupt(Error e);

}  // namespace m4face::cli
