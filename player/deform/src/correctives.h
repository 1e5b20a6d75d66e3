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
// The rule, per frame: for each shape D (a channel c and a direction, its limit L), with
// the channel's input x (same sign as L), t = min(x / L, 1), and its gate g: the triangles
// the DFFD squeezed below the guard's trigger at the limit (its triggers), their smallest
// ratio r1 there and r in this frame before the correction (1 at rest; see fold_guard.h),
//     g = min(t, clamp((1 - r) / (1 - r1), 0, 1)),
//     share = t^2 / sum of t'^2 over the shapes acting on any of its region plans,
//     w = share g^p f(share g^p),  acc(v) = sum_D w D(v),  peak(v) = max_D w |D(v)|,
//     v += min(1, peak(v) / |acc(v)|) acc(v),
// held vertices (the feature points the frame's FAPs move) left out; f fades a shape out
// at small weights: 0 up to 1/1000, 1 from 2/1000, linear between (no switch; of the
// entries that act in a frame, 62% on xface/fear and a third on vreng/jag belong to shapes
// weighing less than 1/1000, a thousandth of their motion at the limit). A single input on its
// own reaches exactly the guard's result at the limit (t = 1). The exponent p is the
// shape's, chosen at load: the largest of 2, 1.5, 1 for which the ramp of the input alone
// squeezes no triangle around the shape below the guard's trigger (FoldGuard::kSqueeze) at
// t = 0.2 ... 0.9 (or below what the guard leaves it at the limit). p = 2: the steps grow
// linearly from 0, the largest about twice the mean (within the 3x of the check), and at
// moderate values (an expression's FAPs) the correction is a quarter of its size or less,
// where nothing folds yet; where the DFFD folds early in the ramp, a smaller p mends it
// there (p = 1: a linear motion, even steps). The cap: where several inputs' shapes meet, their sum
// is no longer than the largest of them (each was made alone; summed they over-correct: anger's
// inner brows tore). What the sum does not mend, the frame's guard still does after it.
//
// Each shape holds only the vertices the guard moved. apply() allocates nothing.
#pragma once

#include <cstddef>
#include <cstdint>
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

  // Adds the shape of `channel` at its positive (negative = false) or negative limit:
  // displacements `delta` (3 per vertex) of the vertices `vertices`, whose region plans are
  // `plans` (bit i: plan i).
  // `exponent`: the shape's weight is g^exponent (above). `triggers`: 3 vertices per
  // triangle, the triangles the DFFD squeezed at the limit, `trigger_q` 3 per triangle its
  // neutral normal over its squared length, `limit_ratio` their smallest ratio there.
  void add(uint32_t channel, bool negative, std::span<const uint32_t> vertices,
           std::span<const double> delta, uint64_t plans, float exponent,
           std::span<const uint32_t> triggers, std::span<const double> trigger_q,
           double limit_ratio);
  // The smallest ratio of shape i's trigger triangles in `x` (stride apart), and its
  // gate g (above) for an input at t.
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
  // Shape i (Deformer::corrective_shape), and each shape's weight w in the last apply()
  // (0 for a shape that did not act, and for all after a weigh() that found none): what
  // the frame added, w times the shape, before the cap where shapes meet. The glTF rig
  // animates its corrective targets with these, so the player and the rig weigh alike.
  CorrectiveShape shape(size_t i) const {
    const Shape& s = shapes_[i];
    return {
        s.channel, s.negative, std::span<const uint32_t>(vertex_).subspan(s.begin, s.end - s.begin),
        std::span<const float>(delta_).subspan(3 * size_t{s.begin}, 3 * size_t{s.end - s.begin})};
  }
  std::span<const double> weights() const { return applied_; }

  // The input's value of `channel` in a frame.
  static double input(const CorrectiveChannel& channel, std::span<const double> displacements,
                      const RigidMotion& rigid);

  // The frame's weight of each shape, from the inputs of Deformer::apply(); true when
  // any is above 0.
  bool weigh(std::span<const double> displacements, const RigidMotion& rigid);
  // Adds the correction weigh() set to `x` (#V positions, `stride` apart, the first three
  // x y z). `held`: #V or null, vertices left alone. Returns how many vertices it moved;
  // changed() lists them, plans() their plans.
  // The float one is the frame loop's (the fast path: each entry's length stored at load,
  // sums in float); the double one is the scalar reference (lengths and sums in double).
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
  // This frame's weight of shape i (gate, share, exponent), 0 when it does not act.
  template <class T>
  double shape_weight(size_t i, const T* x, size_t stride) const;
  void size_scratch();

  struct Shape {
    uint32_t channel = 0;
    bool negative = false;
    uint32_t begin = 0, end = 0;  // entries in vertex_ / delta_
    uint64_t plans = 0;
    float exponent = 2;
    uint32_t trig_begin = 0, trig_end = 0;  // triangles in trig_v_ / trig_q_
    double limit_ratio = 0;
  };
  size_t nv_ = 0;
  std::vector<CorrectiveChannel> channels_;
  std::vector<Shape> shapes_;
  std::vector<uint32_t> vertex_;
  std::vector<float> delta_;      // 3 per entry
  std::vector<float> length_;     // per entry: |delta|, for the fast path
  std::vector<uint32_t> trig_v_;  // 3 per trigger triangle
  std::vector<double> trig_q_;    // 3 per trigger triangle

  // Per-frame scratch, sized with the shapes.
  std::vector<uint32_t> stamp_, touched_;
  std::vector<double> acc_, peak_;     // per vertex: 3, 1 (the reference)
  std::vector<float> acc_f_, peak_f_;  // the same, the fast path's
  std::vector<double> weight_;         // per shape, this frame's t (weigh())
  std::vector<double> applied_;        // per shape, this frame's w (run(), run_fast())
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
