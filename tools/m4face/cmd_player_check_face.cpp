// m4face check --face F [STREAM]: face conformance (scaffold; filled in by the face half
// of issue 13).
#include "cmd_player_check.h"
#include "command.h"

namespace m4face::cli {

int check_face(const CheckOptions&, conformance::Report&) {
  return fail("check", "face checks are not built yet");
}

}  // namespace m4face::cli
