#include "m4face/speech/animation.h"

#include <algorithm>
#include <bitset>
#include <charconv>
#include <cmath>
#include <random>

#include "m4face/codec/fap_text.h"
#include "m4face/speech/coarticulation.h"

namespace m4face::speech {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = 1e5 * kPi / 180;  // FAP rotation units (1e-5 rad) per degree

// Reproducible draws: mt19937 is specified exactly, the standard distributions are not.
class Draw {
 public:
  explicit Draw(uint32_t seed) : gen_(seed) {}
  double uniform() { return static_cast<double>(gen_() >> 8) / 16777216.0; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double exponential(double mean) { return -mean * std::log(1 - uniform()); }

 private:
  std::mt19937 gen_;
};

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// Eyelid closure 0..1 of a blink starting at 0: closes in 80 ms, stays closed 40 ms,
// opens in 160 ms (the lid falls faster than it rises).
double blink_shape(double t) {
  if (t < 0 || t >= 0.28) return 0;
  if (t < 0.08) return smoothstep(t / 0.08);
  if (t < 0.12) return 1;
  return 1 - smoothstep((t - 0.12) / 0.16);
}

struct Alive {
  std::vector<double> blinks;  // start times
  struct Gaze {
    double t, yaw, pitch;
  };
  std::vector<Gaze> gazes;  // saccade times and targets (degrees)
  double phase[6] = {};
};

Alive plan_alive(double duration, double edge, uint32_t seed) {
  Draw draw(seed);
  Alive a;
  // Blinks: a minimum gap of 1.2 s plus an exponential wait of mean 2.3 s gives 3.5 s on
  // average (17 a minute) at irregular intervals.
  for (double t = edge + draw.uniform(0.3, 2.0); t + 0.3 < duration - edge;
       t += 1.2 + draw.exponential(2.3))
    a.blinks.push_back(t);
  for (double t = edge + draw.uniform(0.2, 1.0); t < duration - edge; t += draw.uniform(0.6, 3.0))
    a.gazes.push_back({t, draw.uniform(-4, 4), draw.uniform(-2, 2)});
  for (double& p : a.phase) p = draw.uniform(0, 2 * kPi);
  return a;
}

void add_alive(const Alive& a, double t, double envelope, drive::FapValues& v) {
  double lid = 0;
  for (double b : a.blinks) lid = std::max(lid, blink_shape(t - b));
  v.at(19) += 1024 * lid * envelope;  // close_t_l_eyelid, IRISD: 1024 closes the eye
  v.at(20) += 1024 * lid * envelope;
  v.at(21) += 100 * lid * envelope;  // the lower lids rise a little
  v.at(22) += 100 * lid * envelope;
  double yaw = 0, pitch = 0;
  for (size_t i = 0; i < a.gazes.size() && a.gazes[i].t <= t; ++i) {
    const double from_yaw = i > 0 ? a.gazes[i - 1].yaw : 0,
                 from_pitch = i > 0 ? a.gazes[i - 1].pitch : 0;
    const double s = smoothstep((t - a.gazes[i].t) / 0.04);  // a saccade takes about 40 ms
    yaw = from_yaw + s * (a.gazes[i].yaw - from_yaw);
    pitch = from_pitch + s * (a.gazes[i].pitch - from_pitch);
  }
  for (int f : {23, 24}) v.at(f) += yaw * kDegree * envelope;    // yaw_l/r_eyeball
  for (int f : {25, 26}) v.at(f) += pitch * kDegree * envelope;  // pitch_l/r_eyeball
  const double w = 2 * kPi * t;
  v.at(48) += 1.5 * kDegree * envelope *
              (0.6 * std::sin(0.13 * w + a.phase[0]) + 0.4 * std::sin(0.31 * w + a.phase[1]));
  v.at(49) += 2.0 * kDegree * envelope *
              (0.6 * std::sin(0.09 * w + a.phase[2]) + 0.4 * std::sin(0.23 * w + a.phase[3]));
  v.at(50) += 0.8 * kDegree * envelope *
              (0.6 * std::sin(0.11 * w + a.phase[4]) + 0.4 * std::sin(0.27 * w + a.phase[5]));
}

// The FAPs of an expression that open the mouth: they yield to a bilabial closure.
bool opens_mouth(int fap) {
  switch (fap) {
    case 3:
    case 4:
    case 5:
    case 8:
    case 9:
    case 10:
    case 11:
    case 51:
    case 52:
    case 55:
    case 56:
    case 57:
    case 58:
      return true;
    default:
      return false;
  }
}

}  // namespace

Result<std::vector<codec::FapFrame>> animate(std::span<const PhonemeSegment> phonemes,
                                             double duration_s, const AnimationSettings& s) {
  if (!(s.fps > 0 && s.fps <= 1000))
    return make_error(ErrorKind::kUsage, "the frame rate must be in (0, 1000]");
  if (!(duration_s > 0) || !std::isfinite(duration_s))
    return make_error(ErrorKind::kUsage, "the duration must be positive");
  if (s.expression < 0 || s.expression >= fapu::kNumExpressions || !(s.expression_weight >= 0) ||
      s.expression_weight > 1)
    return make_error(ErrorKind::kUsage, "the expression must be 0..6 with a weight in 0..1");
  const drive::HighLevelTable& table = s.table ? *s.table : drive::HighLevelTable::standard();
  const Coarticulation mouth(viseme_targets(phonemes, duration_s), table);
  const Alive alive = plan_alive(duration_s, s.edge_s, s.seed);
  const drive::FapValues& expression = table.expressions[static_cast<size_t>(s.expression)];

  const auto count =
      std::max<int64_t>(1, static_cast<int64_t>(std::ceil(duration_s * s.fps - 1e-9)));
  const double edge_frames = std::max(1.0, s.edge_s * s.fps);
  std::vector<drive::FapValues> values(static_cast<size_t>(count));
  for (int64_t k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) / s.fps;
    const double envelope =
        smoothstep(static_cast<double>(std::min(k, count - 1 - k)) / edge_frames);
    drive::FapValues& v = values[static_cast<size_t>(k)];
    mouth.evaluate(t, v);
    for (int f = 3; f <= fapu::kNumFaps; ++f) v.at(f) *= envelope;
    if (s.expression_weight > 0) {
      const double closed = mouth.closure(t);
      for (int f = 3; f <= fapu::kNumFaps; ++f)
        v.at(f) +=
            expression.get(f) * s.expression_weight * envelope * (opens_mouth(f) ? 1 - closed : 1);
    }
    if (s.alive) add_alive(alive, t, envelope, v);
  }

  std::bitset<fapu::kNumFaps> used;
  for (const drive::FapValues& v : values)
    for (int f = 3; f <= fapu::kNumFaps; ++f)
      if (std::lround(v.get(f)) != 0) used.set(static_cast<size_t>(f - 1));
  if (used.none()) used.set(2);  // FAP 3: a stream of frames that say "at rest"
  std::vector<codec::FapFrame> frames(static_cast<size_t>(count));
  for (int64_t k = 0; k < count; ++k) {
    codec::FapFrame& fr = frames[static_cast<size_t>(k)];
    fr.frame_number = k;
    fr.time_s = static_cast<double>(k) / s.fps;
    for (int f = 3; f <= fapu::kNumFaps; ++f)
      if (used.test(static_cast<size_t>(f - 1)))
        fr.set(f, static_cast<int32_t>(std::lround(values[static_cast<size_t>(k)].get(f))));
  }
  return frames;
}

Result<ExpressionChoice> parse_expression(const std::string& text) {
  const size_t colon = text.find(':');
  const std::string name = text.substr(0, colon);
  ExpressionChoice c;
  bool found = false;
  for (const auto& e : fapu::expressions())
    if (e.name == name || std::to_string(e.number) == name) {
      c.expression = e.number;
      found = true;
    }
  if (!found)
    return make_error(
        ErrorKind::kUsage,
        "unknown expression \"" + name +
            "\" (expected joy, sadness, anger, fear, disgust, surprise, neutral or 0..6)");
  c.weight = 1;
  if (colon != std::string::npos) {
    const std::string w = text.substr(colon + 1);
    double x = -1;
    auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), x);
    if (ec != std::errc() || p != w.data() + w.size() || !(x >= 0 && x <= 1))
      return make_error(ErrorKind::kUsage,
                        "the expression's weight must be a number in 0..1, not \"" + w + "\"");
    c.weight = x;
  }
  return c;
}

Status write_fap_file(const std::string& path, std::span<const codec::FapFrame> frames, double fps,
                      const std::string& name) {
  codec::StreamInfo info;
  info.fps = fps;
  info.name = name;
  auto w = codec::FapTextWriter::open(path, info);
  if (!w.ok()) return w.error();
  for (const codec::FapFrame& f : frames)
    if (Status st = (*w)->write(f); !st.ok()) return st;
  return (*w)->commit();
}

}  // namespace m4face::speech
