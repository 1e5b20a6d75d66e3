#include "m4face/conformance/report.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

namespace m4face::conformance {
namespace {

struct GroupCount {
  std::string group;
  int passed = 0, failed = 0, na = 0;
};

std::vector<GroupCount> group_counts(const Report& r) {
  std::vector<GroupCount> groups;
  for (const Check& c : r.checks) {
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const GroupCount& g) { return g.group == c.group; });
    if (it == groups.end()) it = groups.insert(groups.end(), GroupCount{c.group});
    if (!c.applicable)
      ++it->na;
    else if (c.pass)
      ++it->passed;
    else
      ++it->failed;
  }
  return groups;
}

std::string number(double v) {
  if (std::isnan(v)) return "-";
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

nlohmann::json json_number(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

// A number and its unit as text reads them: "2 mm", "600 MNS", but "3x mean step".
std::string with_unit(double v, const std::string& unit) {
  if (unit.empty() || std::isnan(v)) return number(v);
  return number(v) + (unit[0] == 'x' ? "" : " ") + unit;
}

// " (expected E +- T, measured M)" for a failure. A check with no expected value and a
// tolerance has a bound (fap.continuity: the largest step is at most 3 x the mean step);
// one with neither shows what was measured alone.
std::string figures(const Check& c) {
  const std::string measured = "measured " + with_unit(c.measured, c.unit);
  if (!std::isnan(c.expected)) {
    std::string s = " (expected " + with_unit(c.expected, c.unit);
    if (!std::isnan(c.tolerance)) s += " +- " + with_unit(c.tolerance, c.unit);
    return s + ", " + measured + ")";
  }
  if (std::isnan(c.measured)) return "";
  if (!std::isnan(c.tolerance))
    return " (at most " + with_unit(c.tolerance, c.unit) + ", " + measured + ")";
  return " (" + measured + ")";
}

}  // namespace

int Report::passed() const {
  return static_cast<int>(std::count_if(checks.begin(), checks.end(),
                                        [](const Check& c) { return c.applicable && c.pass; }));
}
int Report::failed() const {
  return static_cast<int>(std::count_if(checks.begin(), checks.end(),
                                        [](const Check& c) { return c.applicable && !c.pass; }));
}
int Report::not_applicable() const {
  return static_cast<int>(
      std::count_if(checks.begin(), checks.end(), [](const Check& c) { return !c.applicable; }));
}
void Report::append(const Report& other) {
  checks.insert(checks.end(), other.checks.begin(), other.checks.end());
  notes.insert(notes.end(), other.notes.begin(), other.notes.end());
  json_members.insert(json_members.end(), other.json_members.begin(), other.json_members.end());
}

void print_summary(const Report& r, std::ostream& out, size_t max_failures) {
  out << "m4face check: " << r.subject << " (" << r.kind << "): " << (r.ok() ? "PASS" : "FAIL")
      << ", " << r.passed() << " passed, " << r.failed() << " failed";
  if (r.not_applicable() > 0) out << ", " << r.not_applicable() << " not applicable";
  out << "\n";
  size_t width = 0;
  const std::vector<GroupCount> groups = group_counts(r);
  for (const GroupCount& g : groups) width = std::max(width, g.group.size());
  for (const GroupCount& g : groups) {
    out << "  " << g.group << std::string(width - g.group.size() + 2, ' ')
        << (g.failed ? "FAIL" : "pass") << "  " << g.passed << " passed, " << g.failed << " failed";
    if (g.na) out << ", " << g.na << " not applicable";
    out << "\n";
  }
  for (const std::string& n : r.notes) out << "  " << n << "\n";
  // Which failures to show: with a bound, every failing check id gets its share of it
  // first (a stream with a blank at the end of every line must not hide its range
  // failures behind hundreds of syntax findings), then the rest in order.
  std::vector<size_t> failing;
  std::vector<std::string> ids;  // failing check ids, in order of first appearance
  for (size_t i = 0; i < r.checks.size(); ++i) {
    const Check& c = r.checks[i];
    if (!c.applicable || c.pass) continue;
    failing.push_back(i);
    if (std::find(ids.begin(), ids.end(), c.id) == ids.end()) ids.push_back(c.id);
  }
  std::vector<bool> show(r.checks.size(), max_failures == 0 || failing.size() <= max_failures);
  if (max_failures != 0 && failing.size() > max_failures) {
    const size_t share = std::max<size_t>(1, max_failures / ids.size());
    std::vector<size_t> used(ids.size(), 0);
    size_t shown = 0;
    for (size_t i : failing) {
      const size_t k =
          static_cast<size_t>(std::find(ids.begin(), ids.end(), r.checks[i].id) - ids.begin());
      if (shown < max_failures && used[k] < share) {
        show[i] = true;
        ++used[k];
        ++shown;
      }
    }
    for (size_t i : failing)
      if (shown < max_failures && !show[i]) {
        show[i] = true;
        ++shown;
      }
  }
  std::vector<size_t> left(ids.size(), 0);  // per id, the failures not shown
  for (size_t i : failing) {
    const Check& c = r.checks[i];
    if (!show[i]) {
      ++left[static_cast<size_t>(std::find(ids.begin(), ids.end(), c.id) - ids.begin())];
      continue;
    }
    out << "FAIL " << c.id << ": ";
    if (!c.location.empty()) out << c.location << ": ";
    out << c.item;
    if (!c.message.empty()) out << ": " << c.message;
    out << figures(c) << "\n";
  }
  size_t hidden = 0;
  for (size_t n : left) hidden += n;
  if (hidden > 0) {
    out << "  ... and " << hidden << " more failures (";
    bool first = true;
    for (size_t k = 0; k < ids.size(); ++k) {
      if (left[k] == 0) continue;
      out << (first ? "" : ", ") << ids[k] << " " << left[k];
      first = false;
    }
    out << "; --json lists them all)\n";
  }
}

std::string to_json(const Report& r, int indent) {
  nlohmann::json j;
  j["subject"] = r.subject;
  j["kind"] = r.kind;
  j["pass"] = r.ok();
  j["totals"] = {{"checks", r.checks.size()},
                 {"passed", r.passed()},
                 {"failed", r.failed()},
                 {"not_applicable", r.not_applicable()}};
  nlohmann::json groups = nlohmann::json::array();
  for (const GroupCount& g : group_counts(r))
    groups.push_back(
        {{"group", g.group}, {"passed", g.passed}, {"failed", g.failed}, {"not_applicable", g.na}});
  j["groups"] = std::move(groups);
  j["notes"] = r.notes;
  nlohmann::json checks = nlohmann::json::array();
  for (const Check& c : r.checks) {
    checks.push_back({{"id", c.id},
                      {"group", c.group},
                      {"item", c.item},
                      {"fap", c.fap ? nlohmann::json(c.fap) : nlohmann::json(nullptr)},
                      {"value", json_number(c.value)},
                      {"expected", json_number(c.expected)},
                      {"measured", json_number(c.measured)},
                      {"tolerance", json_number(c.tolerance)},
                      {"unit", c.unit},
                      {"pass", c.pass},
                      {"applicable", c.applicable},
                      {"location", c.location},
                      {"message", c.message}});
  }
  j["checks"] = std::move(checks);
  for (const auto& [key, value] : r.json_members) {
    nlohmann::json v = nlohmann::json::parse(value, nullptr, false);
    j[key] = v.is_discarded() ? nlohmann::json(value) : std::move(v);  // not JSON: a string
  }
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace m4face::conformance
