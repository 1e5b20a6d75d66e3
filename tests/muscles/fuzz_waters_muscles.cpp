// Fuzz target: Waters' muscle file reader. A parsed set is valid and writes back to text
// that reads to the same set.
#include <cstdint>
#include <cstdlib>

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace m4face::drive;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto r = parse_waters_muscles(text, "fuzz");
  fuzz::check_error(r);
  if (!r.ok()) return 0;
  for (const Muscle& m : r->muscles)
    if (!validate_muscle(m).ok()) std::abort();
  auto back = parse_waters_muscles(write_waters_muscles(*r), "fuzz");
  if (!back.ok() || back->size() != r->size()) std::abort();
  return 0;
}
