// Synthetic FAP frame streams for the FBA codec tests, fuzz seeds and benchmark (no
// test framework needed).
#pragma once

#include <algorithm>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "m4face/codec/fba.h"
#include "m4face/fapu/tables.h"

namespace m4face::codec::fba_test {

// The largest magnitude of low-level FAP `fap` the tests drive it to: the Table C-1
// intra range times QP (spec §1.2); with fap_quant 0 values are not quantised and the
// 5-bit min/max field allows at most 1860, so the unquantised range is the limit.
inline int32_t range_limit(int fap, int fap_quant) {
  const fapu::FapInfo& info = fapu::fap(fap);
  return fap_quant == 0 ? info.i_max : info.i_max * info.qp;
}

inline FapFrame frame_with(int64_t number, double fps = 25.0) {
  FapFrame f;
  f.frame_number = number;
  f.time_s = static_cast<double>(number) / fps;
  return f;
}

// Every low-level FAP at +limit, -limit, 0 and mixed signs, in one mask.
inline std::vector<FapFrame> range_limit_frames(int fap_quant) {
  std::vector<FapFrame> frames;
  for (int n = 0; n < 8; ++n) {
    FapFrame f = frame_with(n);
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
      const int32_t lim = range_limit(fap, fap_quant);
      const int32_t pattern[8] = {lim, -lim, 0, lim, (fap % 2) ? lim : -lim, -lim, lim / 2, 0};
      f.set(fap, pattern[n]);
    }
    frames.push_back(f);
  }
  return frames;
}

// FAP 1 and FAP 2 with every select, a sweep of blends/intensities and every flag.
inline std::vector<FapFrame> high_level_frames() {
  std::vector<FapFrame> frames;
  int64_t n = 0;
  for (int s1 = 0; s1 <= 14; ++s1) {
    for (int b = 0; b <= 63; b += 9) {
      FapFrame f = frame_with(n++);
      f.mask[0] = FapMask::kPresent;
      f.viseme = {s1, 14 - s1, (b + s1) % 64, (b / 9) % 2 == 1};
      f.mask[1] = FapMask::kPresent;
      const int e1 = (s1 + b) % 7, e2 = (s1 * 3 + 1) % 7;
      f.expression = {e1, 63 - (b + s1) % 64, e2, (b * 2 + s1) % 64, s1 % 2 == 0, b % 2 == 1};
      f.set(3, 40 * s1);
      f.set(48, -170 * b);
      frames.push_back(f);
    }
  }
  // The sub-field extremes.
  for (int v : {0, 63, 0, 63, 31, 32, 1, 62}) {
    FapFrame f = frame_with(n++);
    f.mask[0] = FapMask::kPresent;
    f.viseme = {v % 15, 14 - v % 15, v, true};
    f.mask[1] = FapMask::kPresent;
    f.expression = {v % 7, v, 6 - v % 7, 63 - v, true, false};
    frames.push_back(f);
  }
  return frames;
}

// Masks that change (group types 0, 1, 2 with kInterpolate, 3) and frame gaps that need
// number_of_frames_to_skip continuation groups (gaps of 14, 15, 16 and 69).
inline std::vector<FapFrame> changing_mask_frames() {
  std::vector<FapFrame> frames;
  const int64_t numbers[] = {0, 1, 2, 3, 18, 34, 51, 52, 53, 123, 124, 125, 126, 127, 140};
  int i = 0;
  for (int64_t number : numbers) {
    FapFrame f = frame_with(number);
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
      const int phase = (i / 3 + fap) % 5;
      if (phase == 0) f.set(fap, ((fap * 37 + i * 11) % 200) - 100);
      if (phase == 1 && i % 2) f.mask[static_cast<size_t>(fap - 1)] = FapMask::kInterpolate;
      if (phase >= 3) f.set(fap, (i * 7) % 50);
    }
    if (i % 4 == 1) {
      f.mask[0] = FapMask::kPresent;
      f.viseme = {i % 15, 3, 40, false};
    }
    if (i % 5 == 2) f.mask[1] = FapMask::kInterpolate;
    if (i == 6) {  // one frame with nothing transmitted at all
      f.mask.fill(FapMask::kAbsent);
      f.value.fill(0);
    }
    frames.push_back(f);
    ++i;
  }
  return frames;
}

// A long random walk with occasional jumps (predictive ranges, forced intra planes).
inline std::vector<FapFrame> random_walk_frames(int count, unsigned seed, int fap_quant) {
  std::mt19937 rng(seed);
  std::vector<FapFrame> frames;
  std::vector<int64_t> v(69, 0);
  for (int n = 0; n < count; ++n) {
    FapFrame f = frame_with(n);
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
      const int64_t lim = range_limit(fap, fap_quant);
      const int64_t qp = fapu::fap(fap).qp;
      int64_t step = static_cast<int64_t>(rng() % 7) - 3;
      if (rng() % 50 == 0) step = static_cast<int64_t>(rng() % 2001) - 1000;
      v[static_cast<size_t>(fap)] =
          std::clamp<int64_t>(v[static_cast<size_t>(fap)] + step * qp, -lim, lim);
      if (fap % 3 != 0) f.set(fap, static_cast<int32_t>(v[static_cast<size_t>(fap)]));
    }
    frames.push_back(f);
  }
  return frames;
}

// Mostly symmetric faces, for interpolated pairs: a random walk on the left FAPs of the
// left/right pairs and on the inner lips; the right FAPs follow (exactly up to FAP 30,
// within the coding tolerance after) and the outer lips copy the inner ones, except in every
// `asymmetric_every`-th frame (0: never), where FAP 20 and FAP 56 break away. FAP 7 is
// absent while its counterpart 6 is present, so FAP 9 (a pair in FAP 7's group) must
// still be coded: leaving it out would make FAP 7 "interpolate" and filled from 6.
inline std::vector<FapFrame> symmetric_frames(int count, unsigned seed, int fap_quant,
                                              int asymmetric_every) {
  std::mt19937 rng(seed);
  std::vector<FapFrame> frames;
  std::vector<int64_t> v(69, 0);
  for (int n = 0; n < count; ++n) {
    FapFrame f = frame_with(n);
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
      const int right = fapu::lr_counterpart(fap);
      if ((right != 0 && right < fap) || (fap >= 51 && fap <= 60) || fap == 7) continue;
      const int64_t lim = range_limit(fap, fap_quant) / 2;
      const int64_t qp = fapu::fap(fap).qp;
      const int64_t step = static_cast<int64_t>(rng() % 41) - 20;
      const size_t i = static_cast<size_t>(fap);
      v[i] = std::clamp<int64_t>(v[i] + step * qp, -lim, lim);
      f.set(fap, static_cast<int32_t>(v[i]));
      const int32_t tol = fba_tolerance(fap, fap_quant);
      if (right != 0 && right != 7) {
        // Pairs from FAP 31 on: off by up to a tolerance, so whether the right FAP can be
        // left out depends on how its counterpart was quantised.
        const int32_t off =
            tol == 0 || fap < 31 ? 0 : static_cast<int32_t>(rng() % (2 * tol + 1)) - tol;
        f.set(right, static_cast<int32_t>(v[i]) + off);
      }
    }
    for (int inner = 4; inner <= 13; ++inner) {
      const int outer = fapu::lip_counterpart(inner);
      if (outer != 0 && inner != 7) f.set(outer, f.get(inner));
    }
    f.set(54, f.get(53));
    if (asymmetric_every > 0 && n % asymmetric_every == asymmetric_every - 1) {
      f.set(20, f.get(19) + 200);
      f.set(56, f.get(9) - 100);
    }
    frames.push_back(f);
  }
  return frames;
}

}  // namespace m4face::codec::fba_test
