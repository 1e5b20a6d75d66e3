// Coarticulation: phoneme times to smooth mouth motion, with dominance functions after
// Cohen and Massaro ("Modeling coarticulation in synthetic visual speech", 1993).
//
// Each viseme target i (a phoneme, or one half of a diphthong) has a centre c_i, a
// plateau p_i (a third of its half-length: the part of the phoneme where it is fully
// itself) and, per articulator group g (lips and jaw; tongue), a dominance
//
//     D_ig(t) = alpha_vg * exp(-theta_v * tau) * (1 - (tau / tau_max)^2)^2,
//     tau = max(0, |t - c_i| - p_i),  D = 0 for tau >= tau_max,
//
// which rises towards the phoneme, holds over its plateau and falls after it, overlapping
// its neighbours. The mouth at time t is the dominance-weighted mean of the targets'
// low-level FAP values (the viseme table of player/drive, drive::HighLevelTable):
//
//     F_f(t) = sum_i D_ig(t) T_if / sum_i D_ig(t)      for FAP f of group g.
//
// alpha says how much a viseme insists on its shape: bilabials and labiodentals insist
// strongly on the lips (the lips must meet or touch the teeth whatever the vowels around
// them), alveolars and velars hardly (their lips and jaw take the shape of the
// neighbouring vowels, as in real speech) but strongly on the tongue. The finite support
// tau_max keeps a long pause exactly at rest. Gaps between the phonemes, and the time
// before the first and after the last, are silence.
#pragma once

#include <span>
#include <vector>

#include "m4face/drive/fap_values.h"
#include "m4face/drive/high_level.h"
#include "m4face/speech/phoneme_timeline.h"

namespace m4face::speech {

struct VisemeTarget {
  int viseme = 0;  // 0..14
  double start_s = 0;
  double end_s = 0;
};

// The targets of a timeline covering [0, duration_s]: transparent phonemes give their
// time to their neighbours, a diphthong's first viseme takes 60% of it and its glide the
// rest, gaps and the ends are silence (viseme 0). Segments must be in time order.
std::vector<VisemeTarget> viseme_targets(std::span<const PhonemeSegment> phonemes,
                                         double duration_s);

// The articulator groups the dominance is computed for.
enum class Articulator : int { kLipsJaw = 0, kTongue = 1 };
// The FAPs a viseme moves: jaw and lips (3-18, 51-60) and the tongue (43-47).
bool is_mouth_fap(int fap);
Articulator articulator_of(int fap);

struct Dominance {
  double alpha[2];  // by Articulator
  double theta;     // 1/s
};
// The dominance parameters of viseme 0..14 (see src/coarticulation.cpp for the values).
const Dominance& viseme_dominance(int viseme);
inline constexpr double kDominanceSupport = 0.25;  // tau_max, seconds

class Coarticulation {
 public:
  // `table` must outlive the object.
  Coarticulation(std::vector<VisemeTarget> targets, const drive::HighLevelTable& table);

  // Writes the mouth FAPs (is_mouth_fap) at time t into `out`; other FAPs are untouched.
  void evaluate(double t, drive::FapValues& out) const;
  // The share of the lips' dominance that belongs to bilabial (PP) targets at t, 0..1: how
  // firmly the lips must be closed (an expression's mouth opening yields to it).
  double closure(double t) const;

  const std::vector<VisemeTarget>& targets() const { return targets_; }

 private:
  double dominance(size_t i, Articulator g, double t) const;
  // The targets whose dominance can be non-zero at t.
  std::pair<size_t, size_t> window(double t) const;

  std::vector<VisemeTarget> targets_;
  const drive::HighLevelTable& table_;
};

}  // namespace m4face::speech
