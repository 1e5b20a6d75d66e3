#include "m4face/speech/coarticulation.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace m4face::speech {
namespace {

// alpha (lips and jaw, tongue) and theta per viseme. Lips: PP must close the lips and FF
// must bring the lower lip to the teeth, whatever the vowels around them: 30 and 10 times
// a vowel's insistence, so a neighbouring open vowel moves the jaw by a few percent of
// its opening at the consonant's centre. CH, SS and RR round or spread the lips and set
// the teeth, less firmly; t d k g n l leave lips and jaw to the vowels (0.3). Tongue: the
// consonants made with it insist, vowels much less. theta: a strong consonant must also
// let go quickly, or its insistence would reach into the middle of the next vowel (30 at
// 60/s falls to a vowel's 1 about 55 ms past its plateau); vowels and pauses are soft.
constexpr std::array<Dominance, fapu::kNumVisemes> kDominance = {{
    {{1.0, 1.0}, 10},   // 0 sil
    {{30.0, 0.3}, 60},  // 1 PP
    {{10.0, 0.3}, 50},  // 2 FF
    {{1.5, 8.0}, 30},   // 3 TH
    {{0.3, 8.0}, 30},   // 4 DD
    {{0.3, 5.0}, 30},   // 5 kk
    {{4.0, 5.0}, 30},   // 6 CH
    {{2.0, 6.0}, 30},   // 7 SS
    {{0.3, 6.0}, 30},   // 8 nn
    {{2.0, 3.0}, 25},   // 9 RR
    {{1.2, 1.0}, 12},   // 10 aa
    {{1.0, 1.0}, 12},   // 11 E
    {{1.0, 1.0}, 12},   // 12 ih
    {{1.2, 1.0}, 12},   // 13 oh
    {{2.0, 1.0}, 12},   // 14 ou: rounding starts early (anticipatory rounding)
}};

constexpr int kMouthFaps[] = {3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16, 17, 18,
                              43, 44, 45, 46, 47, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60};

}  // namespace

bool is_mouth_fap(int fap) {
  return (fap >= 3 && fap <= 18) || (fap >= 43 && fap <= 47) || (fap >= 51 && fap <= 60);
}

Articulator articulator_of(int fap) {
  return fap >= 43 && fap <= 47 ? Articulator::kTongue : Articulator::kLipsJaw;
}

const Dominance& viseme_dominance(int viseme) {
  return kDominance[static_cast<size_t>(std::clamp(viseme, 0, fapu::kNumVisemes - 1))];
}

std::vector<VisemeTarget> viseme_targets(std::span<const PhonemeSegment> phonemes,
                                         double duration_s) {
  // 1. Split diphthongs, drop transparent phonemes.
  std::vector<VisemeTarget> raw;
  for (const PhonemeSegment& p : phonemes) {
    if (!(p.end_s > p.start_s)) continue;
    const int a = p.visemes.first, b = p.visemes.second;
    if (a == kTransparent && b == kTransparent) continue;
    if (a != kTransparent && b != kTransparent) {
      const double mid = p.start_s + 0.6 * (p.end_s - p.start_s);
      raw.push_back({a, p.start_s, mid});
      raw.push_back({b, mid, p.end_s});
    } else {
      raw.push_back({a != kTransparent ? a : b, p.start_s, p.end_s});
    }
  }
  // 2. Transparent phonemes' time goes to their neighbours: a hole between two targets is
  // split between them, unless one side is silence-worthy (at the ends, or a gap after a
  // pause), which becomes silence. Pauses next to each other merge.
  std::vector<VisemeTarget> out;
  double t = 0;
  for (size_t i = 0; i < raw.size(); ++i) {
    VisemeTarget v = raw[i];
    v.start_s = std::max(v.start_s, t);
    v.end_s = std::min(v.end_s, duration_s);
    if (v.end_s <= v.start_s) continue;
    if (v.start_s > t) {
      if (out.empty() || out.back().viseme == 0) {
        if (!out.empty())
          out.back().end_s = v.start_s;
        else
          out.push_back({0, t, v.start_s});
      } else if (v.viseme == 0) {
        v.start_s = t;
      } else {
        const double mid = 0.5 * (t + v.start_s);
        out.back().end_s = mid;
        v.start_s = mid;
      }
    }
    if (!out.empty() && out.back().viseme == 0 && v.viseme == 0)
      out.back().end_s = v.end_s;
    else
      out.push_back(v);
    t = v.end_s;
  }
  if (t < duration_s) {
    if (!out.empty() && out.back().viseme == 0)
      out.back().end_s = duration_s;
    else
      out.push_back({0, t, duration_s});
  }
  return out;
}

Coarticulation::Coarticulation(std::vector<VisemeTarget> targets,
                               const drive::HighLevelTable& table)
    : targets_(std::move(targets)), table_(table) {}

std::pair<size_t, size_t> Coarticulation::window(double t) const {
  // Targets are in time order and do not overlap, so both ends are monotone.
  const auto first =
      std::partition_point(targets_.begin(), targets_.end(),
                           [&](const VisemeTarget& v) { return v.end_s + kDominanceSupport <= t; });
  const auto last = std::partition_point(first, targets_.end(), [&](const VisemeTarget& v) {
    return v.start_s - kDominanceSupport < t;
  });
  return {static_cast<size_t>(first - targets_.begin()),
          static_cast<size_t>(last - targets_.begin())};
}

double Coarticulation::dominance(size_t i, Articulator g, double t) const {
  const VisemeTarget& v = targets_[i];
  const double half = 0.5 * (v.end_s - v.start_s);
  const double centre = v.start_s + half;
  const double plateau = half / 3;
  const double tau = std::max(0.0, std::abs(t - centre) - plateau);
  if (tau >= kDominanceSupport) return 0;
  const Dominance& d = viseme_dominance(v.viseme);
  const double x = tau / kDominanceSupport;
  const double taper = (1 - x * x) * (1 - x * x);
  return d.alpha[static_cast<int>(g)] * std::exp(-d.theta * tau) * taper;
}

void Coarticulation::evaluate(double t, drive::FapValues& out) const {
  const auto [first, last] = window(t);
  double sum[2] = {0, 0};
  std::array<double, fapu::kNumFaps> acc{};
  for (size_t i = first; i < last; ++i) {
    const double d[2] = {dominance(i, Articulator::kLipsJaw, t),
                         dominance(i, Articulator::kTongue, t)};
    if (d[0] == 0 && d[1] == 0) continue;
    sum[0] += d[0];
    sum[1] += d[1];
    const drive::FapValues& target = table_.visemes[static_cast<size_t>(targets_[i].viseme)];
    for (int f : kMouthFaps) acc[f - 1] += d[static_cast<int>(articulator_of(f))] * target.get(f);
  }
  for (int f : kMouthFaps) {
    const double s = sum[static_cast<int>(articulator_of(f))];
    out.at(f) = s > 0 ? acc[f - 1] / s : 0;
  }
}

double Coarticulation::closure(double t) const {
  const auto [first, last] = window(t);
  double all = 0, closed = 0;
  for (size_t i = first; i < last; ++i) {
    const double d = dominance(i, Articulator::kLipsJaw, t);
    all += d;
    if (targets_[i].viseme == 1) closed += d;
  }
  return all > 0 ? closed / all : 0;
}

}  // namespace m4face::speech
