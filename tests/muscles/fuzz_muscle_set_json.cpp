// Fuzz target: the muscle set JSON reader. Any input gives a set whose muscles all pass
// validate_muscle, or a located Error; never a crash.
#include <cstdint>
#include <cstdlib>

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace m4face::drive;
  const auto& c = fuzz::context();
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto r = parse_muscle_set_json(text, c.set, c.face, "fuzz");
  fuzz::check_error(r);
  if (r.ok())
    for (const Muscle& m : r->muscles)
      if (!validate_muscle(m).ok()) std::abort();
  return 0;
}
