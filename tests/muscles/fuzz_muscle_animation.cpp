// Fuzz target: the muscle animation readers (JSON keyframes when the input starts with
// '{', else CSV). A parsed animation samples to finite contractions.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace m4face::drive;
  const auto& c = fuzz::context();
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto r = !text.empty() && text[0] == '{'
               ? parse_muscle_animation_json(text, c.set, builtin_expressions(), 25, "fuzz")
               : parse_muscle_animation_csv(text, c.set, builtin_expressions(), 25, "fuzz");
  fuzz::check_error(r);
  if (!r.ok()) return 0;
  std::vector<double> out(c.set.size());
  for (double t : {-1.0, 0.0, 0.37, r->last_time(), r->last_time() + 1}) {
    r->sample(t, out);
    for (double v : out)
      if (!std::isfinite(v) || v < 0) std::abort();
  }
  return 0;
}
