// Fuzz target: the viseme/expression override parser (untrusted JSON). Any input must give
// a table or an Error, never a crash, and a parsed table only holds finite values.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "m4face/drive/high_level.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto r = m4face::drive::parse_high_level_overrides(
      text, m4face::drive::HighLevelTable::standard(), "fuzz.json");
  if (r.ok()) {
    for (const auto& v : r->visemes)
      for (double x : v.value)
        if (!std::isfinite(x)) std::abort();
    for (const auto& e : r->expressions)
      for (double x : e.value)
        if (!std::isfinite(x)) std::abort();
  } else if (r.error().where.file != "fuzz.json") {
    std::abort();
  }
  return 0;
}
