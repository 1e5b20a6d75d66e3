// FAP 1 (viseme) and FAP 2 (expression) as low-level FAP values (docs/method.md §6 step 2,
// docs/formats.md §4). The standard names the 15 visemes and 7 expressions
// but leaves their shapes to the decoder; the table here is the project's own, written
// from articulatory phonetics (jaw height, lip rounding and spreading, tongue tip and
// body) and the facial anatomy of the six basic expressions (FACS action units), with
// the values and reasons in src/high_level.cpp. A JSON file can override any entry.
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "m4face/codec/fap_frame.h"
#include "m4face/drive/fap_values.h"
#include "m4face/fapu/result.h"

namespace m4face::drive {

struct HighLevelTable {
  // visemes[i] / expressions[i]: the low-level FAP values (FAP units) of viseme i (0..14)
  // or expression i (0..6) at full strength. Entry 0 of each is neutral (all 0).
  std::array<FapValues, fapu::kNumVisemes> visemes{};
  std::array<FapValues, fapu::kNumExpressions> expressions{};

  // The project's table (see src/high_level.cpp for the reasoning per entry).
  static const HighLevelTable& standard();
};

// Reads overrides from JSON text and applies them on top of `base`. Untrusted input:
// errors are a kSyntax / kInvalid / kOutOfRange Error naming `file` and the JSON item.
// Shape (every member optional; an entry listed replaces that viseme or expression
// entirely, FAPs it does not list are 0):
//   {"visemes":     {"aa": {"open_jaw": 700, "lower_t_midlip": -80}, "5": {"44": 120}},
//    "expressions": {"joy": {"stretch_l_cornerlip": 250}}}
// Visemes and expressions are named as in fapu::visemes()/expressions() or by number;
// FAPs by name (fapu::fap_by_name) or by number 3..68; values are numbers in FAP units
// with |value| <= 100000.
Result<HighLevelTable> parse_high_level_overrides(const std::string& json_text,
                                                  const HighLevelTable& base,
                                                  const std::string& file = "");
// The most bytes load_high_level_overrides reads.
inline constexpr size_t kMaxOverridesBytes = size_t{4} << 20;
// The same, reading the file at `path`: a regular file of at most kMaxOverridesBytes
// (kIo / kLimitExceeded before anything is read); JSON syntax errors and numbers out of
// range (1e400) are kSyntax with the line and column.
Result<HighLevelTable> load_high_level_overrides(const std::string& path,
                                                 const HighLevelTable& base);

// Adds the FAP 1 blend to `out` (spec §4.3): viseme select1 x blend/63 + viseme select2
// x (1 - blend/63). Selects outside 0..14 count as the neutral viseme and blend is clamped
// to 0..63; returns false when something had to be clamped.
bool add_viseme(const HighLevelTable& table, const codec::Viseme& v, FapValues& out);
// Adds the FAP 2 blend to `out`: expression select1 x intensity1/63 + expression select2
// x intensity2/63. Selects outside 0..6 are neutral, intensities clamped to 0..63; returns
// false when something had to be clamped. init_face is not treated specially.
bool add_expression(const HighLevelTable& table, const codec::Expression& e, FapValues& out);

}  // namespace m4face::drive
