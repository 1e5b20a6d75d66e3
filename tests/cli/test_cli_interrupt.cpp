// The command's signal handling (tools/m4face/interrupt.h): the first SIGINT/SIGTERM sets
// the flag the libraries poll as their cancel flag, the second one kills, the previous
// handlers come back, and a library's "cancelled" error is told as the signal.
#include "interrupt.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <csignal>
#include <cstdlib>
#include <string>

namespace m4face::cli {
namespace {

TEST(InterruptGuard, SignalSetsTheCancelFlag) {
  for (int sig : {SIGINT, SIGTERM}) {
    InterruptGuard guard;
    clear_interrupt();
    EXPECT_FALSE(interrupt_flag()->load());
    std::raise(sig);
    EXPECT_EQ(interrupt_signal(), sig);
    EXPECT_TRUE(interrupt_flag()->load());
    const Error e =
        explain_interrupt(make_error(ErrorKind::kIo, "cancelled; the partial output was removed"));
    EXPECT_NE(e.message.find(sig == SIGINT ? "interrupted by SIGINT" : "interrupted by SIGTERM"),
              std::string::npos)
        << e.message;
    clear_interrupt();
    EXPECT_FALSE(interrupt_flag()->load());
    EXPECT_EQ(explain_interrupt(make_error(ErrorKind::kIo, "disk full")).message, "disk full");
  }
}

TEST(InterruptGuard, FirstSignalSetsTheFlagSecondOneKills) {
  EXPECT_EXIT(
      {
        InterruptGuard guard;
        std::raise(SIGTERM);
        if (interrupt_signal() != SIGTERM) std::_Exit(3);
        std::raise(SIGTERM);
        std::_Exit(4);
      },
      ::testing::KilledBySignal(SIGTERM), "");
}

TEST(InterruptGuard, RestoresThePreviousHandlers) {
  struct sigaction before = {};
  sigaction(SIGINT, nullptr, &before);
  {
    InterruptGuard outer;
    InterruptGuard inner;
    struct sigaction during = {};
    sigaction(SIGINT, nullptr, &during);
    EXPECT_NE(during.sa_handler, before.sa_handler);
  }
  struct sigaction after = {};
  sigaction(SIGINT, nullptr, &after);
  EXPECT_EQ(after.sa_handler, before.sa_handler);
  request_interrupt(SIGINT);
  EXPECT_TRUE(interrupt_requested());
  EXPECT_NE(interrupted_error().message.find("SIGINT"), std::string::npos);
  clear_interrupt();
  EXPECT_FALSE(interrupt_requested());
}

}  // namespace
}  // namespace m4face::cli
