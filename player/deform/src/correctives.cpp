// Corrective shapes (correctives.h): the shapes, their frame rule, their cache file, and
// their making at load (DeformerImpl::build_correctives).
//
// Cache file layout (host byte order; the key covers the layout and computation versions):
// "M4FCORR1", u64 key, u32 vertex count, u32 shape count, then per shape: u32 channel,
// u8 negative, u64 plans, f32 exponent, u32 entries, u32 vertices[entries], f32 delta[3 entries],
// f64 limit ratio, u32 triggers, u32 corners[3 triggers], f64 normal[3 triggers];
// finally u64 FNV-1a of every byte before it.
#include "correctives.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <utility>

#include "coefficient_cache.h"
#include "deformer_impl.h"
#include "m4face/face/geometry.h"
#include "m4face/face/topology.h"
#include "m4face/face/vec3.h"

namespace m4face::deform {
namespace {

using face::cross;
using face::dot;
using face::norm2;
using face::Vec3;
using face::vertex;
using face::operator-;

constexpr char kMagic[8] = {'M', '4', 'F', 'C', 'O', 'R', 'R', '1'};
// The shapes' computation version, part of every key: bump it whenever the shapes a face,
// its design and its channels give change (the fold guard, the eye clearance, the DFFD, the
// deformer's rules on the control points' displacements (keep_lip_corners_apart, the lids,
// the jaw) or this file's making of them), or a cache written before gives the old ones:
// `m4face check` then judges the new code with the old shapes (seen: a rule on the lips
// measured 10 continuity failures too many that way).
constexpr uint64_t kComputationVersion = 5;
// Below this weight a shape fades out (correctives.h).
constexpr double kFade = 1e-3;

template <class T>
void put(std::vector<uint8_t>& b, const T& v) {
  // resize + memcpy, not insert(end, p, p + sizeof v): GCC 12 at -O3 (the Release build)
  // reports insert's inlined copy of a u64 as out of bounds (-Warray-bounds, a false alarm).
  const size_t at = b.size();
  b.resize(at + sizeof v);
  std::memcpy(b.data() + at, &v, sizeof v);
}

Error bad(const std::string& what, size_t byte) {
  Location where;
  where.bit = static_cast<int64_t>(byte) * 8;
  return make_error(ErrorKind::kInvalid, "corrective cache: " + what, std::move(where));
}

}  // namespace

Correctives::Correctives(size_t vertex_count, std::vector<CorrectiveChannel> channels)
    : nv_(vertex_count), channels_(std::move(channels)) {
  size_scratch();
}

void Correctives::size_scratch() {
  stamp_.assign(nv_, 0);
  touched_.assign(nv_, 0);
  acc_.assign(3 * nv_, 0.0);
  peak_.assign(nv_, 0.0);
  acc_f_.assign(3 * nv_, 0.0f);
  peak_f_.assign(nv_, 0.0f);
  mark_ = 0;
}

void Correctives::add(uint32_t channel, bool negative, std::span<const uint32_t> vertices,
                      std::span<const double> delta, uint64_t plans, float exponent,
                      std::span<const uint32_t> triggers, std::span<const double> trigger_q,
                      double limit_ratio) {
  Shape s;
  s.exponent = exponent;
  s.limit_ratio = limit_ratio;
  s.trig_begin = static_cast<uint32_t>(trig_v_.size() / 3);
  trig_v_.insert(trig_v_.end(), triggers.begin(), triggers.end());
  trig_q_.insert(trig_q_.end(), trigger_q.begin(), trigger_q.end());
  s.trig_end = static_cast<uint32_t>(trig_v_.size() / 3);
  s.channel = channel;
  s.negative = negative;
  s.begin = static_cast<uint32_t>(vertex_.size());
  for (size_t i = 0; i < vertices.size(); ++i) {
    vertex_.push_back(vertices[i]);
    double len2 = 0;
    for (size_t k = 0; k < 3; ++k) {
      const float d = static_cast<float>(delta[3 * i + k]);
      delta_.push_back(d);
      len2 += double(d) * d;
    }
    length_.push_back(static_cast<float>(std::sqrt(len2)));
  }
  s.end = static_cast<uint32_t>(vertex_.size());
  s.plans = plans;
  if (s.end > s.begin) shapes_.push_back(s);
  weight_.assign(shapes_.size(), 0.0);
  applied_.assign(shapes_.size(), 0.0);
}

double Correctives::input(const CorrectiveChannel& c, std::span<const double> d,
                          const RigidMotion& m) {
  return corrective_input(c, d, m);
}

double corrective_input(const CorrectiveChannel& c, std::span<const double> d,
                        const RigidMotion& m) {
  using In = CorrectiveChannel::Input;
  switch (c.input) {
    case In::kPoint:
      return 3 * size_t{c.control_point} + c.axis < d.size()
                 ? d[3 * size_t{c.control_point} + c.axis]
                 : 0.0;
    case In::kJawOpen:
      return m.jaw_open;
    case In::kJawThrust:
      return m.jaw_thrust;
    case In::kJawShift:
      return m.jaw_shift;
    case In::kUpperLidClose:
      return m.upper_lid_close[c.side & 1];
    case In::kLowerLidClose:
      return m.lower_lid_close[c.side & 1];
  }
  return 0;
}

bool Correctives::weigh(std::span<const double> displacements, const RigidMotion& rigid) {
  bool any = false;
  std::fill(applied_.begin(), applied_.end(), 0.0);  // set by run() if the frame gets there
  for (size_t i = 0; i < shapes_.size(); ++i) {
    const Shape& s = shapes_[i];
    const CorrectiveChannel& c = channels_[s.channel];
    const double limit = s.negative ? c.negative : c.positive;
    const double t = limit == 0 ? 0.0 : std::min(input(c, displacements, rigid) / limit, 1.0);
    weight_[i] = t > 0 ? t : 0.0;  // t here; run() gates it and takes the power
    any = any || weight_[i] > 0;
  }
  return any;
}

template <class T>
size_t Correctives::run(T* x, size_t stride, const uint8_t* held) {
  changed_count_ = 0;
  plans_ = 0;
  if (++mark_ == 0) {  // wrapped: no stale stamp may equal the new mark
    std::fill(stamp_.begin(), stamp_.end(), 0);
    mark_ = 1;
  }
  size_t n = 0;
  for (size_t i = 0; i < shapes_.size(); ++i) {
    const Shape& s = shapes_[i];
    const double w = shape_weight(i, x, stride);
    applied_[i] = w > 0 ? w : 0.0;
    if (!(w > 0)) continue;
    plans_ |= s.plans;
    for (uint32_t e = s.begin; e < s.end; ++e) {
      const uint32_t v = vertex_[e];
      if (held && held[v]) continue;
      if (stamp_[v] != mark_) {
        stamp_[v] = mark_;
        touched_[n++] = v;
        acc_[3 * v] = acc_[3 * v + 1] = acc_[3 * v + 2] = 0;
        peak_[v] = 0;
      }
      const float* d = &delta_[3 * size_t{e}];
      double len2 = 0;
      for (size_t k = 0; k < 3; ++k) {
        acc_[3 * v + k] += w * d[k];
        len2 += double(d[k]) * d[k];
      }
      peak_[v] = std::max(peak_[v], w * std::sqrt(len2));
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const uint32_t v = touched_[i];
    double* a = &acc_[3 * v];
    const double len = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const double scale = len > peak_[v] ? peak_[v] / len : 1.0;
    for (size_t k = 0; k < 3; ++k)
      x[stride * v + k] = static_cast<T>(double(x[stride * v + k]) + scale * a[k]);
  }
  changed_count_ = n;
  return n;
}

template <class T>
double Correctives::shape_weight(size_t i, const T* x, size_t stride) const {
  if (!(weight_[i] > 0)) return 0;
  const Shape& s = shapes_[i];
  const double g = gate(i, weight_[i], trigger_ratio(i, x, stride));
  if (!(g > 0)) return 0;
  // Its share among the inputs whose shapes act on its plans: 1 alone.
  double sum = 0;
  for (size_t j = 0; j < shapes_.size(); ++j)
    if (weight_[j] > 0 && (shapes_[j].plans & s.plans)) sum += weight_[j] * weight_[j];
  const double share = sum > 0 ? weight_[i] * weight_[i] / sum : 1.0;
  const double w = share * (s.exponent == 2 ? g * g : std::pow(g, double(s.exponent)));
  // The fade (correctives.h): 0 up to kFade, 1 from twice it, linear between.
  return w * std::clamp(w / kFade - 1, 0.0, 1.0);
}

// The frame loop's run(): the same rule with each entry's length from load (no square
// root per entry) and the sums in float, which is what the positions are.
size_t Correctives::run_fast(float* x, size_t stride, const uint8_t* held) {
  changed_count_ = 0;
  plans_ = 0;
  if (++mark_ == 0) {
    std::fill(stamp_.begin(), stamp_.end(), 0);
    mark_ = 1;
  }
  size_t n = 0;
  uint32_t* const stamp = stamp_.data();
  uint32_t* const touched = touched_.data();
  float* const acc = acc_f_.data();
  float* const peak = peak_f_.data();
  const uint32_t mark = mark_;
  for (size_t i = 0; i < shapes_.size(); ++i) {
    const Shape& s = shapes_[i];
    const float w = static_cast<float>(shape_weight(i, x, stride));
    applied_[i] = w > 0 ? w : 0.0f;
    if (!(w > 0)) continue;
    plans_ |= s.plans;
    const uint32_t* const vs = vertex_.data();
    const float* const ds = delta_.data();
    const float* const ls = length_.data();
    for (uint32_t e = s.begin; e < s.end; ++e) {
      const uint32_t v = vs[e];
      if (held && held[v]) continue;
      float* a = acc + 3 * size_t{v};
      const float* d = ds + 3 * size_t{e};
      if (stamp[v] != mark) {
        stamp[v] = mark;
        touched[n++] = v;
        a[0] = w * d[0];
        a[1] = w * d[1];
        a[2] = w * d[2];
        peak[v] = w * ls[e];
        continue;
      }
      a[0] += w * d[0];
      a[1] += w * d[1];
      a[2] += w * d[2];
      peak[v] = std::max(peak[v], w * ls[e]);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const uint32_t v = touched[i];
    const float* a = acc + 3 * size_t{v};
    const float len2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    const float p = peak[v];
    const float scale = len2 > p * p ? p / std::sqrt(len2) : 1.0f;
    float* out = x + stride * v;
    for (size_t k = 0; k < 3; ++k) out[k] += scale * a[k];
  }
  changed_count_ = n;
  return n;
}

template <class T>
double Correctives::trigger_ratio(size_t i, const T* x, size_t stride) const {
  const Shape& s = shapes_[i];
  auto point = [&](uint32_t v) {
    const T* p = x + stride * v;
    return Vec3{double(p[0]), double(p[1]), double(p[2])};
  };
  double r = 1;
  for (uint32_t t = s.trig_begin; t < s.trig_end; ++t) {
    const uint32_t* c = &trig_v_[3 * size_t{t}];
    const Vec3 a = point(c[0]);
    r = std::min(r, dot(vertex(trig_q_, t), cross(point(c[1]) - a, point(c[2]) - a)));
  }
  return r;
}
template double Correctives::trigger_ratio(size_t, const float*, size_t) const;
template double Correctives::trigger_ratio(size_t, const double*, size_t) const;

double Correctives::gate(size_t i, double t, double ratio) const {
  const double span = 1 - shapes_[i].limit_ratio;
  if (!(span > 0)) return 0;
  return std::min(t, std::clamp((1 - ratio) / span, 0.0, 1.0));
}

template size_t Correctives::run(float*, size_t, const uint8_t*);
template size_t Correctives::run(double*, size_t, const uint8_t*);

std::vector<uint8_t> Correctives::serialise(uint64_t key) const {
  std::vector<uint8_t> b(kMagic, kMagic + sizeof kMagic);
  put(b, key);
  put(b, static_cast<uint32_t>(nv_));
  put(b, static_cast<uint32_t>(shapes_.size()));
  for (const Shape& s : shapes_) {
    put(b, s.channel);
    put(b, static_cast<uint8_t>(s.negative));
    put(b, s.plans);
    put(b, s.exponent);
    put(b, s.end - s.begin);
    for (uint32_t e = s.begin; e < s.end; ++e) put(b, vertex_[e]);
    for (uint32_t e = s.begin; e < s.end; ++e)
      for (size_t k = 0; k < 3; ++k) put(b, delta_[3 * size_t{e} + k]);
    put(b, s.limit_ratio);
    put(b, s.trig_end - s.trig_begin);
    for (uint32_t t = 3 * s.trig_begin; t < 3 * s.trig_end; ++t) put(b, trig_v_[t]);
    for (uint32_t t = 3 * s.trig_begin; t < 3 * s.trig_end; ++t) put(b, trig_q_[t]);
  }
  uint64_t h = kFnvOffset;
  fnv(h, b.data(), b.size());
  put(b, h);
  return b;
}

Result<Correctives> Correctives::parse(std::span<const uint8_t> bytes, uint64_t key,
                                       size_t vertex_count,
                                       const std::vector<CorrectiveChannel>& channels) {
  if (bytes.size() < sizeof kMagic + 8 + 4 + 4 + 8) return bad("file too short", bytes.size());
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) return bad("bad magic", 0);
  uint64_t stored = 0, h = kFnvOffset;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  fnv(h, bytes.data(), bytes.size() - 8);
  if (h != stored) return bad("checksum mismatch", bytes.size() - 8);
  const size_t end = bytes.size() - 8;
  size_t pos = sizeof kMagic;
  auto get = [&](auto& v) {
    if (end - pos < sizeof v) return false;
    std::memcpy(&v, bytes.data() + pos, sizeof v);
    pos += sizeof v;
    return true;
  };
  uint64_t file_key = 0;
  uint32_t nv = 0, nshapes = 0;
  if (!get(file_key) || !get(nv) || !get(nshapes)) return bad("truncated header", pos);
  if (file_key != key) return bad("key does not match the face, design and channels", 8);
  if (nv != vertex_count) return bad("vertex count does not match the face", 16);
  Correctives out(vertex_count, channels);
  std::vector<uint32_t> vertices, triggers;
  std::vector<double> delta, trigger_q;
  for (uint32_t i = 0; i < nshapes; ++i) {
    const size_t at = pos;
    uint32_t channel = 0, count = 0;
    uint8_t negative = 0;
    uint64_t plans = 0;
    float exponent = 0;
    if (!get(channel) || !get(negative) || !get(plans) || !get(exponent) || !get(count))
      return bad("truncated shape header", at);
    if (!(exponent >= 1 && exponent <= 2)) return bad("bad exponent", at);
    if (channel >= channels.size()) return bad("bad channel index", at);
    if (negative > 1) return bad("bad direction", at);
    if ((end - pos) / 16 < count) return bad("truncated shape", at);
    vertices.resize(count);
    delta.resize(3 * size_t{count});
    for (uint32_t& v : vertices) {
      get(v);
      if (v >= vertex_count) return bad("bad vertex index", pos - 4);
    }
    for (double& d : delta) {
      float f = 0;
      get(f);
      if (!std::isfinite(f)) return bad("displacement is not finite", pos - 4);
      d = f;
    }
    double limit_ratio = 0;
    uint32_t ntrig = 0;
    if (!get(limit_ratio) || !get(ntrig)) return bad("truncated triggers", pos);
    if (!std::isfinite(limit_ratio) || !(limit_ratio < 1)) return bad("bad limit ratio", pos - 12);
    if ((end - pos) / 36 < ntrig) return bad("truncated triggers", pos);
    triggers.resize(3 * size_t{ntrig});
    trigger_q.resize(3 * size_t{ntrig});
    for (uint32_t& v : triggers) {
      get(v);
      if (v >= vertex_count) return bad("bad trigger vertex", pos - 4);
    }
    for (double& q : trigger_q) {
      get(q);
      if (!std::isfinite(q)) return bad("trigger normal is not finite", pos - 8);
    }
    out.add(channel, negative != 0, vertices, delta, plans, exponent, triggers, trigger_q,
            limit_ratio);
  }
  if (pos != end) return bad("trailing bytes", pos);
  return out;
}

uint64_t corrective_key(uint64_t coefficient_key, std::span<const CorrectiveChannel> channels,
                        bool eye_clearance) {
  uint64_t h = kFnvOffset;
  fnv(h, kMagic, sizeof kMagic);
  fnv_value(h, kComputationVersion);
  fnv_value(h, coefficient_key);
  fnv_value(h, static_cast<uint8_t>(eye_clearance));
  fnv_value(h, static_cast<uint64_t>(channels.size()));
  for (const CorrectiveChannel& c : channels) {
    fnv_value(h, c.input);
    fnv_value(h, c.control_point);
    fnv_value(h, c.axis);
    fnv_value(h, c.side);
    fnv_value(h, c.positive);
    fnv_value(h, c.negative);
  }
  return h;
}

std::string corrective_cache_path(const std::string& dir, uint64_t key) {
  char name[64];
  std::snprintf(name, sizeof name, "m4face-correctives-%016llx.bin",
                static_cast<unsigned long long>(key));
  return (std::filesystem::path(dir) / name).string();
}

namespace detail {

// Each channel at each of its limits, alone: the control-point displacements and the
// DFFD as a frame makes them (in double, the reference's sums), the eye clearance, then
// the fold guard; the shape is what the guard changed. With a cache folder, read from
// (or written to) the cache, keyed by the coefficients' key and the channels.
void DeformerImpl::build_correctives(const face::FaceModel& f) {
  correctives_ = {};
  if (!settings_.fold_guard || settings_.correctives.empty()) return;
  std::vector<CorrectiveChannel> channels;
  for (const CorrectiveChannel& c : settings_.correctives) {
    const bool point = c.input == CorrectiveChannel::Input::kPoint;
    if (point && (c.control_point >= nc_ || c.axis > 2 ||
                  design_.points[c.control_point].role != CpRole::kActive))
      continue;
    if (!(std::isfinite(c.positive) && std::isfinite(c.negative))) continue;
    channels.push_back(c);
  }
  if (channels.empty()) return;
  const uint64_t key = corrective_key(coefficient_key(f, design_, settings_.global_dffd), channels,
                                      settings_.eye_clearance);
  std::string path;
  if (!settings_.cache_dir.empty()) {
    path = corrective_cache_path(settings_.cache_dir, key);
    if (auto bytes = read_cache_file(path); bytes.ok()) {
      auto loaded = Correctives::parse(bytes.value(), key, nv_, channels);
      if (loaded.ok()) {
        correctives_ = std::move(loaded.value());
        return;
      }
    }
  }
  Correctives made(nv_, channels);
  // The triangles around each vertex (the face's topology: its corners, in triangle order),
  // for the ramps' test of an exponent.
  face::Topology topology_scratch;
  const face::Topology& topology = face::current_topology(f, topology_scratch);
  std::vector<uint32_t> tri_stamp(triangles_.size() / 3, 0), local;
  uint32_t tri_mark = 0;
  std::vector<double> limit_ratio;
  // Twice the area of triangle t with its corners from `x` (#V by 3), along its normal.
  auto area_normal = [&](const auto& x, uint32_t t) {
    const uint32_t* c = &triangles_[3 * size_t{t}];
    const Vec3 a = vertex(x, c[0]);
    return cross(vertex(x, c[1]) - a, vertex(x, c[2]) - a);
  };
  // The ratio of triangle t in `x` (#V by 3): its signed area projected on its neutral
  // normal, over its neutral area (the guard's measure; 1 at rest, <= 0 turned over).
  auto ratio = [&](const std::vector<double>& x, uint32_t t) {
    const Vec3 n0 = area_normal(neutral_, t);
    const double a2 = norm2(n0);
    if (!(a2 > 0)) return 1.0;
    return dot(n0, area_normal(x, t)) / a2;
  };
  std::vector<double> in(3 * nc_), before(3 * nv_), delta, trigger_q;
  std::vector<uint32_t> vertices, triggers;
  for (uint32_t ci = 0; ci < channels.size(); ++ci) {
    const CorrectiveChannel& c = channels[ci];
    for (bool negative : {false, true}) {
      const double limit = negative ? c.negative : c.positive;
      if (limit == 0 || (negative ? limit > 0 : limit < 0)) continue;
      // The frame of the channel alone at `value`, up to the guard, in dffd_.
      auto pose = [&](double value) -> uint64_t {
        std::fill(in.begin(), in.end(), 0.0);
        RigidMotion m;
        using In = CorrectiveChannel::Input;
        switch (c.input) {
          case In::kPoint:
            in[3 * size_t{c.control_point} + c.axis] = value;
            break;
          case In::kJawOpen:
            m.jaw_open = value;
            break;
          case In::kJawThrust:
            m.jaw_thrust = value;
            break;
          case In::kJawShift:
            m.jaw_shift = value;
            break;
          case In::kUpperLidClose:
            m.upper_lid_close[c.side & 1] = value;
            break;
          case In::kLowerLidClose:
            m.lower_lid_close[c.side & 1] = value;
            break;
        }
        const FrameRigid fr = frame_rigid(m);
        control_displacements(in, fr);
        const uint64_t moved = reference_dffd(false);
        if (moved != 0 && settings_.eye_clearance) clearance_.apply(dffd_.data(), 3, fr.eye_offset);
        return moved;
      };
      const uint64_t moved = pose(limit);
      if (moved == 0) continue;
      before = dffd_;
      if (guard_.apply(dffd_.data(), 3, moved, hold()) == 0) continue;
      vertices.clear();
      delta.clear();
      uint64_t plans = 0;
      for (uint32_t v : guard_.changed()) {
        double d[3];
        for (size_t k = 0; k < 3; ++k) d[k] = dffd_[3 * v + k] - before[3 * v + k];
        if (d[0] == 0 && d[1] == 0 && d[2] == 0) continue;
        vertices.push_back(v);
        delta.insert(delta.end(), d, d + 3);
        if (fast_plan_[v] >= 0) plans |= bit(fast_plan_[v]);
      }
      if (vertices.empty()) continue;
      // The triangles around the shape, and their ratios where the guard left them.
      if (++tri_mark == 0) {
        std::fill(tri_stamp.begin(), tri_stamp.end(), 0);
        tri_mark = 1;
      }
      local.clear();
      for (uint32_t v : vertices)
        for (uint32_t corner : topology.vertex_corners(v))
          if (const uint32_t t = corner / 3; tri_stamp[t] != tri_mark)
            tri_stamp[t] = tri_mark, local.push_back(t);
      limit_ratio.resize(local.size());
      for (size_t i = 0; i < local.size(); ++i) limit_ratio[i] = ratio(dffd_, local[i]);
      // Its triggers: the triangles around it the DFFD squeezed at the limit.
      triggers.clear();
      trigger_q.clear();
      double r1 = 1;
      for (uint32_t t : local) {
        const double r = ratio(before, t);
        if (!(r < FoldGuard::kSqueeze)) continue;
        r1 = std::min(r1, r);
        const uint32_t* cv = &triangles_[3 * size_t{t}];
        triggers.insert(triggers.end(), cv, cv + 3);
        const Vec3 n0 = area_normal(neutral_, t);
        const double a2 = norm2(n0);
        for (double q : n0) trigger_q.push_back(a2 > 0 ? q / a2 : 0.0);
      }
      if (triggers.empty()) continue;  // nothing of the DFFD's own to mend
      Correctives one(nv_, {c});
      one.add(0, negative, vertices, delta, plans, 2, triggers, trigger_q, r1);
      // The largest exponent whose ramp squeezes nothing there.
      static constexpr float kExponents[] = {2.0f, 1.5f, 1.0f};
      static constexpr double kSamples[] = {0.2, 0.35, 0.5, 0.65, 0.8, 0.9};
      bool ok[std::size(kExponents)];
      std::fill(std::begin(ok), std::end(ok), true);
      for (double t : kSamples) {
        pose(t * limit);
        const double g = one.gate(0, t, one.trigger_ratio(0, dffd_.data(), 3));
        for (size_t p = 0; p < std::size(kExponents); ++p) {
          if (!ok[p]) continue;
          const double w = std::pow(g, double(kExponents[p]));
          for (size_t i = 0; i < vertices.size(); ++i)
            for (size_t k = 0; k < 3; ++k) dffd_[3 * vertices[i] + k] += w * delta[3 * i + k];
          for (size_t i = 0; i < local.size() && ok[p]; ++i)
            ok[p] = ratio(dffd_, local[i]) >= std::min(FoldGuard::kSqueeze, limit_ratio[i]);
          for (size_t i = 0; i < vertices.size(); ++i)
            for (size_t k = 0; k < 3; ++k) dffd_[3 * vertices[i] + k] -= w * delta[3 * i + k];
        }
      }
      float exponent = kExponents[std::size(kExponents) - 1];
      for (size_t p = 0; p < std::size(kExponents); ++p)
        if (ok[p]) {
          exponent = kExponents[p];
          break;
        }
      made.add(ci, negative, vertices, delta, plans, exponent, triggers, trigger_q, r1);
    }
  }
  // Back to the neutral face for the frames.
  std::fill(disp_.begin(), disp_.end(), 0.0);
  std::fill(angle_.begin(), angle_.end(), 0.0);
  for (size_t i = 0; i < 3 * nv_; ++i) dffd_[i] = neutral_[i];
  correctives_ = std::move(made);
  // The cache only saves time: failing to write it does not fail the deformer.
  if (!path.empty())
    (void)write_atomically(path, correctives_.serialise(key), "the corrective cache");
}

}  // namespace detail
}  // namespace m4face::deform
