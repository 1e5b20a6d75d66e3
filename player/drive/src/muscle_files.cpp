// Muscle sets, expressions and animations: JSON and Waters' text formats (muscle_files.h).
#include "m4face/drive/muscle_files.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "m4face/base/json_error.h"
#include "m4face/base/read_file.h"
#include "m4face/face/vec3.h"

namespace m4face::drive {
namespace {

using nlohmann::json;

// Line and column (1-based) of byte `offset` of `text`.
Location location_at(const std::string& text, const std::string& file, size_t offset) {
  Location loc;
  loc.file = file;
  loc.line = 1;
  loc.column = 1;
  offset = std::min(offset, text.size());
  for (size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++loc.line;
      loc.column = 1;
    } else {
      ++loc.column;
    }
  }
  return loc;
}

// Finds where a JSON error should point: the quoted `needle` at or after `from`, else
// `from` itself.
size_t find_quoted(const std::string& text, const std::string& needle, size_t from) {
  const size_t at = text.find("\"" + needle + "\"", std::min(from, text.size()));
  return at == std::string::npos ? from : at;
}

Error error_at(ErrorKind kind, const std::string& text, const std::string& file, size_t offset,
               std::string message, std::string item = {}) {
  Location loc = location_at(text, file, offset);
  loc.item = std::move(item);
  return make_error(kind, std::move(message), std::move(loc));
}

Result<json> parse_json(const std::string& text, const std::string& file) {
  json doc = json::parse(text, nullptr, false);  // no exceptions: 1e400 is an error too
  if (!doc.is_discarded()) return doc;
  Error e = json_syntax_error<json>(text, file);
  e.message = "invalid JSON: " + e.message.substr(6);  // after "JSON: "
  return e;
}

bool iequal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

std::optional<double> to_double(std::string_view s) {
  double v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end) return std::nullopt;
  return v;
}

// A text file as lines of whitespace-separated tokens with their columns. Blank lines
// and lines whose first token starts with '#' are skipped.
struct Token {
  std::string_view text;
  int64_t column = 0;
};
struct Line {
  int64_t number = 0;
  std::vector<Token> tokens;
};

std::vector<Line> tokenize(const std::string& text) {
  std::vector<Line> lines;
  size_t start = 0;
  int64_t number = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++number;
    Line line;
    line.number = number;
    for (size_t i = start; i < end;) {
      while (i < end && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r')) ++i;
      if (i >= end) break;
      const size_t b = i;
      while (i < end && text[i] != ' ' && text[i] != '\t' && text[i] != '\r') ++i;
      line.tokens.push_back(
          {std::string_view(text).substr(b, i - b), static_cast<int64_t>(b - start + 1)});
    }
    if (!line.tokens.empty() && line.tokens[0].text[0] != '#') lines.push_back(std::move(line));
    if (end == text.size()) break;
    start = end + 1;
  }
  return lines;
}

Error text_error(ErrorKind kind, const std::string& file, int64_t line, int64_t col,
                 std::string msg, std::string item = {}) {
  return make_error(kind, std::move(msg), Location{file, line, col, -1, std::move(item)});
}

// Reads the count line of a Waters file.
Result<size_t> read_count(const std::vector<Line>& lines, const std::string& file,
                          const char* what) {
  if (lines.empty())
    return text_error(ErrorKind::kTruncated, file, 1, 1,
                      std::string("empty file: expected the number of ") + what);
  const Line& l = lines[0];
  const auto n = to_double(l.tokens[0].text);
  if (l.tokens.size() != 1 || !n || *n < 0 || *n != std::floor(*n) ||
      *n > static_cast<double>(kMaxMuscles))
    return text_error(ErrorKind::kSyntax, file, l.number, l.tokens[0].column,
                      std::string("expected the number of ") + what + " (0.." +
                          std::to_string(kMaxMuscles) + "), got '" + std::string(l.tokens[0].text) +
                          "'");
  return static_cast<size_t>(*n);
}

// The muscle's geometry error, at the given line and column.
Status check_muscle(const Muscle& m, const std::string& file, int64_t line, int64_t col) {
  Status st = validate_muscle(m);
  if (st.ok()) return st;
  Error e = st.error();
  e.where.file = file;
  e.where.line = line;
  e.where.column = col;
  return e;
}

Result<Vec3> json_position(const json& v, const face::FaceModel& face, const std::string& text,
                           const std::string& file, size_t at, const std::string& what) {
  const auto bad = [&](const std::string& m) {
    return error_at(ErrorKind::kInvalid, text, file, at, what + ": " + m, what);
  };
  const auto vec = [&](const json& a, Vec3& out) -> bool {
    if (!a.is_array() || a.size() != 3) return false;
    for (size_t k = 0; k < 3; ++k) {
      if (!a[k].is_number()) return false;
      out[k] = a[k].get<double>();
      if (!std::isfinite(out[k])) return false;
    }
    return true;
  };
  Vec3 p{};
  if (v.is_array()) {
    if (!vec(v, p)) return bad("expected [x, y, z] with finite numbers");
    return p;
  }
  if (!v.is_object() || !v.contains("feature_point") || !v["feature_point"].is_string())
    return bad(
        "expected [x, y, z] or {\"feature_point\": \"N.M\", \"offset\": [..], \"offset_fapu\": "
        "[..]}");
  for (auto it = v.begin(); it != v.end(); ++it)
    if (it.key() != "feature_point" && it.key() != "offset" && it.key() != "offset_fapu")
      return bad("unknown member '" + it.key() + "' (expected feature_point, offset, offset_fapu)");
  const std::string name = v["feature_point"].get<std::string>();
  const face::FeaturePoint* fp = face.feature_point(name);
  if (!fp) return bad("'" + name + "' is not an MPEG-4 feature point name (such as 8.3)");
  if (!fp->present) return bad("the face has no feature point " + name);
  p = {fp->position.x, fp->position.y, fp->position.z};
  if (v.contains("offset")) {
    Vec3 o;
    if (!vec(v["offset"], o)) return bad("offset: expected [dx, dy, dz] in model units");
    for (size_t k = 0; k < 3; ++k) p[k] += o[k];
  }
  if (v.contains("offset_fapu")) {
    Vec3 o;
    if (!vec(v["offset_fapu"], o)) return bad("offset_fapu: expected [dx ES0, dy ENS0, dz ES0]");
    const double es = face.fapus.es * 1024, ens = face.fapus.ens * 1024;
    p[0] += o[0] * es;
    p[1] += o[1] * ens;
    p[2] += o[2] * es;
  }
  return p;
}

// The shortest text that reads back to the same double.
std::string fmt9(double v) {
  char b[40];
  auto [p, ec] = std::to_chars(b, b + sizeof b, v);
  return ec == std::errc() ? std::string(b, p) : std::string("nan");
}

// Checked before reading, as the face's texture and the high-level overrides are: a
// regular file (not /dev/zero or a FIFO, which would be read until memory runs out) of at
// most max_bytes (base/read_file.h).
Result<std::string> read_file(const std::string& path, uint64_t max_bytes) {
  return read_regular_file(path, max_bytes, "muscle file");
}

bool looks_like_json(const std::string& text) {
  for (char c : text) {
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') continue;
    return c == '{';
  }
  return false;
}

// An activation or animation value: finite, 0..kMaxContraction.
std::string value_problem(double v) {
  if (std::isnan(v)) return "is NaN";
  if (!std::isfinite(v)) return "is not finite";
  if (v < 0) return "is negative (contractions and weights are >= 0)";
  if (v > kMaxContraction) return "is above the limit " + fmt9(kMaxContraction);
  return {};
}

}  // namespace

// ---- muscle sets ----

Result<MuscleSet> parse_muscle_set_json(const std::string& text, const MuscleSet& base,
                                        const face::FaceModel& face, const std::string& file) {
  auto doc = parse_json(text, file);
  if (!doc) return doc.error();
  const size_t top = text.find("\"muscles\"");
  if (!doc->is_object() || !doc->contains("muscles") || !(*doc)["muscles"].is_array())
    return error_at(ErrorKind::kInvalid, text, file, 0, "expected {\"muscles\": [ ... ]}");
  for (auto it = doc->begin(); it != doc->end(); ++it)
    if (it.key() != "muscles")
      return error_at(ErrorKind::kInvalid, text, file, find_quoted(text, it.key(), 0),
                      "unknown member '" + it.key() + "' (expected muscles)");
  MuscleSet set = base;
  size_t cursor = top == std::string::npos ? 0 : top;
  const json& arr = (*doc)["muscles"];
  if (arr.size() + base.size() > kMaxMuscles)
    return error_at(ErrorKind::kLimitExceeded, text, file, cursor,
                    "more than " + std::to_string(kMaxMuscles) + " muscles");
  for (const json& item : arr) {
    if (!item.is_object() || !item.contains("name") || !item["name"].is_string() ||
        item["name"].get<std::string>().empty())
      return error_at(ErrorKind::kInvalid, text, file, cursor,
                      "each muscle is an object with a non-empty \"name\"");
    const std::string name = item["name"].get<std::string>();
    const size_t at = find_quoted(text, name, cursor);
    cursor = at;
    const auto bad = [&](const std::string& key, const std::string& m) {
      return error_at(ErrorKind::kInvalid, text, file,
                      key.empty() ? at : find_quoted(text, key, at), "muscle " + name + ": " + m,
                      name);
    };
    static const char* kKeys[] = {
        "name",       "kind",          "remove",         "attachment", "insertion", "centre",
        "zone_angle", "falloff_start", "falloff_finish", "tension",    "semi_axes", "purse",
        "lip"};
    for (auto it = item.begin(); it != item.end(); ++it) {
      if (std::find_if(std::begin(kKeys), std::end(kKeys),
                       [&](const char* k) { return it.key() == k; }) == std::end(kKeys))
        return bad(it.key(), "unknown member '" + it.key() + "'");
    }
    const int existing = set.find(name);
    if (item.contains("remove")) {
      if (!item["remove"].is_boolean()) return bad("remove", "remove must be true or false");
      if (item["remove"].get<bool>()) {
        if (existing < 0) return bad("", "cannot remove: no muscle of that name in the set");
        set.muscles.erase(set.muscles.begin() + existing);
        continue;
      }
    }
    Muscle m;
    const bool is_new = existing < 0;
    if (!is_new) m = set.muscles[static_cast<size_t>(existing)];
    m.name = name;
    if (item.contains("kind")) {
      const json& k = item["kind"];
      const std::string ks = k.is_string() ? k.get<std::string>() : "";
      if (ks == "linear")
        m.kind = MuscleKind::kLinear;
      else if (ks == "sphincter")
        m.kind = MuscleKind::kSphincter;
      else if (ks == "jaw")
        m.kind = MuscleKind::kJaw;
      else
        return bad("kind", "kind must be \"linear\", \"sphincter\" or \"jaw\"");
    }
    if (item.contains("lip")) {
      const json& l = item["lip"];
      const std::string ls = l.is_string() ? l.get<std::string>() : "";
      if (ls == "both")
        m.lip = MuscleLip::kBoth;
      else if (ls == "upper")
        m.lip = MuscleLip::kUpper;
      else if (ls == "lower")
        m.lip = MuscleLip::kLower;
      else
        return bad("lip", "lip must be \"both\", \"upper\" or \"lower\"");
    }
    const auto number = [&](const char* key, double& out) -> Status {
      if (!item.contains(key)) return {};
      if (!item[key].is_number() || !std::isfinite(item[key].get<double>()))
        return bad(key, std::string(key) + " must be a finite number");
      out = item[key].get<double>();
      return {};
    };
    bool has_geometry = false;
    for (const char* key : {"attachment", "insertion", "centre"}) {
      if (!item.contains(key)) continue;
      has_geometry = true;
      auto p = json_position(item[key], face, text, file, find_quoted(text, key, at),
                             "muscle " + name + ": " + key);
      if (!p) return p.error();
      if (std::string(key) == "insertion") {
        m.insertion = *p;
      } else {
        m.attachment = *p;
        if (std::string(key) == "centre") m.insertion = *p;
      }
    }
    if (is_new && m.kind != MuscleKind::kJaw && !has_geometry)
      return bad("", "a new muscle needs its attachment and insertion (or a sphincter its centre)");
    if (is_new && m.kind == MuscleKind::kLinear) {
      if (!item.contains("attachment") || !item.contains("insertion"))
        return bad("", "a new linear muscle needs both attachment and insertion");
      m.falloff_start = face::distance(m.attachment, m.insertion);
      m.falloff_finish = 1.4 * m.falloff_start;
      m.zone_angle_deg = 40;
    }
    if (is_new && m.kind == MuscleKind::kSphincter) {
      m.falloff_start = 0.5;
      m.falloff_finish = 1;
      if (!item.contains("semi_axes")) return bad("", "a new sphincter needs semi_axes [a, b, d]");
    }
    for (auto [key, field] :
         {std::pair{"zone_angle", &m.zone_angle_deg}, std::pair{"falloff_start", &m.falloff_start},
          std::pair{"falloff_finish", &m.falloff_finish}, std::pair{"tension", &m.tension},
          std::pair{"purse", &m.purse}})
      if (Status st = number(key, *field); !st.ok()) return st.error();
    if (item.contains("semi_axes")) {
      const json& a = item["semi_axes"];
      if (!a.is_array() || a.size() != 3) return bad("semi_axes", "semi_axes must be [a, b, d]");
      for (size_t k = 0; k < 3; ++k) {
        if (!a[k].is_number()) return bad("semi_axes", "semi_axes must be numbers");
        m.semi_axes[k] = a[k].get<double>();
      }
    }
    if (m.kind == MuscleKind::kSphincter) m.insertion = m.attachment;
    if (Status st = validate_muscle(m); !st.ok()) {
      Error e = st.error();
      const Location loc = location_at(text, file, at);
      e.where.file = file;
      e.where.line = loc.line;
      e.where.column = loc.column;
      return e;
    }
    if (is_new)
      set.muscles.push_back(m);
    else
      set.muscles[static_cast<size_t>(existing)] = m;
  }
  return set;
}

Result<MuscleSet> parse_waters_muscles(const std::string& text, const std::string& file) {
  const std::vector<Line> lines = tokenize(text);
  auto count = read_count(lines, file, "muscles");
  if (!count) return count.error();
  MuscleSet set;
  size_t li = 1;
  const auto next = [&](size_t want, const char* what,
                        const std::string& muscle) -> Result<const Line*> {
    if (li >= lines.size()) {
      const int64_t last = lines.empty() ? 1 : lines.back().number + 1;
      return text_error(ErrorKind::kTruncated, file, last, 1,
                        "the file ends early: expected " + std::string(what) +
                            (muscle.empty() ? "" : " of muscle " + muscle),
                        muscle);
    }
    const Line& l = lines[li++];
    if (l.tokens.size() != want)
      return text_error(ErrorKind::kSyntax, file, l.number, l.tokens[0].column,
                        "expected " + std::string(what) + " (" + std::to_string(want) + " value" +
                            (want == 1 ? "" : "s") + " on the line), found " +
                            std::to_string(l.tokens.size()),
                        muscle);
    return &l;
  };
  for (size_t k = 0; k < *count; ++k) {
    auto name_line = next(1, "a muscle name", "");
    if (!name_line) return name_line.error();
    Muscle m;
    m.name = std::string((*name_line)->tokens[0].text);
    const int64_t name_row = (*name_line)->number;
    if (set.find(m.name) >= 0)
      return text_error(ErrorKind::kInvalid, file, name_row, 1, "a second muscle called " + m.name,
                        m.name);
    const char* what[3] = {"the head (attachment) x y z", "the tail (insertion) x y z",
                           "fall-off-start fall-off-finish zone-angle tension"};
    double* fields[3][4] = {{&m.attachment[0], &m.attachment[1], &m.attachment[2], nullptr},
                            {&m.insertion[0], &m.insertion[1], &m.insertion[2], nullptr},
                            {&m.falloff_start, &m.falloff_finish, &m.zone_angle_deg, &m.tension}};
    for (int r = 0; r < 3; ++r) {
      const size_t want = r < 2 ? 3 : 4;
      auto l = next(want, what[r], m.name);
      if (!l) return l.error();
      for (size_t t = 0; t < want; ++t) {
        const Token& tok = (*l)->tokens[t];
        const auto v = to_double(tok.text);
        if (!v || !std::isfinite(*v))
          return text_error(ErrorKind::kSyntax, file, (*l)->number, tok.column,
                            "expected a finite number for " + std::string(what[r]) + ", got '" +
                                std::string(tok.text) + "'",
                            m.name);
        *fields[r][t] = *v;
      }
      if (r == 2) {
        const Line& fl = **l;
        if (!(m.zone_angle_deg > 0 && m.zone_angle_deg < 180))
          return text_error(ErrorKind::kOutOfRange, file, fl.number, fl.tokens[2].column,
                            "muscle " + m.name + ": zone angle must be in (0, 180) degrees, got " +
                                std::string(fl.tokens[2].text),
                            m.name);
        if (!(m.falloff_start > 0 && m.falloff_start < m.falloff_finish))
          return text_error(
              ErrorKind::kOutOfRange, file, fl.number, fl.tokens[0].column,
              "muscle " + m.name +
                  ": fall-off start must be positive and less than fall-off finish, got " +
                  std::string(fl.tokens[0].text) + " and " + std::string(fl.tokens[1].text),
              m.name);
        if (!(m.tension > 0))
          return text_error(ErrorKind::kOutOfRange, file, fl.number, fl.tokens[3].column,
                            "muscle " + m.name + ": tension must be positive, got " +
                                std::string(fl.tokens[3].text),
                            m.name);
      }
    }
    if (Status st = check_muscle(m, file, name_row + 1, 1); !st.ok()) return st.error();
    set.muscles.push_back(std::move(m));
  }
  if (li < lines.size())
    return text_error(
        ErrorKind::kTrailingData, file, lines[li].number, lines[li].tokens[0].column,
        "more lines after the " + std::to_string(*count) + " muscles the count announces");
  return set;
}

std::string write_waters_muscles(const MuscleSet& set) {
  size_t n = 0;
  for (const Muscle& m : set.muscles) n += m.kind == MuscleKind::kLinear;
  std::string out = std::to_string(n) + "\n";
  for (const Muscle& m : set.muscles) {
    if (m.kind != MuscleKind::kLinear) continue;
    out += m.name + "\n";
    out += fmt9(m.attachment[0]) + " " + fmt9(m.attachment[1]) + " " + fmt9(m.attachment[2]) + "\n";
    out += fmt9(m.insertion[0]) + " " + fmt9(m.insertion[1]) + " " + fmt9(m.insertion[2]) + "\n";
    out += fmt9(m.falloff_start) + " " + fmt9(m.falloff_finish) + " " + fmt9(m.zone_angle_deg) +
           " " + fmt9(m.tension) + "\n";
  }
  return out;
}

Result<MuscleSet> load_muscle_set(const std::string& path, const MuscleSet& base,
                                  const face::FaceModel& face, uint64_t max_bytes) {
  auto text = read_file(path, max_bytes);
  if (!text) return text.error();
  if (looks_like_json(*text)) return parse_muscle_set_json(*text, base, face, path);
  auto w = parse_waters_muscles(*text, path);
  if (!w) return w.error();
  MuscleSet set = base;
  for (Muscle& m : w->muscles) {
    const int i = set.find(m.name);
    if (i >= 0)
      set.muscles[static_cast<size_t>(i)] = std::move(m);
    else
      set.muscles.push_back(std::move(m));
  }
  return set;
}

// ---- expressions ----

Result<MuscleExpressions> parse_muscle_expressions_json(const std::string& text,
                                                        const MuscleSet& set,
                                                        const std::string& file) {
  auto doc = parse_json(text, file);
  if (!doc) return doc.error();
  if (!doc->is_object() || !doc->contains("expressions") || !(*doc)["expressions"].is_object())
    return error_at(
        ErrorKind::kInvalid, text, file, 0,
        "expected {\"expressions\": {\"name\": {\"Muscle_Name\": activation, ...}, ...}}");
  for (auto it = doc->begin(); it != doc->end(); ++it)
    if (it.key() != "expressions")
      return error_at(ErrorKind::kInvalid, text, file, find_quoted(text, it.key(), 0),
                      "unknown member '" + it.key() + "' (expected expressions)");
  MuscleExpressions out;
  size_t cursor = text.find("\"expressions\"");
  if (cursor == std::string::npos) cursor = 0;
  const json& obj = (*doc)["expressions"];
  if (obj.size() > kMaxMuscles)
    return error_at(ErrorKind::kLimitExceeded, text, file, cursor, "too many expressions");
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const size_t at = find_quoted(text, it.key(), cursor);
    cursor = at;
    if (it.key().empty())
      return error_at(ErrorKind::kInvalid, text, file, at, "an expression needs a name");
    if (out.find(it.key()) >= 0)
      return error_at(ErrorKind::kInvalid, text, file, at,
                      "expression " + it.key() + " is given twice", it.key());
    if (!it.value().is_object())
      return error_at(ErrorKind::kInvalid, text, file, at,
                      "expression " + it.key() + ": expected {\"Muscle_Name\": activation, ...}",
                      it.key());
    MuscleExpression e;
    e.name = it.key();
    for (auto m = it.value().begin(); m != it.value().end(); ++m) {
      const size_t mat = find_quoted(text, m.key(), at);
      if (set.find(m.key()) < 0)
        return error_at(ErrorKind::kMissing, text, file, mat,
                        "expression " + e.name + ": unknown muscle '" + m.key() + "'", m.key());
      if (!m.value().is_number())
        return error_at(
            ErrorKind::kInvalid, text, file, mat,
            "expression " + e.name + ": the activation of " + m.key() + " must be a number",
            m.key());
      const double v = m.value().get<double>();
      if (std::string p = value_problem(v); !p.empty())
        return error_at(ErrorKind::kOutOfRange, text, file, mat,
                        "expression " + e.name + ": the activation of " + m.key() + " " + p,
                        m.key());
      e.activations.emplace_back(m.key(), v);
    }
    out.expressions.push_back(std::move(e));
  }
  return out;
}

Result<MuscleExpressions> parse_waters_expressions(const std::string& text, const MuscleSet& set,
                                                   const std::string& file) {
  const std::vector<Line> lines = tokenize(text);
  auto count = read_count(lines, file, "expressions");
  if (!count) return count.error();
  MuscleExpressions out;
  for (size_t li = 1; li < lines.size(); ++li) {
    const Line& l = lines[li];
    if (l.tokens.size() == 1) {
      const std::string name(l.tokens[0].text);
      if (to_double(name))
        return text_error(
            ErrorKind::kSyntax, file, l.number, l.tokens[0].column,
            "expected an expression name or 'Muscle_Name activation' pairs, got a lone number");
      if (out.find(name) >= 0)
        return text_error(ErrorKind::kInvalid, file, l.number, l.tokens[0].column,
                          "expression " + name + " is given twice", name);
      if (out.expressions.size() == *count)
        return text_error(
            ErrorKind::kTrailingData, file, l.number, l.tokens[0].column,
            "more expressions than the count " + std::to_string(*count) + " announces");
      out.expressions.push_back({name, {}});
      continue;
    }
    if (out.expressions.empty())
      return text_error(
          ErrorKind::kSyntax, file, l.number, l.tokens[0].column,
          "expected an expression name line (one word) before its muscle activations");
    if (l.tokens.size() % 2 != 0)
      return text_error(
          ErrorKind::kSyntax, file, l.number, l.tokens.back().column,
          "expected 'Muscle_Name activation' pairs: this line has an odd number of words");
    MuscleExpression& e = out.expressions.back();
    for (size_t t = 0; t < l.tokens.size(); t += 2) {
      const std::string muscle(l.tokens[t].text);
      if (set.find(muscle) < 0)
        return text_error(ErrorKind::kMissing, file, l.number, l.tokens[t].column,
                          "expression " + e.name + ": unknown muscle '" + muscle + "'", muscle);
      const auto v = to_double(l.tokens[t + 1].text);
      if (!v)
        return text_error(ErrorKind::kSyntax, file, l.number, l.tokens[t + 1].column,
                          "expression " + e.name + ": expected the activation of " + muscle +
                              ", got '" + std::string(l.tokens[t + 1].text) + "'",
                          muscle);
      if (std::string p = value_problem(*v); !p.empty())
        return text_error(ErrorKind::kOutOfRange, file, l.number, l.tokens[t + 1].column,
                          "expression " + e.name + ": the activation of " + muscle + " " + p,
                          muscle);
      if (e.activations.size() >= kMaxMuscles)
        return text_error(ErrorKind::kLimitExceeded, file, l.number, l.tokens[t].column,
                          "too many activations");
      e.activations.emplace_back(muscle, *v);
    }
  }
  if (out.expressions.size() != *count) {
    const int64_t last = lines.empty() ? 1 : lines.back().number + 1;
    return text_error(ErrorKind::kTruncated, file, last, 1,
                      "the file ends after " + std::to_string(out.expressions.size()) +
                          " expressions; the count says " + std::to_string(*count));
  }
  return out;
}

std::string write_waters_expressions(const MuscleExpressions& e) {
  std::string out = std::to_string(e.expressions.size()) + "\n";
  for (const MuscleExpression& x : e.expressions) {
    out += x.name + "\n";
    for (size_t i = 0; i < x.activations.size(); ++i) {
      out += x.activations[i].first + " " + fmt9(x.activations[i].second);
      out += (i % 2 == 1 || i + 1 == x.activations.size()) ? "\n" : "\t";
    }
  }
  return out;
}

Result<MuscleExpressions> load_muscle_expressions(const std::string& path, const MuscleSet& set,
                                                  uint64_t max_bytes) {
  auto text = read_file(path, max_bytes);
  if (!text) return text.error();
  if (looks_like_json(*text)) return parse_muscle_expressions_json(*text, set, path);
  return parse_waters_expressions(*text, set, path);
}

// ---- animations ----

namespace {

// A channel by name: a muscle first, then an expression.
std::optional<MuscleAnimation::Channel> resolve_channel(const std::string& name,
                                                        const MuscleSet& set,
                                                        const MuscleExpressions& expressions) {
  MuscleAnimation::Channel c;
  c.name = name;
  if (const int m = set.find(name); m >= 0) {
    c.muscles.emplace_back(static_cast<uint32_t>(m), 1.0);
    return c;
  }
  const int e = expressions.find(name);
  if (e < 0) return std::nullopt;
  for (const auto& [muscle, a] : expressions.expressions[static_cast<size_t>(e)].activations) {
    const int m = set.find(muscle);
    if (m < 0) return std::nullopt;
    c.muscles.emplace_back(static_cast<uint32_t>(m), a);
  }
  return c;
}

}  // namespace

void MuscleAnimation::sample(double t, std::span<double> out) const {
  std::fill(out.begin(), out.end(), 0.0);
  if (times.empty()) return;
  const size_t nc = channels.size();
  size_t k0 = 0, k1 = 0;
  double u = 0;
  if (t <= times.front()) {
    k0 = k1 = 0;
  } else if (t >= times.back()) {
    k0 = k1 = times.size() - 1;
  } else {
    k1 = static_cast<size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin());
    k0 = k1 - 1;
    u = (t - times[k0]) / (times[k1] - times[k0]);
  }
  for (size_t c = 0; c < nc; ++c) {
    const double v = (1 - u) * values[k0 * nc + c] + u * values[k1 * nc + c];
    if (v == 0) continue;
    for (const auto& [m, w] : channels[c].muscles)
      if (m < out.size()) out[m] += v * w;
  }
}

Result<MuscleAnimation> parse_muscle_animation_csv(const std::string& text, const MuscleSet& set,
                                                   const MuscleExpressions& expressions, double fps,
                                                   const std::string& file) {
  // Lines of comma-separated cells (spaces around cells trimmed).
  struct Cell {
    std::string text;
    int64_t column;
  };
  std::vector<std::pair<int64_t, std::vector<Cell>>> rows;
  {
    size_t start = 0;
    int64_t number = 0;
    while (start <= text.size()) {
      size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      ++number;
      std::string_view line = std::string_view(text).substr(start, end - start);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      const size_t first = line.find_first_not_of(" \t");
      if (first != std::string_view::npos && line[first] != '#') {
        std::vector<Cell> cells;
        size_t b = 0;
        for (;;) {
          const size_t comma = line.find(',', b);
          const size_t e = comma == std::string_view::npos ? line.size() : comma;
          std::string_view cell = line.substr(b, e - b);
          size_t lead = 0;
          while (lead < cell.size() && (cell[lead] == ' ' || cell[lead] == '\t')) ++lead;
          cell.remove_prefix(lead);
          while (!cell.empty() && (cell.back() == ' ' || cell.back() == '\t'))
            cell.remove_suffix(1);
          cells.push_back({std::string(cell), static_cast<int64_t>(b + lead + 1)});
          if (comma == std::string_view::npos) break;
          b = comma + 1;
        }
        rows.emplace_back(number, std::move(cells));
      }
      if (end == text.size()) break;
      start = end + 1;
    }
  }
  if (rows.empty())
    return text_error(ErrorKind::kTruncated, file, 1, 1,
                      "empty file: expected a header 'time,<muscle or expression>,...'");
  const auto& header = rows[0].second;
  const int64_t hl = rows[0].first;
  const bool by_frame = iequal(header[0].text, "frame");
  if (!by_frame && !iequal(header[0].text, "time"))
    return text_error(
        ErrorKind::kSyntax, file, hl, header[0].column,
        "the first column must be 'time' (seconds) or 'frame', got '" + header[0].text + "'");
  if (by_frame && !(fps > 0 && std::isfinite(fps)))
    return text_error(ErrorKind::kUsage, file, hl, header[0].column,
                      "a 'frame' column needs a positive frame rate");
  if (header.size() < 2)
    return text_error(
        ErrorKind::kSyntax, file, hl, header[0].column + 5,
        "expected at least one muscle or expression column after '" + header[0].text + "'");
  if (header.size() > kMaxMuscles)
    return text_error(ErrorKind::kLimitExceeded, file, hl, 1, "too many columns");
  MuscleAnimation anim;
  anim.muscle_count = set.size();
  for (size_t c = 1; c < header.size(); ++c) {
    for (size_t d = 1; d < c; ++d)
      if (iequal(header[d].text, header[c].text))
        return text_error(ErrorKind::kInvalid, file, hl, header[c].column,
                          "column '" + header[c].text + "' is given twice");
    auto ch = resolve_channel(header[c].text, set, expressions);
    if (!ch)
      return text_error(ErrorKind::kMissing, file, hl, header[c].column,
                        "unknown muscle or expression '" + header[c].text + "'", header[c].text);
    anim.channels.push_back(std::move(*ch));
  }
  const size_t nc = anim.channels.size();
  for (size_t r = 1; r < rows.size(); ++r) {
    const auto& [ln, cells] = rows[r];
    if (cells.size() != header.size())
      return text_error(ErrorKind::kSyntax, file, ln, cells.back().column,
                        "expected " + std::to_string(header.size()) + " values, found " +
                            std::to_string(cells.size()));
    const auto t = to_double(cells[0].text);
    if (!t || !std::isfinite(*t) || *t < 0)
      return text_error(ErrorKind::kSyntax, file, ln, cells[0].column,
                        "expected a " + std::string(by_frame ? "frame number" : "time in seconds") +
                            " >= 0, got '" + cells[0].text + "'");
    const double time = by_frame ? *t / fps : *t;
    if (!anim.times.empty() && !(time > anim.times.back()))
      return text_error(ErrorKind::kInvalid, file, ln, cells[0].column,
                        "keyframe times must increase");
    if (anim.times.size() >= 10'000'000)
      return text_error(ErrorKind::kLimitExceeded, file, ln, 1, "too many keyframes");
    anim.times.push_back(time);
    for (size_t c = 1; c <= nc; ++c) {
      const auto v = to_double(cells[c].text);
      if (!v)
        return text_error(
            ErrorKind::kSyntax, file, ln, cells[c].column,
            "expected a number for " + header[c].text + ", got '" + cells[c].text + "'");
      if (std::string p = value_problem(*v); !p.empty())
        return text_error(ErrorKind::kOutOfRange, file, ln, cells[c].column,
                          header[c].text + ": the value " + p);
      anim.values.push_back(*v);
    }
  }
  if (anim.times.empty())
    return text_error(ErrorKind::kTruncated, file, hl + 1, 1, "no keyframe rows after the header");
  return anim;
}

Result<MuscleAnimation> parse_muscle_animation_json(const std::string& text, const MuscleSet& set,
                                                    const MuscleExpressions& expressions,
                                                    double fps, const std::string& file) {
  auto doc = parse_json(text, file);
  if (!doc) return doc.error();
  if (!doc->is_object() || !doc->contains("keyframes") || !(*doc)["keyframes"].is_array())
    return error_at(ErrorKind::kInvalid, text, file, 0,
                    "expected {\"keyframes\": [{\"time\": t, \"name\": value, ...}]}");
  for (auto it = doc->begin(); it != doc->end(); ++it)
    if (it.key() != "keyframes" && it.key() != "fps")
      return error_at(ErrorKind::kInvalid, text, file, find_quoted(text, it.key(), 0),
                      "unknown member '" + it.key() + "' (expected fps, keyframes)");
  if (doc->contains("fps")) {
    const json& f = (*doc)["fps"];
    if (!f.is_number() || !(f.get<double>() > 0) || !std::isfinite(f.get<double>()))
      return error_at(ErrorKind::kOutOfRange, text, file, find_quoted(text, "fps", 0),
                      "fps must be a positive number");
    fps = f.get<double>();
  }
  size_t cursor = find_quoted(text, "keyframes", 0);
  MuscleAnimation anim;
  anim.muscle_count = set.size();
  const json& keys = (*doc)["keyframes"];
  if (keys.empty()) return error_at(ErrorKind::kInvalid, text, file, cursor, "no keyframes");
  struct Raw {
    double time;
    std::vector<std::pair<size_t, double>> values;
  };
  std::vector<Raw> raw;
  for (const json& k : keys) {
    const size_t at =
        text.find('{', cursor + 1) == std::string::npos ? cursor : text.find('{', cursor + 1);
    cursor = at;
    if (!k.is_object())
      return error_at(ErrorKind::kInvalid, text, file, at,
                      "each keyframe is an object {\"time\": t, ...}");
    const bool has_t = k.contains("time"), has_f = k.contains("frame");
    if (has_t == has_f)
      return error_at(ErrorKind::kInvalid, text, file, at,
                      "each keyframe needs exactly one of \"time\" and \"frame\"");
    const json& tv = has_t ? k["time"] : k["frame"];
    if (!tv.is_number() || !std::isfinite(tv.get<double>()) || tv.get<double>() < 0)
      return error_at(ErrorKind::kInvalid, text, file,
                      find_quoted(text, has_t ? "time" : "frame", at),
                      "the keyframe's time or frame must be a number >= 0");
    if (has_f && !(fps > 0 && std::isfinite(fps)))
      return error_at(ErrorKind::kUsage, text, file, at,
                      "\"frame\" keyframes need a positive frame rate");
    Raw r{has_t ? tv.get<double>() : tv.get<double>() / fps, {}};
    if (!raw.empty() && !(r.time > raw.back().time))
      return error_at(ErrorKind::kInvalid, text, file, at, "keyframe times must increase");
    for (auto it = k.begin(); it != k.end(); ++it) {
      if (it.key() == "time" || it.key() == "frame") continue;
      const size_t kat = find_quoted(text, it.key(), at);
      size_t c = 0;
      for (; c < anim.channels.size(); ++c)
        if (iequal(anim.channels[c].name, it.key())) break;
      if (c == anim.channels.size()) {
        auto ch = resolve_channel(it.key(), set, expressions);
        if (!ch)
          return error_at(ErrorKind::kMissing, text, file, kat,
                          "unknown muscle or expression '" + it.key() + "'", it.key());
        if (anim.channels.size() >= kMaxMuscles)
          return error_at(ErrorKind::kLimitExceeded, text, file, kat, "too many channels");
        anim.channels.push_back(std::move(*ch));
      }
      if (!it.value().is_number())
        return error_at(ErrorKind::kInvalid, text, file, kat,
                        it.key() + ": the value must be a number", it.key());
      const double v = it.value().get<double>();
      if (std::string p = value_problem(v); !p.empty())
        return error_at(ErrorKind::kOutOfRange, text, file, kat, it.key() + ": the value " + p,
                        it.key());
      r.values.emplace_back(c, v);
    }
    raw.push_back(std::move(r));
  }
  // Dense table; a channel missing from a keyframe is interpolated between its neighbours.
  const size_t nc = anim.channels.size();
  const size_t nk = raw.size();
  std::vector<double> val(nk * nc, 0.0);
  std::vector<uint8_t> has(nk * nc, 0);
  for (size_t k = 0; k < nk; ++k)
    for (const auto& [c, v] : raw[k].values) {
      val[k * nc + c] = v;
      has[k * nc + c] = 1;
    }
  for (size_t c = 0; c < nc; ++c) {
    for (size_t k = 0; k < nk; ++k) {
      if (has[k * nc + c]) continue;
      size_t p = k, n = k;
      bool hp = false, hn = false;
      for (size_t j = k; j-- > 0;)
        if (has[j * nc + c]) {
          p = j;
          hp = true;
          break;
        }
      for (size_t j = k + 1; j < nk; ++j)
        if (has[j * nc + c]) {
          n = j;
          hn = true;
          break;
        }
      if (hp && hn) {
        const double u = (raw[k].time - raw[p].time) / (raw[n].time - raw[p].time);
        val[k * nc + c] = (1 - u) * val[p * nc + c] + u * val[n * nc + c];
      } else if (hp) {
        val[k * nc + c] = val[p * nc + c];
      } else if (hn) {
        val[k * nc + c] = val[n * nc + c];
      }
    }
  }
  for (const Raw& r : raw) anim.times.push_back(r.time);
  anim.values = std::move(val);
  return anim;
}

Result<MuscleAnimation> load_muscle_animation(const std::string& path, const MuscleSet& set,
                                              const MuscleExpressions& expressions, double fps,
                                              uint64_t max_bytes) {
  auto text = read_file(path, max_bytes);
  if (!text) return text.error();
  const bool json_ext = path.size() >= 5 && iequal(path.substr(path.size() - 5), ".json");
  if (json_ext || looks_like_json(*text))
    return parse_muscle_animation_json(*text, set, expressions, fps, path);
  return parse_muscle_animation_csv(*text, set, expressions, fps, path);
}

Status add_named_activation(const std::string& spec, const MuscleSet& set,
                            const MuscleExpressions& expressions, std::span<double> contractions) {
  const size_t colon = spec.rfind(':');
  const std::string name = colon == std::string::npos ? spec : spec.substr(0, colon);
  double w = 1;
  if (colon != std::string::npos) {
    const auto v = to_double(spec.substr(colon + 1));
    if (!v)
      return make_error(ErrorKind::kUsage,
                        "'" + spec + "': expected NAME:WEIGHT with a number as the weight");
    w = *v;
  }
  if (std::string p = value_problem(w); !p.empty())
    return make_error(ErrorKind::kUsage, "'" + spec + "': the weight " + p);
  auto ch = resolve_channel(name, set, expressions);
  if (!ch) {
    std::string names;
    for (const MuscleExpression& e : expressions.expressions)
      names += (names.empty() ? "" : ", ") + e.name;
    return make_error(ErrorKind::kUsage,
                      "'" + name + "' is neither a muscle nor an expression (expressions: " +
                          names + "; `m4face muscles` lists the muscles)");
  }
  for (const auto& [m, a] : ch->muscles)
    if (m < contractions.size()) contractions[m] += w * a;
  return {};
}

}  // namespace m4face::drive
