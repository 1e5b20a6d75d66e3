// ARKit captures: the CSV and JSON readers, the CSV writer and the FAP conversions.
#include "m4face/interop/arkit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "m4face/base/json_error.h"
#include "m4face/base/read_file.h"

namespace m4face::interop {
namespace {

constexpr std::array<std::string_view, kNumArkitShapes> kShapes = {
    "EyeBlinkLeft",
    "EyeLookDownLeft",
    "EyeLookInLeft",
    "EyeLookOutLeft",
    "EyeLookUpLeft",
    "EyeSquintLeft",
    "EyeWideLeft",
    "EyeBlinkRight",
    "EyeLookDownRight",
    "EyeLookInRight",
    "EyeLookOutRight",
    "EyeLookUpRight",
    "EyeSquintRight",
    "EyeWideRight",
    "JawForward",
    "JawRight",
    "JawLeft",
    "JawOpen",
    "MouthClose",
    "MouthFunnel",
    "MouthPucker",
    "MouthRight",
    "MouthLeft",
    "MouthSmileLeft",
    "MouthSmileRight",
    "MouthFrownLeft",
    "MouthFrownRight",
    "MouthDimpleLeft",
    "MouthDimpleRight",
    "MouthStretchLeft",
    "MouthStretchRight",
    "MouthRollLower",
    "MouthRollUpper",
    "MouthShrugLower",
    "MouthShrugUpper",
    "MouthPressLeft",
    "MouthPressRight",
    "MouthLowerDownLeft",
    "MouthLowerDownRight",
    "MouthUpperUpLeft",
    "MouthUpperUpRight",
    "BrowDownLeft",
    "BrowDownRight",
    "BrowInnerUp",
    "BrowOuterUpLeft",
    "BrowOuterUpRight",
    "CheekPuff",
    "CheekSquintLeft",
    "CheekSquintRight",
    "NoseSneerLeft",
    "NoseSneerRight",
    "TongueOut",
};
constexpr std::array<std::string_view, kNumArkitRotations> kRotations = {
    "HeadYaw",     "HeadPitch",   "HeadRoll",      "LeftEyeYaw",   "LeftEyePitch",
    "LeftEyeRoll", "RightEyeYaw", "RightEyePitch", "RightEyeRoll",
};

bool iequal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const auto l = [](char c) {
      return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
    };
    if (l(a[i]) != l(b[i])) return false;
  }
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() &&
         (s.front() == ' ' || s.front() == '\t' || s.front() == '\r' || s.front() == '"'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '"'))
    s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(out);
}

Error at(ErrorKind kind, const std::string& file, int64_t line, int64_t col, std::string msg) {
  Location w;
  w.file = file;
  w.line = line;
  w.column = col;
  return make_error(kind, std::move(msg), w);
}

Error item_error(ErrorKind kind, const std::string& file, std::string item, std::string msg) {
  Location w;
  w.file = file;
  w.item = std::move(item);
  return make_error(kind, std::move(msg), w);
}

// "HH:MM:SS:FF[.sss]" -> (whole seconds, frame within the second incl. fraction), or a
// plain number of seconds (frame -1).
struct Timecode {
  double seconds = 0;
  double frame = -1;
};

std::optional<Timecode> parse_timecode(std::string_view s) {
  Timecode tc;
  if (s.find(':') == std::string_view::npos) {
    double v;
    if (!parse_double(s, v) || v < 0) return std::nullopt;
    tc.seconds = v;
    return tc;
  }
  std::array<double, 4> part{};
  int n = 0;
  size_t start = 0;
  for (size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || s[i] == ':') {
      if (n == 4) return std::nullopt;
      double v;
      std::string_view f = s.substr(start, i - start);
      if (!parse_double(f, v) || v < 0) return std::nullopt;
      // Only the last field may have a fraction.
      if (i != s.size() && f.find('.') != std::string_view::npos) return std::nullopt;
      part[static_cast<size_t>(n++)] = v;
      start = i + 1;
    }
  }
  if (n == 3) {  // HH:MM:SS.sss
    tc.seconds = part[0] * 3600 + part[1] * 60 + part[2];
    return tc;
  }
  if (n != 4 || part[1] >= 60 || part[2] >= 60) return std::nullopt;
  tc.seconds = part[0] * 3600 + part[1] * 60 + part[2];
  tc.frame = part[3];
  return tc;
}

// The capture rate: the smallest common rate above every frame field, when some second
// was seen whole; else 60 (Live Link Face's default) with a warning.
double infer_fps(const std::vector<Timecode>& tcs, const CaptureReadSettings& s) {
  double max_frame = 0;
  bool frames = false, second_boundary = false;
  for (size_t i = 0; i < tcs.size(); ++i) {
    if (tcs[i].frame >= 0) {
      frames = true;
      max_frame = std::max(max_frame, std::floor(tcs[i].frame));
    }
    if (i > 0 && tcs[i].seconds != tcs[i - 1].seconds) second_boundary = true;
  }
  if (frames) {
    for (double r : {24.0, 25.0, 30.0, 48.0, 50.0, 60.0, 100.0, 120.0, 240.0})
      if (max_frame < r && (second_boundary || r == 60.0 || max_frame >= 60)) {
        if (!second_boundary && s.warn)
          s.warn(
              "the capture is shorter than a second: its rate cannot be read from the "
              "timecodes; assuming " +
              std::to_string(static_cast<int>(r)) + " fps (give --fps)");
        return r;
      }
    return max_frame + 1;
  }
  // Plain seconds: the median interval.
  std::vector<double> d;
  for (size_t i = 1; i < tcs.size(); ++i)
    if (tcs[i].seconds > tcs[i - 1].seconds) d.push_back(tcs[i].seconds - tcs[i - 1].seconds);
  if (d.empty()) return 60;
  std::nth_element(d.begin(), d.begin() + static_cast<ptrdiff_t>(d.size() / 2), d.end());
  const double fps = 1 / d[d.size() / 2];
  const double r = std::round(fps);
  return std::fabs(fps - r) < 1e-3 * fps ? r : fps;
}

void finish_times(ArkitCapture& c) {
  if (c.frames.empty()) return;
  const double t0 = c.frames.front().time_s;
  for (ArkitFrame& f : c.frames) f.time_s -= t0;
}

void clamp_weights(ArkitFrame& f, bool& warned, const CaptureReadSettings& s) {
  for (float& w : f.weights) {
    if (w < 0 || w > 1) {
      if (!warned && s.warn) s.warn("blendshape weights outside 0..1 are clamped");
      warned = true;
      w = std::clamp(w, 0.0f, 1.0f);
    }
  }
}

// Typical size of one FAP unit in millimetres (see arkit_mapping.cpp).
double unit_mm(int fap) {
  switch (fapu::fap(fap).unit) {
    case fapu::Unit::kIRISD:
      return 11.0 / 1024;
    case fapu::Unit::kES:
      return 62.0 / 1024;
    case fapu::Unit::kENS:
      return 30.0 / 1024;
    case fapu::Unit::kMNS:
      return 18.0 / 1024;
    case fapu::Unit::kMW:
      return 50.0 / 1024;
    case fapu::Unit::kAU:
      return 12e-5;  // an arc on the eyeball's radius
    case fapu::Unit::kNone:
      return 0;
  }
  return 0;
}

std::optional<int> fap_key(std::string_view key) {
  if (auto n = fapu::fap_by_name(key)) {
    if (*n >= 3) return *n;
    return std::nullopt;  // visemes and expressions are not low-level FAPs
  }
  int v = 0;
  auto [p, ec] = std::from_chars(key.data(), key.data() + key.size(), v);
  if (ec == std::errc() && p == key.data() + key.size() && v >= 3 && v <= fapu::kNumFaps) return v;
  return std::nullopt;
}

}  // namespace

const std::array<std::string_view, kNumArkitShapes>& arkit_shape_names() {
  return kShapes;
}
const std::array<std::string_view, kNumArkitRotations>& arkit_rotation_names() {
  return kRotations;
}

std::optional<int> arkit_channel(std::string_view name) {
  for (size_t i = 0; i < kShapes.size(); ++i)
    if (iequal(name, kShapes[i])) return static_cast<int>(i);
  for (size_t i = 0; i < kRotations.size(); ++i)
    if (iequal(name, kRotations[i])) return kNumArkitShapes + static_cast<int>(i);
  return std::nullopt;
}

CaptureFormat sniff_capture(std::string_view head) {
  if (head.substr(0, 3) == "\xEF\xBB\xBF") head.remove_prefix(3);
  size_t i = 0;
  while (i < head.size() &&
         (head[i] == ' ' || head[i] == '\t' || head[i] == '\r' || head[i] == '\n'))
    ++i;
  if (i < head.size() && (head[i] == '{' || head[i] == '[')) return CaptureFormat::kJson;
  std::string_view line = head.substr(0, head.find('\n'));
  if (line.find(',') == std::string_view::npos) return CaptureFormat::kNone;
  size_t start = 0;
  for (size_t k = 0; k <= line.size(); ++k) {
    if (k == line.size() || line[k] == ',') {
      std::string_view f = trim(line.substr(start, k - start));
      if (iequal(f, "Timecode") || iequal(f, "BlendShapeCount") || arkit_channel(f))
        return CaptureFormat::kCsv;
      start = k + 1;
    }
  }
  return CaptureFormat::kNone;
}

Result<ArkitCapture> parse_arkit_csv(std::string_view text, const std::string& name,
                                     const CaptureReadSettings& settings) {
  if (static_cast<int64_t>(text.size()) > settings.max_bytes)
    return at(ErrorKind::kLimitExceeded, name, -1, -1, "the capture is larger than the limit");
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  ArkitCapture cap;
  std::vector<int> column;  // per header field: channel, -1 Timecode, -2 ignored
  std::vector<Timecode> tcs;
  int64_t line_no = 0;
  bool header = false, warned_clamp = false, warned_short = false;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (trim(line).empty()) continue;
    // Split into fields with their 1-based columns.
    std::vector<std::pair<std::string_view, int64_t>> fields;
    size_t start = 0;
    for (size_t k = 0; k <= line.size(); ++k) {
      if (k == line.size() || line[k] == ',') {
        fields.emplace_back(line.substr(start, k - start), static_cast<int64_t>(start) + 1);
        start = k + 1;
      }
    }
    if (!header) {
      header = true;
      bool timecode = false;
      for (auto& [f, col] : fields) {
        std::string_view n = trim(f);
        if (iequal(n, "Timecode")) {
          if (timecode)
            return at(ErrorKind::kBadHeader, name, line_no, col, "a second Timecode column");
          timecode = true;
          column.push_back(-1);
        } else if (iequal(n, "BlendShapeCount")) {
          column.push_back(-2);
        } else if (auto ch = arkit_channel(n)) {
          if (std::find(column.begin(), column.end(), *ch) != column.end())
            return at(ErrorKind::kBadHeader, name, line_no, col,
                      "column " + std::string(n) + " appears twice");
          column.push_back(*ch);
          if (*ch >= kNumArkitShapes + 3)
            cap.has_eye_rotations = true;
          else if (*ch >= kNumArkitShapes)
            cap.has_head_rotations = true;
        } else {
          if (settings.warn)
            settings.warn(name + ":" + std::to_string(line_no) + ":" + std::to_string(col) +
                          ": unknown column \"" + std::string(n) + "\" is ignored");
          column.push_back(-2);
        }
      }
      if (!timecode)
        return at(ErrorKind::kBadHeader, name, line_no, 1,
                  "expected a header line with a Timecode column (Live Link Face CSV)");
      continue;
    }
    if (fields.size() > column.size())
      return at(ErrorKind::kSyntax, name, line_no, fields[column.size()].second,
                "the row has " + std::to_string(fields.size()) + " fields, the header " +
                    std::to_string(column.size()));
    if (fields.size() < column.size() && !warned_short) {
      warned_short = true;
      if (settings.warn)
        settings.warn(name + ":" + std::to_string(line_no) +
                      ": rows with fewer fields than the header: the missing ones are 0");
    }
    if (static_cast<int64_t>(cap.frames.size()) >= settings.max_frames)
      return at(ErrorKind::kLimitExceeded, name, line_no, 1, "more frames than the limit");
    ArkitFrame fr;
    bool have_tc = false;
    for (size_t k = 0; k < fields.size(); ++k) {
      const std::string_view f = trim(fields[k].first);
      const int ch = column[k];
      if (ch == -2) continue;
      if (ch == -1) {
        auto tc = parse_timecode(f);
        if (!tc)
          return at(ErrorKind::kSyntax, name, line_no, fields[k].second,
                    "bad timecode \"" + std::string(f) +
                        "\": expected HH:MM:SS:FF[.sss] or a number of seconds");
        tcs.push_back(*tc);
        have_tc = true;
        continue;
      }
      double v;
      if (f.empty()) {
        v = 0;
      } else if (!parse_double(f, v)) {
        return at(ErrorKind::kSyntax, name, line_no, fields[k].second,
                  "expected a number for " +
                      std::string(ch < kNumArkitShapes
                                      ? kShapes[static_cast<size_t>(ch)]
                                      : kRotations[static_cast<size_t>(ch - kNumArkitShapes)]) +
                      ", found \"" + std::string(f) + "\"");
      }
      if (ch < kNumArkitShapes)
        fr.weights[static_cast<size_t>(ch)] = static_cast<float>(v);
      else
        fr.rotations[static_cast<size_t>(ch - kNumArkitShapes)] = static_cast<float>(v);
    }
    if (!have_tc)
      return at(ErrorKind::kSyntax, name, line_no, static_cast<int64_t>(line.size()) + 1,
                "the row has no timecode");
    clamp_weights(fr, warned_clamp, settings);
    cap.frames.push_back(fr);
  }
  if (!header) return at(ErrorKind::kTruncated, name, -1, -1, "the file is empty");
  if (cap.frames.empty()) return at(ErrorKind::kTruncated, name, -1, -1, "the capture has no rows");
  cap.fps = settings.fps > 0 ? settings.fps : infer_fps(tcs, settings);
  double last = -1;
  // Rows: the header is line 1 plus any blank lines; report times by row index.
  for (size_t i = 0; i < cap.frames.size(); ++i) {
    const Timecode& tc = tcs[i];
    const double t = tc.seconds + (tc.frame >= 0 ? tc.frame / cap.fps : 0);
    if (tc.frame >= cap.fps)
      return at(ErrorKind::kOutOfRange, name, -1, -1,
                "row " + std::to_string(i + 1) + ": timecode frame " + std::to_string(tc.frame) +
                    " is not below the capture rate " + std::to_string(cap.fps));
    if (t < last)
      return at(ErrorKind::kInvalid, name, -1, -1,
                "row " + std::to_string(i + 1) + ": the timecode goes backwards");
    last = t;
    cap.frames[i].time_s = t;
  }
  finish_times(cap);
  return cap;
}

Result<ArkitCapture> parse_arkit_json(std::string_view text, const std::string& name,
                                      const CaptureReadSettings& settings) {
  using nlohmann::json;
  if (static_cast<int64_t>(text.size()) > settings.max_bytes)
    return at(ErrorKind::kLimitExceeded, name, -1, -1, "the capture is larger than the limit");
  // No exceptions: a number out of range (1e400) is a syntax error with its place too.
  json doc = json::parse(text.begin(), text.end(), nullptr, false);
  if (doc.is_discarded()) return json_syntax_error<json>(text, name);
  ArkitCapture cap;
  const json* frames = &doc;
  double fps = settings.fps;
  if (doc.is_object()) {
    for (auto it = doc.begin(); it != doc.end(); ++it) {
      if (it.key() == "fps") {
        if (!it->is_number() || !(it->get<double>() > 0) || !std::isfinite(it->get<double>()))
          return item_error(ErrorKind::kSyntax, name, "fps", "expected a positive number");
        if (fps <= 0) fps = it->get<double>();
      } else if (it.key() != "frames" && settings.warn) {
        settings.warn(name + ": unknown key \"" + it.key() + "\" is ignored");
      }
    }
    if (!doc.contains("frames"))
      return item_error(ErrorKind::kMissing, name, "frames", "expected an array of frames");
    frames = &doc["frames"];
  }
  if (!frames->is_array())
    return item_error(ErrorKind::kSyntax, name, "frames", "expected an array of frames");
  if (static_cast<int64_t>(frames->size()) > settings.max_frames)
    return item_error(ErrorKind::kLimitExceeded, name, "frames", "more frames than the limit");
  if (frames->empty()) return item_error(ErrorKind::kTruncated, name, "frames", "no frames");
  if (fps <= 0) fps = 60;
  cap.fps = fps;
  bool warned_clamp = false;
  std::vector<std::string> warned_names;
  double last = -1;
  for (size_t i = 0; i < frames->size(); ++i) {
    const json& f = (*frames)[i];
    const std::string where = "frames[" + std::to_string(i) + "]";
    if (!f.is_object()) return item_error(ErrorKind::kSyntax, name, where, "expected an object");
    ArkitFrame fr;
    fr.time_s = static_cast<double>(i) / fps;
    for (auto it = f.begin(); it != f.end(); ++it) {
      if (it.key() == "time") {
        if (!it->is_number() || !std::isfinite(it->get<double>()) || it->get<double>() < 0)
          return item_error(ErrorKind::kSyntax, name, where + ".time",
                            "expected a non-negative number of seconds");
        fr.time_s = it->get<double>();
      } else if (it.key() == "weights") {
        if (!it->is_object())
          return item_error(ErrorKind::kSyntax, name, where + ".weights",
                            "expected an object of name: weight");
        for (auto w = it->begin(); w != it->end(); ++w) {
          auto ch = arkit_channel(w.key());
          if (!ch) {
            if (settings.warn && std::find(warned_names.begin(), warned_names.end(), w.key()) ==
                                     warned_names.end()) {
              warned_names.push_back(w.key());
              settings.warn(name + ": " + where + ".weights: unknown blendshape \"" + w.key() +
                            "\" is ignored");
            }
            continue;
          }
          if (!w->is_number() || !std::isfinite(w->get<double>()))
            return item_error(ErrorKind::kSyntax, name, where + ".weights." + w.key(),
                              "expected a number");
          const auto v = static_cast<float>(w->get<double>());
          if (*ch < kNumArkitShapes) {
            fr.weights[static_cast<size_t>(*ch)] = v;
          } else {
            fr.rotations[static_cast<size_t>(*ch - kNumArkitShapes)] = v;
            if (*ch >= kNumArkitShapes + 3)
              cap.has_eye_rotations = true;
            else
              cap.has_head_rotations = true;
          }
        }
      } else if (settings.warn && std::find(warned_names.begin(), warned_names.end(),
                                            "." + it.key()) == warned_names.end()) {
        warned_names.push_back("." + it.key());
        settings.warn(name + ": " + where + ": unknown key \"" + it.key() + "\" is ignored");
      }
    }
    if (fr.time_s < last)
      return item_error(ErrorKind::kInvalid, name, where + ".time", "the time goes backwards");
    last = fr.time_s;
    clamp_weights(fr, warned_clamp, settings);
    cap.frames.push_back(fr);
  }
  finish_times(cap);
  return cap;
}

// ---- The mapping ---------------------------------------------------------------------

std::array<bool, fapu::kNumFaps> ArkitMapping::used_faps() const {
  std::array<bool, fapu::kNumFaps> used{};
  for (const auto& s : shapes_)
    for (size_t i = 0; i < s.size(); ++i)
      if (s[i] != 0) used[i] = true;
  for (const RotationMap& r : rotations_)
    if (r.fap > 0) used[static_cast<size_t>(r.fap - 1)] = true;
  return used;
}

void ArkitMapping::prepare() {
  for (int fap = 1; fap <= fapu::kNumFaps; ++fap) {
    const double u = unit_mm(fap);
    fap_weight_[static_cast<size_t>(fap - 1)] = u * u;
  }
  gram_.assign(kNumArkitShapes * kNumArkitShapes, 0.0);
  for (size_t j = 0; j < kNumArkitShapes; ++j)
    for (size_t k = 0; k < kNumArkitShapes; ++k) {
      double g = 0;
      for (size_t i = 0; i < fapu::kNumFaps; ++i)
        g += fap_weight_[i] * shapes_[j][i] * shapes_[k][i];
      gram_[j * kNumArkitShapes + k] = g;
    }
}

void ArkitMapping::to_fap(const ArkitFrame& in, bool eye_columns, codec::FapFrame& out) const {
  std::array<double, fapu::kNumFaps> v{};
  bool columns = false;
  if (eye_columns)
    for (int r = 3; r < kNumArkitRotations; ++r)
      if (rotations_[static_cast<size_t>(r)].fap > 0 && in.rotations[static_cast<size_t>(r)] != 0)
        columns = true;
  for (size_t s = 0; s < kNumArkitShapes; ++s) {
    const double w = in.weights[s];
    if (w == 0) continue;
    for (size_t i = 0; i < fapu::kNumFaps; ++i) {
      if (columns && i >= 22 && i <= 25) continue;  // FAPs 23-26 come from the columns
      v[i] += w * shapes_[s][i];
    }
  }
  for (size_t r = 0; r < kNumArkitRotations; ++r) {
    const RotationMap& m = rotations_[r];
    if (m.fap <= 0) continue;
    if (r >= 3 && !columns) continue;
    v[static_cast<size_t>(m.fap - 1)] += m.scale * in.rotations[r];
  }
  const auto used = used_faps();
  const int64_t number = out.frame_number;
  const double time = out.time_s;
  out = codec::FapFrame{};
  out.frame_number = number;
  out.time_s = time;
  for (size_t i = 2; i < fapu::kNumFaps; ++i) {
    if (!used[i]) continue;
    const double x = std::clamp(std::round(v[i]), -2.0e9, 2.0e9);
    out.set(static_cast<int>(i) + 1, static_cast<int32_t>(x));
  }
}

void ArkitMapping::to_arkit(const codec::FapFrame& in, ArkitFrame& out) const {
  std::array<double, kNumArkitShapes> b{}, w{};
  for (size_t j = 0; j < kNumArkitShapes; ++j) {
    double s = 0;
    for (size_t i = 2; i < fapu::kNumFaps; ++i) {
      if (shapes_[j][i] == 0 || in.mask[i] != codec::FapMask::kPresent) continue;
      s += fap_weight_[i] * shapes_[j][i] * in.value[i];
    }
    b[j] = s;
  }
  // Box-constrained least squares (0 <= w <= 1) on the normal equations by an active set
  // (Lawson-Hanson, with upper bounds): free the variable that most violates its bound's
  // optimality condition, solve for the free ones, step back to the box when the solution
  // leaves it, until no bound is violated. Finite; at most a few dozen solves of <= 52.
  using Vec = Eigen::Matrix<double, kNumArkitShapes, 1>;
  const Eigen::Map<const Eigen::Matrix<double, kNumArkitShapes, kNumArkitShapes, Eigen::RowMajor>>
      g(gram_.data());
  const Eigen::Map<const Vec> bv(b.data());
  Vec x = Vec::Zero();
  std::array<bool, kNumArkitShapes> free{};
  const double tol = 1e-10 * (g.diagonal().maxCoeff() + 1e-300);
  for (int outer = 0; outer < 4 * kNumArkitShapes; ++outer) {
    const Vec grad = g * x - bv;
    int pick = -1;
    double worst = tol;
    for (int j = 0; j < kNumArkitShapes; ++j) {
      if (free[static_cast<size_t>(j)] || g(j, j) <= 0) continue;
      const double v = x[j] <= 0 ? -grad[j] : grad[j];  // at 0 wants to grow, at 1 to shrink
      if (v > worst) {
        worst = v;
        pick = j;
      }
    }
    if (pick < 0) break;
    free[static_cast<size_t>(pick)] = true;
    for (int inner = 0; inner < kNumArkitShapes + 1; ++inner) {
      std::vector<int> f;
      for (int j = 0; j < kNumArkitShapes; ++j)
        if (free[static_cast<size_t>(j)]) f.push_back(j);
      const auto nf = static_cast<Eigen::Index>(f.size());
      Eigen::MatrixXd gf(nf, nf);
      Eigen::VectorXd rhs(nf);
      for (Eigen::Index r = 0; r < nf; ++r) {
        double v = bv[f[static_cast<size_t>(r)]];
        for (int j = 0; j < kNumArkitShapes; ++j)
          if (!free[static_cast<size_t>(j)]) v -= g(f[static_cast<size_t>(r)], j) * x[j];
        rhs[r] = v;
        for (Eigen::Index c = 0; c < nf; ++c)
          gf(r, c) = g(f[static_cast<size_t>(r)], f[static_cast<size_t>(c)]);
        gf(r, r) +=
            1e-12 * g(f[static_cast<size_t>(r)], f[static_cast<size_t>(r)]);  // dependent shapes
      }
      const Eigen::VectorXd z = gf.ldlt().solve(rhs);
      double alpha = 1;
      for (Eigen::Index r = 0; r < nf; ++r) {
        const double xo = x[f[static_cast<size_t>(r)]];
        if (z[r] < 0 && xo - z[r] > 0) alpha = std::min(alpha, xo / (xo - z[r]));
        if (z[r] > 1 && z[r] - xo > 0) alpha = std::min(alpha, (1 - xo) / (z[r] - xo));
      }
      for (Eigen::Index r = 0; r < nf; ++r) {
        double& xv = x[f[static_cast<size_t>(r)]];
        xv += alpha * (z[r] - xv);
      }
      if (alpha >= 1) break;
      // Variables that reached a bound leave the free set.
      for (Eigen::Index r = 0; r < nf; ++r) {
        double& xv = x[f[static_cast<size_t>(r)]];
        if (xv <= 1e-12) {
          xv = 0;
          free[static_cast<size_t>(f[static_cast<size_t>(r)])] = false;
        } else if (xv >= 1 - 1e-12) {
          xv = 1;
          free[static_cast<size_t>(f[static_cast<size_t>(r)])] = false;
        }
      }
    }
  }
  for (size_t j = 0; j < kNumArkitShapes; ++j)
    w[j] = std::clamp(x[static_cast<Eigen::Index>(j)], 0.0, 1.0);
  out.time_s = in.time_s;
  for (size_t j = 0; j < kNumArkitShapes; ++j) out.weights[j] = static_cast<float>(w[j]);
  for (size_t r = 0; r < kNumArkitRotations; ++r) {
    const RotationMap& m = rotations_[r];
    out.rotations[r] = 0;
    if (m.fap <= 0 || m.scale == 0) continue;
    const size_t i = static_cast<size_t>(m.fap - 1);
    if (in.mask[i] == codec::FapMask::kPresent)
      out.rotations[r] = static_cast<float>(in.value[i] / m.scale);
  }
}

Result<ArkitMapping> ArkitMapping::parse_overrides(std::string_view text, const std::string& name,
                                                   const ArkitMapping& base) {
  using nlohmann::json;
  json doc = json::parse(text.begin(), text.end(), nullptr, false);  // no exceptions
  if (doc.is_discarded()) return json_syntax_error<json>(text, name);
  if (!doc.is_object()) return item_error(ErrorKind::kSyntax, name, "", "expected an object");
  ArkitMapping m = base;
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (it.key() == "shapes") {
      if (!it->is_object())
        return item_error(ErrorKind::kSyntax, name, "shapes", "expected an object");
      for (auto s = it->begin(); s != it->end(); ++s) {
        auto ch = arkit_channel(s.key());
        const std::string where = "shapes." + s.key();
        if (!ch || *ch >= kNumArkitShapes)
          return item_error(ErrorKind::kInvalid, name, where,
                            "not one of the 52 ARKit blendshapes");
        if (!s->is_object())
          return item_error(ErrorKind::kSyntax, name, where, "expected an object of FAP: value");
        std::array<double, fapu::kNumFaps> r{};
        for (auto f = s->begin(); f != s->end(); ++f) {
          auto fap = fap_key(f.key());
          if (!fap)
            return item_error(ErrorKind::kInvalid, name, where + "." + f.key(),
                              "expected a low-level FAP name (open_jaw) or number 3..68");
          if (!f->is_number() || !std::isfinite(f->get<double>()) ||
              std::fabs(f->get<double>()) > 1e6)
            return item_error(ErrorKind::kSyntax, name, where + "." + f.key(),
                              "expected a number of FAP units (magnitude up to 1e6)");
          r[static_cast<size_t>(*fap - 1)] = f->get<double>();
        }
        m.shapes_[static_cast<size_t>(*ch)] = r;
      }
    } else if (it.key() == "rotations") {
      if (!it->is_object())
        return item_error(ErrorKind::kSyntax, name, "rotations", "expected an object");
      for (auto s = it->begin(); s != it->end(); ++s) {
        auto ch = arkit_channel(s.key());
        const std::string where = "rotations." + s.key();
        if (!ch || *ch < kNumArkitShapes)
          return item_error(ErrorKind::kInvalid, name, where, "not a rotation column");
        if (!s->is_object())
          return item_error(ErrorKind::kSyntax, name, where, "expected an object");
        RotationMap r = m.rotations_[static_cast<size_t>(*ch - kNumArkitShapes)];
        for (auto f = s->begin(); f != s->end(); ++f) {
          if (f.key() == "fap") {
            if (!f->is_number_integer() ||
                (f->get<int64_t>() != 0 && !fap_key(std::to_string(f->get<int64_t>()))))
              return item_error(ErrorKind::kInvalid, name, where + ".fap",
                                "expected 0 (ignored) or a FAP number 3..68");
            r.fap = static_cast<int>(f->get<int64_t>());
          } else if (f.key() == "scale") {
            if (!f->is_number() || !std::isfinite(f->get<double>()) ||
                std::fabs(f->get<double>()) > 1e9)
              return item_error(ErrorKind::kSyntax, name, where + ".scale",
                                "expected a number (FAP units per unit of the column)");
            r.scale = f->get<double>();
          } else {
            return item_error(ErrorKind::kInvalid, name, where + "." + f.key(),
                              "unknown key (expected fap, scale)");
          }
        }
        m.rotations_[static_cast<size_t>(*ch - kNumArkitShapes)] = r;
      }
    } else if (it.key() != "version" && it.key() != "comment") {
      return item_error(ErrorKind::kInvalid, name, it.key(),
                        "unknown key (expected shapes, rotations)");
    }
  }
  m.prepare();
  return m;
}

Result<ArkitMapping> ArkitMapping::load_overrides(const std::string& path, const ArkitMapping& base,
                                                  uint64_t max_bytes) {
  auto text = read_whole_file(path, max_bytes, "ARKit mapping");
  if (!text.ok()) return text.error();
  return parse_overrides(text.value(), path, base);
}

std::string write_arkit_csv(const ArkitCapture& capture) {
  std::string out = "Timecode,BlendShapeCount";
  for (auto n : kShapes) (out += ',') += n;
  for (auto n : kRotations) (out += ',') += n;
  out += '\n';
  const double fps = capture.fps > 0 ? capture.fps : 60;
  char buf[64];
  for (const ArkitFrame& f : capture.frames) {
    const double t = std::max(0.0, f.time_s);
    double whole = std::floor(t + 1e-9);
    double frame = (t - whole) * fps;
    if (frame < 0) frame = 0;
    // Keep the frame field below the rate (rounding at a second's end).
    if (frame >= fps - 5e-4) {
      whole += 1;
      frame = 0;
    }
    const auto s = static_cast<int64_t>(whole);
    const double ff = std::floor(frame + 5e-4);
    const long ms = std::clamp(std::lround((frame - ff) * 1000), 0L, 999L);
    std::snprintf(buf, sizeof buf, "%02lld:%02lld:%02lld:%02d.%03ld",
                  static_cast<long long>(s / 3600), static_cast<long long>(s / 60 % 60),
                  static_cast<long long>(s % 60), static_cast<int>(ff), ms);
    out += buf;
    out += ",61";
    for (float w : f.weights) {
      std::snprintf(buf, sizeof buf, ",%.6f", static_cast<double>(w));
      out += buf;
    }
    for (float r : f.rotations) {
      std::snprintf(buf, sizeof buf, ",%.6f", static_cast<double>(r));
      out += buf;
    }
    out += '\n';
  }
  return out;
}

}  // namespace m4face::interop
