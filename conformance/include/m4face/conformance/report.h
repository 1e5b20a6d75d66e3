// What every conformance check reports, and the two ways it is shown without pictures:
// the terminal summary and the JSON object (README "m4face check" documents the keys).
// Stream checks (stream.h) and face checks (face.h) both fill a Report.
#pragma once

#include <cmath>
#include <iosfwd>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace m4face::conformance {

inline constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

// One check of one item. Numbers that do not apply stay NaN (JSON null).
struct Check {
  std::string id;            // the check's id in conformance/README.md, e.g. "fap.motion"
  std::string group;         // the summary line it counts in, e.g. "FAP motion"
  std::string item;          // what was checked: "FAP 19 close_t_l_eyelid", "feature point 2.1"
  int fap = 0;               // 1..68 when the item is a FAP, else 0
  double value = kNone;      // what was driven (FAP units), or the item's own value
  double expected = kNone;   // expected measure
  double measured = kNone;   // measured
  double tolerance = kNone;  // allowed |measured - expected| (or bound), same units
  bool pass = true;
  bool applicable = true;  // false: listed as not applicable (reason in `message`)
  std::string unit;        // unit of expected/measured/tolerance ("mm", "rad", "", ...)
  std::string location;    // file:line:col, or "byte B (bit b)", when it applies
  std::string message;     // what failed, or why it does not apply; may be empty
};

struct Report {
  std::string subject;  // the stream's or face's name as the user gave it
  std::string kind;     // "stream", "bitstream" or "face"
  std::vector<Check> checks;
  std::vector<std::string> notes;  // lines shown under the summary (hashes, settings, ...)
  // Extra top-level members of the JSON object: (key, value as JSON text), e.g. the
  // stream checks' "md5" and "framecrc". print_summary does not show them.
  std::vector<std::pair<std::string, std::string>> json_members;

  Check& add(Check c) { return checks.emplace_back(std::move(c)); }
  int passed() const;
  int failed() const;
  int not_applicable() const;
  bool ok() const { return failed() == 0; }
  // Appends `other`'s checks and notes (a face check with a stream, say).
  void append(const Report& other);
};

// Terminal summary: a header line, one line per group (in order of first appearance) with
// pass/fail counts, the notes, then every failure with location, expected and measured.
// `max_failures` bounds the list (0: all): each failing check id gets its share of it
// first, then the others follow in order; the ones left out are counted per id.
void print_summary(const Report& report, std::ostream& out, size_t max_failures = 0);

// One JSON object: {"subject", "kind", "pass", "totals": {"checks", "passed", "failed",
// "not_applicable"}, "groups": [{"group", "passed", "failed"}], "notes": [...],
// "checks": [{"id", "group", "item", "fap", "value", "expected", "measured", "tolerance",
// "unit", "pass", "applicable", "location", "message"}], then the json_members}. NaN
// numbers are null.
std::string to_json(const Report& report, int indent = 2);

}  // namespace m4face::conformance
