// Corrective shapes (docs/method.md §4, "Corrective shapes"; issues 13 and 15): the fold
// guard's correction of each corrective channel (deformer.h, CorrectiveChannel) alone at
// each of its limits, made at load, applied per frame in proportion to how far each input
// has gone, before the frame's fold guard.
//
// Why: the guard works on one frame, and triggers where a triangle is nearly turned over.
// Along a ramp of one FAP from 0 to its limit the DFFD folds only late (at 37-50 of 50
// steps on the default head), so a vertex the guard corrects stays on the DFFD's path
// until then and is carried the whole correction in the last few steps: a jump of many
// times its mean step (the conformance check fap.continuity). A correction that starts
// with the motion cannot come from one frame; it comes from knowing at load where the
// input ends.
//
// A shape is sampled along its input's own ramp, at t_k = 1/8, 2/8, ... 1 of the limit
// (the guard's correction along a ramp is not s(t) D_limit: where the DFFD folds
// mid-ramp, a multiple of the limit's shape comes too late or in the wrong place, and
// the frame's guard jumps in). Between samples, and from 0 to the first, C(t) is linear
// in t. At load five candidate curves are tried, in this order: the limit's shape D
// scaled by t^2, t^1.5, t (the gate's ramp ratio linear: r_k = 1 - t_k (1 - r_limit));
// the guard's own correction of the channel alone at each sample; the same where a
// sample moves a vertex at least (t_k / t_k+1)^2 of the next sample's, else that share of
// the next one (the fold has not begun there). The first whose ramp, applied as a frame
// applies it, squeezes no triangle around the shape below the guard's trigger (or below
// what the guard leaves at the limit) at t = 0.1 ... 0.95 is taken; if none, the one
// whose worst triangle there is least squeezed.
// The rule, per frame: for each shape (a channel c and a direction, its limit L), with
// the channel's input x (same sign as L), t = min(x / L, 1), and its gate g: the triangles
// the DFFD squeezed at the limit (its triggers) have their smallest ratio r_k at each
// sample before the correction (1 at rest; see fold_guard.h; made non-increasing in t),
// and r in this frame before the correction: g = min(t, the t at which the ramp's ratio
// (piecewise linear through (0, 1), (t_k, r_k)) comes down to r) -- how far the shape's
// own fold has gone, whatever the inputs that make it;
//     share = t^2 / sum of t'^2 over the shapes acting on any of its region plans,
//     w = share f(share |C(g)|max),  acc(v) = sum_D w C_v(g),
//     peak(v) = max_D w |C_v|(g)  (|C_v| interpolated between the samples' lengths),
//     v += min(1, peak(v) / |acc(v)|) acc(v),
// held vertices (the feature points the frame's FAPs move) left out; f fades a shape out
// below 1/1000 of its largest displacement at the limit (0 at 1/1000, 1 from 2/1000, linear
// between: no switch, and most of a real stream's shapes act far below it). A single input
// on its own reaches exactly the guard's result at each sample (at the limit, t = 1). The
// cap: where several inputs' shapes meet, their sum is no longer than the largest of them
// (each was made alone; summed they over-correct: anger's inner brows tore). What the sum
// does not mend, the frame's guard still does after it.
//
// Each shape holds only the vertices the guard moved. apply() allocates nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <span>
#include <vector>

#include "m4face/deform/deformer.h"
#include "m4face/fapu/result.h"

namespace m4face::deform {

class Correctives {
 public:
  Correctives() = default;
  // An empty set of shapes for `channels` over `vertex_count` vertices.
  Correctives(size_t vertex_count, std::vector<CorrectiveChannel> channels);

  // The samples' fractions of the limit t_k (increasing, the last 1).
  static constexpr double kSamples[] = {0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0};
  static constexpr size_t kSampleCount = std::size(kSamples);
  // Adds the shape of `channel` at its positive (negative = false) or negative limit:
  // displacements `delta` (kSampleCount x 3 per vertex: vertex i's at sample k at
  // 3 (kSampleCount i + k)) of the vertices `vertices`, whose region plans are `plans`
  // (bit i: plan i). `triggers`: 3 vertices per triangle, the triangles the DFFD squeezed
  // at the limit, `trigger_q` 3 per triangle its neutral normal over its squared length,
  // `ratio` (kSampleCount) their smallest ratio at each sample.
  void add(uint32_t channel, bool negative, std::span<const uint32_t> vertices,
           std::span<const double> delta, uint64_t plans, std::span<const uint32_t> triggers,
           std::span<const double> trigger_q, std::span<const double> ratio);
  // The smallest ratio of shape i's trigger triangles in `x` (stride apart), and its
  // gate g (above) for an input at t whose triggers' ratio is `ratio`.
  template <class T>
  double trigger_ratio(size_t i, const T* x, size_t stride) const;
  double gate(size_t i, double t, double ratio) const;

  bool empty() const { return shapes_.empty(); }
  size_t shape_count() const { return shapes_.size(); }
  size_t entry_count() const { return vertex_.size(); }
  // Whether `channel` has a shape at its positive (negative = false) or negative limit.
  bool has_shape(uint32_t channel, bool negative) const {
    for (const Shape& s : shapes_)
      if (s.channel == channel && s.negative == negative) return true;
    return false;
  }
  const std::vector<CorrectiveChannel>& channels() const { return channels_; }

  // The input's value of `channel` in a frame.
  static double input(const CorrectiveChannel& channel, std::span<const double> displacements,
                      const RigidMotion& rigid);

  // The frame's weight of each shape, from the inputs of Deformer::apply(); true when
  // any is above 0.
  bool weigh(std::span<const double> displacements, const RigidMotion& rigid);
  // Adds the correction weigh() set to `x` (#V positions, `stride` apart, the first three
  // x y z). `held`: #V or null, vertices left alone. Returns how many vertices it moved;
  // changed() lists them, plans() their plans.
  // The float one is the frame loop's (the fast path: sums in float); the double one is
  // the scalar reference (sums in double, each step written out).
  size_t apply(float* x, size_t stride, const uint8_t* held) { return run_fast(x, stride, held); }
  size_t apply(double* x, size_t stride, const uint8_t* held) { return run(x, stride, held); }
  std::span<const uint32_t> changed() const { return {touched_.data(), changed_count_}; }
  uint64_t plans() const { return plans_; }

  // The cache file's bytes (layout in correctives.cpp) and their reader, which checks
  // everything against the face (vertex count) and the channels and fails on any mismatch.
  std::vector<uint8_t> serialise(uint64_t key) const;
  static Result<Correctives> parse(std::span<const uint8_t> bytes, uint64_t key,
                                   size_t vertex_count,
                                   const std::vector<CorrectiveChannel>& channels);

 private:
  template <class T>
  size_t run(T* x, size_t stride, const uint8_t* held);
  size_t run_fast(float* x, size_t stride, const uint8_t* held);
  void size_scratch();

  struct Shape {
    uint32_t channel = 0;
    bool negative = false;
    uint32_t begin = 0, end = 0;  // entries in vertex_ (kSampleCount each in delta_, length_)
    uint64_t plans = 0;
    uint32_t trig_begin = 0, trig_end = 0;  // triangles in trig_v_ / trig_q_
    double ratio[kSampleCount] = {};        // the triggers' smallest ratio at each sample
    float largest[kSampleCount] = {};       // the largest |D_k(v)| at each sample
  };
  // This frame's weight of shape i and where its input is on the samples: C(g) is
  // (1 - f) D_k-1 + f D_k (D_-1 = 0); w = 0 when the shape does not act.
  struct Weight {
    double w = 0;
    size_t k = 0;
    double f = 0;
  };
  template <class T>
  Weight shape_weight(size_t i, const T* x, size_t stride) const;
  size_t nv_ = 0;
  std::vector<CorrectiveChannel> channels_;
  std::vector<Shape> shapes_;
  std::vector<uint32_t> vertex_;
  std::vector<float> delta_;      // per entry, kSampleCount x 3
  std::vector<float> length_;     // per entry, kSampleCount: |D_k(v)|
  std::vector<uint32_t> trig_v_;  // 3 per trigger triangle
  std::vector<double> trig_q_;    // 3 per trigger triangle

  // Per-frame scratch, sized with the shapes.
  std::vector<uint32_t> stamp_, touched_;
  std::vector<double> acc_, peak_;     // per vertex: 3, 1 (the reference)
  std::vector<float> acc_f_, peak_f_;  // the same, the fast path's
  std::vector<double> weight_;         // per shape, this frame's
  uint32_t mark_ = 0;
  size_t changed_count_ = 0;
  uint64_t plans_ = 0;
};

// The key of a cache file of corrective shapes: the coefficients' key, the channels, the
// shapes' computation version and what the guard ran with.
uint64_t corrective_key(uint64_t coefficient_key, std::span<const CorrectiveChannel> channels,
                        bool eye_clearance);
// "<dir>/m4face-correctives-<key as 16 hex digits>.bin".
std::string corrective_cache_path(const std::string& dir, uint64_t key);

}  // namespace m4face::deform
