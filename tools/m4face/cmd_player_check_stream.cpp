// m4face check STREAM: stream and bitstream conformance (scaffold; filled in by the
// stream half of issue 13).
#include "cmd_player_check.h"
#include "command.h"

namespace m4face::cli {

int check_stream(const CheckOptions&, conformance::Report&) {
  return fail("check", "stream checks are not built yet");
}

}  // namespace m4face::cli
