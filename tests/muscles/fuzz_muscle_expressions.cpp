// Fuzz target: the muscle expression readers (JSON and Waters' macro format, chosen by the
// first byte). Parsed activations are finite and in range.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace m4face::drive;
  const auto& c = fuzz::context();
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto r = !text.empty() && text[0] == '{' ? parse_muscle_expressions_json(text, c.set, "fuzz")
                                           : parse_waters_expressions(text, c.set, "fuzz");
  fuzz::check_error(r);
  if (!r.ok()) return 0;
  for (const MuscleExpression& e : r->expressions)
    for (const auto& [m, a] : e.activations)
      if (!(a >= 0 && a <= kMaxContraction) || c.set.find(m) < 0) std::abort();
  return 0;
}
