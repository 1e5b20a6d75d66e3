// Stream and bitstream checks (conformance/README.md "Stream and bitstream checks"). The
// readers of codec/ do the parsing; a ReadObserver collects every tolerated deviation and
// where each frame was read, so this file parses nothing itself.
#include "m4face/conformance/stream.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string_view>

#include "m4face/codec/fap_text.h"
#include "m4face/codec/fba.h"
#include "m4face/codec/interpolate.h"
#include "m4face/codec/stream.h"
#include "m4face/conformance/hash.h"
#include "m4face/fapu/tables.h"

namespace m4face::conformance {
namespace {

using codec::FapFrame;
using codec::FapMask;
constexpr size_t kFaps = static_cast<size_t>(fapu::kNumFaps);
constexpr size_t kMaxDeviations = 100000;  // kept; the rest are counted

std::string location_string(const Location& w) {
  std::string s = w.file;
  if (w.line >= 0) {
    s += ":" + std::to_string(w.line);
    if (w.column >= 0) s += ":" + std::to_string(w.column);
  } else if (w.bit >= 0) {
    s += (s.empty() ? "" : ": ") + std::string("byte ") + std::to_string(w.bit / 8) + " (bit " +
         std::to_string(w.bit) + ")";
  }
  return s;
}

std::string fap_item(int fap) {
  return "FAP " + std::to_string(fap) + " " + std::string(fapu::fap(fap).name);
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

struct Deviation {
  std::string kind;
  Error error;
};

struct Plane {
  codec::FbaPlaneInfo info;
  size_t frame = 0;  // index of the frame decoded from it
};

class Collector final : public codec::ReadObserver {
 public:
  void deviation(std::string_view kind, const Error& e) override {
    if (deviations.size() < kMaxDeviations)
      deviations.push_back({std::string(kind), e});
    else
      ++dropped;
  }
  void text_frame(int64_t, int64_t data_line,
                  const std::array<int64_t, fapu::kNumFaps>& column) override {
    lines.push_back(data_line);
    columns.push_back(column);
  }
  void fba_plane(const codec::FbaPlaneInfo& p) override {
    plane_bits.push_back(p.bit);
    if (p.intra) intra.push_back({p, plane_bits.size() - 1});
    if (p.start_code_bit >= 0) start_codes.push_back(p.start_code_bit);
  }

  std::vector<Deviation> deviations;
  size_t dropped = 0;
  std::vector<int64_t> lines;                                // text: per frame
  std::vector<std::array<int64_t, fapu::kNumFaps>> columns;  // text: per frame
  std::vector<int64_t> plane_bits;                           // fba: per frame
  std::vector<Plane> intra;                                  // fba: intra planes
  std::vector<int64_t> start_codes;                          // fba: plane start codes
};

// A string_view's bytes as a span, and back.
std::string_view as_text(std::span<const uint8_t> b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

class Checker {
 public:
  Checker(std::span<const uint8_t> bytes, const std::string& name,
          const StreamCheckSettings& settings, Report& report)
      : bytes_(bytes), name_(name), settings_(settings), report_(report) {}
  StreamFacts run();

 private:
  bool fba() const { return facts_.format == "fba"; }
  Location frame_location(size_t k, int fap) const;
  std::string frame_where(size_t k, int fap) const {
    return location_string(frame_location(k, fap));
  }
  Check check(const char* id, const char* group, std::string item) const {
    Check c;
    c.id = id;
    c.group = group;
    c.item = std::move(item);
    return c;
  }
  void read();
  void syntax();
  void reading_stopped();
  void ranges();
  void high_level();
  void masks();
  void numbering();
  void frame_rate();
  void stability();
  void portability();
  void hashes();

  std::span<const uint8_t> bytes_;
  const std::string& name_;
  const StreamCheckSettings& settings_;
  Report& report_;
  StreamFacts facts_;
  Collector seen_;
  codec::StreamInfo info_;
  std::vector<FapFrame> frames_;
  std::optional<Error> stop_;  // why reading stopped before the end
  std::string stop_id_;        // the check (other than decode.complete) that names the reason
  struct FillAcc {
    int64_t planes = 0;
    int64_t bit = -1;
    int from = 0;
  };
  void analyse_fills();
  std::map<int, FillAcc> lips_, absent_;  // see analyse_fills()
};

Location Checker::frame_location(size_t k, int fap) const {
  Location l;
  l.file = name_;
  if (fba()) {
    if (k < seen_.plane_bits.size()) l.bit = seen_.plane_bits[k];
  } else if (k < seen_.lines.size()) {
    l.line = seen_.lines[k];
    if (fap >= 1) l.column = seen_.columns[k][static_cast<size_t>(fap - 1)];
  }
  return l;
}

void Checker::read() {
  codec::ReadSettings rs;
  rs.observer = &seen_;
  rs.max_frames = settings_.max_frames;
  std::unique_ptr<codec::InputSource> source;
  Result<std::unique_ptr<codec::FapStream>> stream = make_error(ErrorKind::kInvalid, "");
  std::unique_ptr<codec::FbaDecoder> decoder;
  if (fba()) {
    source = codec::memory_input(bytes_);
    codec::FbaDecoderSettings ds;
    ds.file_name = name_;
    ds.max_frames = settings_.max_frames;
    ds.observer = &seen_;
    Result<std::unique_ptr<codec::FbaDecoder>> d = codec::FbaDecoder::create(*source, ds);
    if (!d) {
      stop_ = d.error();
      return;
    }
    decoder = std::move(*d);
    info_ = decoder->info();
  } else {
    stream = codec::open_fap_text_memory(as_text(bytes_), name_, rs);
    if (!stream) {
      stop_ = stream.error();
      return;
    }
    info_ = (*stream)->info();
  }
  info_.byte_size = static_cast<int64_t>(bytes_.size());
  FapFrame f;
  for (;;) {
    Result<bool> more = fba() ? decoder->decode(f) : (*stream)->next(f);
    if (!more) {
      stop_ = more.error();
      return;
    }
    if (!*more) break;
    frames_.push_back(f);
  }
  facts_.read_to_end = true;
}

// Every deviation lenient reading tolerates: one finding per kind and line (text) or per
// occurrence (binary). The header's frame count is "frame numbering"'s.
void Checker::syntax() {
  std::map<std::pair<std::string, int64_t>, std::pair<Error, int>> per_line;
  std::vector<std::pair<std::string, int64_t>> order;
  int n = 0;
  for (const Deviation& d : seen_.deviations) {
    if (d.kind == "frame-count") continue;
    ++n;
    const int64_t key = d.error.where.line >= 0 ? d.error.where.line : d.error.where.bit;
    auto [it, fresh] = per_line.try_emplace({d.kind, key}, d.error, 0);
    if (fresh) order.push_back({d.kind, key});
    ++it->second.second;
  }
  if (n == 0) {
    Check c = check("syntax.deviation", "syntax",
                    fba() ? "every syntax structure as the strict decoder reads it"
                          : "every line as the strict reader reads it");
    c.measured = 0;
    c.expected = 0;
    report_.add(c);
  }
  for (const auto& key : order) {
    const auto& [e, count] = per_line.at(key);
    Check c = check("syntax.deviation", "syntax", key.first);
    c.pass = false;
    c.location = location_string(e.where);
    c.message = e.message +
                (count > 1 ? " (" + std::to_string(count) + " times on the line)" : "") +
                "; lenient readers tolerate it, the strict syntax does not";
    report_.add(c);
  }
  if (seen_.dropped > 0) {
    Check c = check("syntax.deviation", "syntax", "more deviations");
    c.pass = false;
    c.message = std::to_string(seen_.dropped) + " more deviations not listed";
    report_.add(c);
  }
}

// Why reading stopped, in the group its reason belongs to.
void Checker::reading_stopped() {
  if (!stop_) return;
  const Error& e = *stop_;
  const std::string& m = e.message;
  auto has = [&](const char* s) { return m.find(s) != std::string::npos; };
  const char* id = nullptr;
  const char* group = nullptr;
  std::string item;
  if (e.kind == ErrorKind::kInvalid && has("does not increase")) {
    id = "frames.increasing";
    group = "frame numbering";
    item = "frame numbers increase";
  } else if (e.kind == ErrorKind::kOutOfRange &&
             (has("viseme") || has("expression") || has("init_face"))) {
    id = "high_level.range";
    group = "high-level FAPs";
    item = has("viseme") ? "FAP 1 viseme" : "FAP 2 expression";
  } else if (!fba() && (has("mask line") || has("set in the mask") || has("mask value") ||
                        has("mask entry"))) {
    id = "mask.values";
    group = "masks";
    item = "mask lines and the values they announce";
  }
  if (id) {
    Check c = check(id, group, item);
    c.pass = false;
    c.location = location_string(e.where);
    c.message = m;
    report_.add(c);
    stop_id_ = id;
  }
}

int64_t limit_of(int fap) {
  return fap_range_limit(fap);
}

// Per low-level FAP the stream uses: every value within the standard's range.
void Checker::ranges() {
  struct Acc {
    int64_t count = 0, out = 0, negative = 0;
    int64_t extreme = 0;  // largest |value|
    int64_t lowest = 0;
    std::optional<size_t> first_out, first_negative;
  };
  std::array<Acc, kFaps> acc{};
  for (size_t k = 0; k < frames_.size(); ++k) {
    const FapFrame& f = frames_[k];
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
      if (!f.has(fap)) continue;
      Acc& a = acc[static_cast<size_t>(fap - 1)];
      const int64_t v = f.get(fap);
      if (a.count == 0) a.lowest = v;
      ++a.count;
      a.extreme = std::max(a.extreme, v < 0 ? -v : v);
      a.lowest = std::min(a.lowest, v);
      if ((v < 0 ? -v : v) > limit_of(fap)) {
        if (!a.first_out) a.first_out = k;
        ++a.out;
      }
      if (v < 0 && fapu::fap(fap).unidirectional) {
        if (!a.first_negative) a.first_negative = k;
        ++a.negative;
      }
    }
  }
  bool any = false;
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
    const Acc& a = acc[static_cast<size_t>(fap - 1)];
    if (a.count == 0) continue;
    any = true;
    const fapu::FapInfo& info = fapu::fap(fap);
    const std::string unit(fapu::unit_name(info.unit));
    Check c = check("fap.range", "FAP ranges", fap_item(fap));
    c.fap = fap;
    c.expected = static_cast<double>(limit_of(fap));
    c.measured = static_cast<double>(a.extreme);
    c.unit = unit;
    c.pass = a.out == 0;
    if (!c.pass) {
      const FapFrame& f = frames_[*a.first_out];
      c.location = frame_where(*a.first_out, fap);
      c.message = std::to_string(a.out) + " of " + std::to_string(a.count) + " values outside +-" +
                  std::to_string(limit_of(fap)) + " (" + std::to_string(info.i_max) + " x QP " +
                  std::to_string(info.qp) + "); first: frame " + std::to_string(f.frame_number) +
                  " value " + std::to_string(f.get(fap));
    }
    report_.add(c);
    if (info.unidirectional) {
      Check u = check("fap.unidirectional", "FAP ranges", fap_item(fap));
      u.fap = fap;
      u.expected = 0;
      u.measured = static_cast<double>(a.lowest);
      u.unit = unit;
      u.pass = a.negative == 0;
      if (!u.pass) {
        const FapFrame& f = frames_[*a.first_negative];
        u.location = frame_where(*a.first_negative, fap);
        u.message = "unidirectional FAP: " + std::to_string(a.negative) + " of " +
                    std::to_string(a.count) + " values below 0 (range 0.." +
                    std::to_string(limit_of(fap)) + "); first: frame " +
                    std::to_string(f.frame_number) + " value " + std::to_string(f.get(fap));
      }
      report_.add(u);
    }
  }
  if (!any) {
    Check c = check("fap.range", "FAP ranges", "low-level FAPs");
    c.applicable = false;
    c.message = "the stream sends no low-level FAP (3..68)";
    report_.add(c);
  }
}

// FAP 1 and FAP 2 sub-fields.
void Checker::high_level() {
  struct Field {
    const char* name;
    int fap;
    int max;
    int32_t (*get)(const FapFrame&);
  };
  static const Field fields[] = {
      {"viseme_select1", 1, 14, [](const FapFrame& f) { return f.viseme.select1; }},
      {"viseme_select2", 1, 14, [](const FapFrame& f) { return f.viseme.select2; }},
      {"viseme_blend", 1, 63, [](const FapFrame& f) { return f.viseme.blend; }},
      {"expression_select1", 2, 6, [](const FapFrame& f) { return f.expression.select1; }},
      {"expression_intensity1", 2, 63, [](const FapFrame& f) { return f.expression.intensity1; }},
      {"expression_select2", 2, 6, [](const FapFrame& f) { return f.expression.select2; }},
      {"expression_intensity2", 2, 63, [](const FapFrame& f) { return f.expression.intensity2; }},
  };
  bool uses[3] = {false, false, false};
  for (const FapFrame& f : frames_) {
    uses[1] = uses[1] || f.has(1);
    uses[2] = uses[2] || f.has(2);
  }
  for (int fap : {1, 2}) {
    if (uses[fap] || stop_id_ == "high_level.range") continue;
    Check c = check("high_level.range", "high-level FAPs",
                    fap == 1 ? "FAP 1 viseme" : "FAP 2 expression");
    c.fap = fap;
    c.applicable = false;
    c.message = std::string("the stream sends no FAP ") + (fap == 1 ? "1" : "2");
    report_.add(c);
  }
  for (const Field& fd : fields) {
    if (!uses[fd.fap]) continue;
    int64_t lo = INT64_MAX, hi = INT64_MIN, bad = 0;
    std::optional<size_t> first;
    for (size_t k = 0; k < frames_.size(); ++k) {
      if (!frames_[k].has(fd.fap)) continue;
      const int32_t v = fd.get(frames_[k]);
      lo = std::min<int64_t>(lo, v);
      hi = std::max<int64_t>(hi, v);
      if (v < 0 || v > fd.max) {
        ++bad;
        if (!first) first = k;
      }
    }
    Check c = check("high_level.range", "high-level FAPs",
                    std::string(fd.fap == 1 ? "FAP 1 " : "FAP 2 ") + fd.name);
    c.fap = fd.fap;
    c.expected = fd.max;
    c.measured = static_cast<double>(hi);
    c.message = "values " + std::to_string(lo) + ".." + std::to_string(hi) + ", allowed 0.." +
                std::to_string(fd.max);
    c.pass = bad == 0;
    if (first) c.location = frame_where(*first, fd.fap);
    report_.add(c);
  }
}

void Checker::masks() {
  if (!fba()) {
    if (stop_id_ == "mask.values") return;
    Check c = check("mask.values", "masks", "mask lines and the values they announce");
    c.message = "every mask line has 68 entries 0/1 and its data line the values it sets";
    // Tolerated mask deviations (69 entries, values other than 0/1, single FAP 1/2 values)
    // are failures of "syntax" already; this check is about what reading rejects.
    report_.add(c);
    return;
  }
  // FBA: a group's mask type agrees with its bits (no type 1/2 group that is all present,
  // no type 1 group that sends nothing).
  struct Acc {
    int64_t count = 0;
    int64_t bit = -1;
    std::string what;
  };
  std::map<std::pair<int, int>, Acc> found;  // (group, problem)
  for (const Plane& p : seen_.intra) {
    for (int g = 1; g <= fapu::kNumGroups; ++g) {
      const int type = p.info.mask_type[static_cast<size_t>(g - 1)];
      if (type != 1 && type != 2) continue;
      const fapu::FapGroup& grp = fapu::fap_group(g);
      int present = 0;
      for (int fap = grp.first_fap; fap <= grp.last_fap; ++fap)
        present += p.info.mask[static_cast<size_t>(fap - 1)] == FapMask::kPresent;
      int problem = 0;
      std::string what;
      if (present == grp.size()) {
        problem = 1;
        what = "fap_mask_type " + std::to_string(type) +
               " with every bit set: type 3 says the same without the bits";
      } else if (present == 0 && type == 1) {
        // (Type 2 with no bit set is fine: its FAPs are filled from other groups, e.g.
        // outer lips from inner ones.)
        problem = 2;
        what = "fap_mask_type 1 with no bit set: the group transmits nothing (type 0)";
      }
      if (!problem) continue;
      Acc& a = found[{g, problem}];
      if (a.count++ == 0) {
        a.bit = p.info.bit;
        a.what = what;
      }
    }
  }
  if (found.empty()) {
    Check c = check("mask.group_type", "masks", "group mask types");
    c.message = "every fap_mask_type 1/2 group has bits set and clear";
    report_.add(c);
  }
  for (const auto& [key, a] : found) {
    Check c = check("mask.group_type", "masks",
                    "group " + std::to_string(key.first) + " (" +
                        std::string(fapu::fap_group(key.first).name) + ")");
    c.pass = false;
    c.location = location_string(Location{name_, -1, -1, a.bit, {}});
    c.message = a.what + " (" + std::to_string(a.count) + " intra planes)";
    report_.add(c);
  }
}

void Checker::numbering() {
  if (stop_id_ != "frames.increasing") {
    Check c = check("frames.increasing", "frame numbering", "frame numbers increase");
    int64_t gaps = 0;
    for (size_t k = 1; k < frames_.size(); ++k) {
      if (frames_[k].frame_number <= frames_[k - 1].frame_number) {
        c.pass = false;
        c.location = frame_where(k, 0);
        c.message = "frame " + std::to_string(frames_[k].frame_number) + " follows frame " +
                    std::to_string(frames_[k - 1].frame_number);
        break;
      }
      gaps += frames_[k].frame_number != frames_[k - 1].frame_number + 1;
    }
    if (c.pass && !frames_.empty()) {
      c.message = "frames " + std::to_string(frames_.front().frame_number) + ".." +
                  std::to_string(frames_.back().frame_number) +
                  (gaps ? ", " + std::to_string(gaps) + " gaps (skipped frames)" : "");
    }
    report_.add(c);
  }
  Check d = check("frames.declared", "frame numbering", "declared frame count");
  if (fba()) {
    d.applicable = false;
    d.message = "an FBA object declares no frame count";
  } else if (info_.declared_frames < 0) {
    d.applicable = false;
    d.message = "the file has no header line";
  } else if (!facts_.read_to_end) {
    d.applicable = false;
    d.message = "reading stopped before the end";
  } else {
    d.expected = static_cast<double>(info_.declared_frames);
    d.measured = static_cast<double>(frames_.size());
    d.pass = info_.declared_frames == static_cast<int64_t>(frames_.size());
    for (const Deviation& dv : seen_.deviations)
      if (dv.kind == "frame-count") d.location = location_string(dv.error.where);
    if (!d.pass)
      d.message = "the header declares " + std::to_string(info_.declared_frames) +
                  " frames, the file has " + std::to_string(frames_.size());
  }
  report_.add(d);
}

void Checker::frame_rate() {
  auto sane = [&](double fps, const std::string& where, const std::string& what) {
    Check c = check("frame_rate.sane", "frame rate", what);
    c.expected = settings_.max_fps;
    c.measured = fps;
    c.unit = "fps";
    c.location = where;
    c.pass = fps >= settings_.min_fps && fps <= settings_.max_fps;
    c.message = "allowed " + fmt(settings_.min_fps) + ".." + fmt(settings_.max_fps) + " fps";
    report_.add(c);
  };
  if (!fba()) {
    if (info_.declared_frames >= 0) {
      sane(info_.fps, name_, "header frame rate");
    } else {
      Check c = check("frame_rate.sane", "frame rate", "header frame rate");
      c.applicable = false;
      c.message = "no header line: readers assume 25 fps";
      report_.add(c);
    }
    return;
  }
  if (seen_.intra.empty()) return;
  const Plane& first = seen_.intra.front();
  if (!first.info.has_frame_rate) {
    Check c = check("frame_rate.sane", "frame rate", "frame rate of the first intra plane");
    c.pass = false;
    c.location = location_string(Location{name_, -1, -1, first.info.bit, {}});
    c.message = "the first intra plane codes no frame rate: decoders assume 30 fps";
    report_.add(c);
    return;
  }
  std::vector<double> rates;
  for (const Plane& p : seen_.intra) {
    if (!p.info.has_frame_rate || p.info.fps <= 0) continue;  // 0: a syntax deviation
    if (std::find(rates.begin(), rates.end(), p.info.fps) != rates.end()) continue;
    rates.push_back(p.info.fps);
    sane(p.info.fps, location_string(Location{name_, -1, -1, p.info.bit, {}}),
         rates.size() == 1
             ? "frame rate"
             : "frame rate from frame " + std::to_string(frames_[p.frame].frame_number));
  }
}

bool same_frame(const FapFrame& a, const FapFrame& b, std::string& diff) {
  if (a.frame_number != b.frame_number) {
    diff = "frame number " + std::to_string(b.frame_number) + " instead of " +
           std::to_string(a.frame_number);
    return false;
  }
  for (int fap = 1; fap <= fapu::kNumFaps; ++fap) {
    const size_t i = static_cast<size_t>(fap - 1);
    if (a.mask[i] != b.mask[i]) {
      diff = "FAP " + std::to_string(fap) + " mask " + std::to_string(int(b.mask[i])) +
             " instead of " + std::to_string(int(a.mask[i]));
      return false;
    }
    if (fap >= 3 && a.has(fap) && a.get(fap) != b.get(fap)) {
      diff = "FAP " + std::to_string(fap) + " value " + std::to_string(b.get(fap)) +
             " instead of " + std::to_string(a.get(fap));
      return false;
    }
  }
  if (a.has(1) && !(a.viseme == b.viseme)) {
    diff = "FAP 1 (viseme) fields differ";
    return false;
  }
  if (a.has(2) && !(a.expression == b.expression)) {
    diff = "FAP 2 (expression) fields differ";
    return false;
  }
  return true;
}

// Re-encoding the decoded frames at the stream's settings and decoding again gives the
// same frames.
void Checker::stability() {
  Check c = check("stability.reencode", "stability",
                  "decode, re-encode at the same settings, decode again");
  if (!facts_.read_to_end || seen_.intra.empty()) {
    c.applicable = false;
    c.message = "the stream does not decode to the end";
    report_.add(c);
    return;
  }
  codec::FbaEncoderSettings es;
  es.fap_quant = seen_.intra.front().info.fap_quant;
  for (const Plane& p : seen_.intra) {
    if (p.info.fap_quant != es.fap_quant) {
      c.applicable = false;
      c.message = "fap_quant changes between intra planes (" + std::to_string(es.fap_quant) + ", " +
                  std::to_string(p.info.fap_quant) + "); the encoder uses one";
      report_.add(c);
      return;
    }
  }
  size_t longest = 1;
  for (size_t i = 0; i < seen_.intra.size(); ++i) {
    const size_t end = i + 1 < seen_.intra.size() ? seen_.intra[i + 1].frame : frames_.size();
    longest = std::max(longest, end - seen_.intra[i].frame);
  }
  es.intra_every = static_cast<int>(std::min<size_t>(longest, 4096));
  es.fps = info_.fps;
  es.time_codes = seen_.intra.front().info.has_time_code;
  es.seek_points = !seen_.start_codes.empty();
  bool type2 = false;
  for (const Plane& p : seen_.intra)
    for (uint8_t t : p.info.mask_type) type2 = type2 || t == 2;
  es.interpolate_pairs = type2;
  es.interpolate_inner_outer = type2 && !lips_.empty();
  c.message = "fap_quant " + std::to_string(es.fap_quant) + ", intra every " +
              std::to_string(es.intra_every) + ", " + fmt(es.fps) + " fps" +
              (type2 ? ", interpolated pairs" : "");
  // Time codes carry whole seconds of time_s, which the decoder rebuilt; frame times are
  // not compared (the canonical record leaves them out too).
  Result<std::vector<uint8_t>> again = codec::encode_fba(frames_, es);
  if (!again) {
    c.pass = false;
    c.message += ": re-encoding fails: " + again.error().to_string();
    report_.add(c);
    return;
  }
  codec::FbaDecoderSettings ds;
  ds.file_name = name_ + " (re-encoded)";
  Result<std::vector<FapFrame>> back = codec::decode_fba(*again, ds);
  if (!back) {
    c.pass = false;
    c.message += ": the re-encoded stream does not decode: " + back.error().to_string();
    report_.add(c);
    return;
  }
  int64_t differ = 0;
  std::string first;
  for (size_t k = 0; k < frames_.size(); ++k) {
    std::string diff;
    if (k >= back->size()) {
      diff = "missing";
    } else if (same_frame(frames_[k], (*back)[k], diff)) {
      continue;
    }
    if (differ++ == 0) {
      first = "frame " + std::to_string(frames_[k].frame_number) + ": " + diff;
      c.location = frame_where(k, 0);
    }
  }
  if (back->size() > frames_.size()) ++differ;
  c.expected = 0;
  c.measured = static_cast<double>(differ);
  c.pass = differ == 0;
  if (!c.pass) c.message += ": " + std::to_string(differ) + " frames differ; first " + first;
  report_.add(c);
}

// What reference decoders (a port of the MPEG-4 reference FBA codec) decode differently.
void Checker::portability() {
  Check sc = check("portability.start_codes", "portability", "plane start codes");
  sc.expected = 0;
  sc.measured = static_cast<double>(seen_.start_codes.size());
  sc.pass = seen_.start_codes.empty();
  if (!sc.pass) {
    sc.location = location_string(Location{name_, -1, -1, seen_.start_codes.front(), {}});
    sc.message = std::to_string(seen_.start_codes.size()) +
                 " plane start codes (00 00 01 BB); the reference encoder never writes one "
                 "and reference decoders lose or stop on frames next to them in some streams "
                 "(m4face encode writes them only with --seek-points)";
  }
  report_.add(sc);

  using Acc = FillAcc;
  auto list = [&](const std::map<int, Acc>& found, const char* id, const char* none, auto message) {
    if (found.empty()) {
      Check c = check(id, "portability", none);
      report_.add(c);
    }
    for (const auto& [fap, a] : found) {
      Check c = check(id, "portability", fap_item(fap));
      c.fap = fap;
      c.pass = false;
      c.location = location_string(Location{name_, -1, -1, a.bit, {}});
      c.message = message(fap, a) + " (" + std::to_string(a.planes) + " intra planes)";
      report_.add(c);
    }
  };
  list(lips_, "portability.inner_outer", "no inner/outer lip FAP left to interpolation",
       [](int fap, const Acc& a) {
         return "sent as 'interpolate' (fap_mask_type 2) with only its inner/outer lip "
                "counterpart FAP " +
                std::to_string(a.from) +
                " to fill it from; reference decoders fill left/right "
                "pairs only, so FAP " +
                std::to_string(fap) +
                " stays stale there (m4face encode does this only with "
                "--interpolate-inner-outer)";
       });
  list(absent_, "portability.absent_pairs", "no untransmitted FAP a reference decoder fills",
       [](int fap, const Acc& a) {
         return "not transmitted while its left/right counterpart FAP " + std::to_string(a.from) +
                " is: reference decoders copy FAP " + std::to_string(a.from) + " into FAP " +
                std::to_string(fap) +
                ", m4face leaves it absent (m4face decode --fill-absent-pairs does as they do)";
       });
}

// Per FAP: interpolated by m4face from an inner/outer lip counterpart only (reference
// decoders fill left/right pairs only), or left absent by m4face although a reference
// decoder fills it from its left/right counterpart. From the intra planes' masks.
void Checker::analyse_fills() {
  using Acc = FillAcc;
  auto& lips = lips_;
  auto& absent = absent_;
  for (const Plane& p : seen_.intra) {
    FapFrame m4, ref;
    m4.mask = ref.mask = p.info.mask;
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap)
      m4.value[static_cast<size_t>(fap - 1)] = ref.value[static_cast<size_t>(fap - 1)] = fap;
    codec::interpolate_faps(m4);  // m4face's default decoder (fba_syntax.h choice 12)
    codec::InterpolationSettings lr;
    lr.fill_absent = true;
    lr.inner_outer_lips = false;
    codec::interpolate_faps(ref, lr);  // [V-faps] interpolateLR after every frame
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
      const size_t i = static_cast<size_t>(fap - 1);
      if (p.info.mask[i] == FapMask::kPresent) continue;
      const bool m4_fills = m4.mask[i] == FapMask::kPresent;
      const bool ref_fills = ref.mask[i] == FapMask::kPresent;
      if (m4_fills && (!ref_fills || ref.value[i] != m4.value[i])) {
        Acc& a = lips[fap];
        if (a.planes++ == 0) {
          a.bit = p.info.bit;
          a.from = m4.value[i];
        }
      } else if (!m4_fills && ref_fills) {
        Acc& a = absent[fap];
        if (a.planes++ == 0) {
          a.bit = p.info.bit;
          a.from = ref.value[i];
        }
      }
    }
  }
}

void Checker::hashes() {
  Md5 md5;
  nlohmann::json crcs = nlohmann::json::array();
  for (const FapFrame& f : frames_) {
    const FrameRecord rec = frame_record(f);
    md5.update(rec);
    if (settings_.frame_crcs) {
      const uint32_t crc = crc32(rec);
      facts_.frame_crcs.push_back({f.frame_number, crc});
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%08x", crc);
      crcs.push_back({{"frame", f.frame_number}, {"crc32", hex}});
    }
  }
  const std::string hex = md5.hex();
  if (facts_.read_to_end) facts_.md5 = hex;
  report_.json_members.emplace_back("format", nlohmann::json(facts_.format).dump());
  report_.json_members.emplace_back("frames", std::to_string(frames_.size()));
  report_.json_members.emplace_back(
      "md5", facts_.read_to_end ? nlohmann::json(hex).dump() : std::string("null"));
  if (settings_.frame_crcs) report_.json_members.emplace_back("framecrc", crcs.dump());
  if (facts_.read_to_end) {
    report_.notes.push_back(std::to_string(frames_.size()) + " frames, " + fmt(info_.fps) +
                            " fps, MD5 of the frames " + hex);
  } else {
    report_.notes.push_back(std::to_string(frames_.size()) +
                            " frames read before reading stopped; no MD5");
  }
  if (settings_.verify_md5.empty()) return;
  Check c = check("hash.verify", "hash", "MD5 of the decoded frames");
  std::string want = settings_.verify_md5;
  std::transform(want.begin(), want.end(), want.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (!facts_.read_to_end) {
    c.pass = false;
    c.message = "expected " + want + "; not computed: the stream does not read to the end";
  } else {
    c.pass = hex == want;
    c.message = (c.pass ? "matches " : "expected " + want + ", the frames hash to ") + hex;
  }
  report_.add(c);
}

StreamFacts Checker::run() {
  const bool is_fba =
      bytes_.size() >= 4 && bytes_[0] == 0 && bytes_[1] == 0 && bytes_[2] == 1 && bytes_[3] == 0xBA;
  facts_.format = is_fba ? "fba" : "fap";
  report_.subject = name_;
  report_.kind = is_fba ? "bitstream" : "stream";
  read();
  facts_.frames = static_cast<int64_t>(frames_.size());
  syntax();
  reading_stopped();
  ranges();
  high_level();
  masks();
  numbering();
  frame_rate();
  {
    Check c = check("decode.complete", "decoding",
                    is_fba ? "decodes to the end code" : "reads to the end of the file");
    c.measured = static_cast<double>(frames_.size());
    c.pass = facts_.read_to_end;
    if (stop_) {
      c.location = location_string(stop_->where);
      c.message = "stopped after " + std::to_string(frames_.size()) + " frames: " + stop_->message;
    } else {
      c.message = std::to_string(frames_.size()) + " frames";
    }
    report_.add(c);
  }
  if (is_fba) {
    analyse_fills();
    stability();
    portability();
  }
  hashes();
  return std::move(facts_);
}

}  // namespace

int64_t fap_range_limit(int fap) {
  const fapu::FapInfo& info = fapu::fap(fap);
  return int64_t{info.i_max} * info.qp;
}

StreamFacts check_stream(std::span<const uint8_t> bytes, const std::string& name,
                         const StreamCheckSettings& settings, Report& report) {
  Checker c(bytes, name, settings, report);
  return c.run();
}

}  // namespace m4face::conformance
