// The fold guard: keeps the skin from folding over itself where a frame's DFFD squeezes
// it harder than its control points are spaced (a lip corner pulled past its neighbour,
// a brow or an ear at the range limit). Not part of docs/method.md's DFFD: this player's
// answer to the folds the weighted DFFD alone produces at large amplitudes.
//
// Runs after the regions' DFFD and the lid rotation, before the rigid head motion, on the
// skin of the regions that moved this frame. One solver, on one patch, in one pass
// (fold_guard.cpp has the formulas):
//
//   r_t    a triangle's signed area projected on its neutral normal, over its neutral
//          area: 1 at rest, 0 flat, < 0 turned over;
//   phi_t  how squeezed it is: 0 at or above kOnset, rising smoothly to 1 at kFull;
//   rho_v  a vertex's freedom: phi of its squeezed triangles, less kFalloff per ring away
//          from them (the largest such value; 0 outside the patch);
//
//   the patch's positions p minimise
//     F(p) = sum_t psi(kOnset - r_t)                            (lift squeezed triangles)
//          + 1/2 kStiffness sum_e |d_e|^2 / l_e^2              (keep the DFFD's shape)
//          + 1/2 sum_v kappa_v |p_v - x_v|^2,  kappa_v = kAnchor S_v (1 - rho_v) / rho_v
//   psi a C2 penalty that is 0 above kOnset (its curvature grows from 0 over kSoft); d_e
//   the change of edge e from the DFFD x, l_e its neutral length; S_v the edge term's
//   stiffness at v. Gauss-Newton, a fixed number of steps of a fixed number of Jacobi-
//   preconditioned conjugate-gradient iterations, each step scaled to at most kMaxStep
//   edge lengths, from the DFFD.
//
// The rule this applies (the conformance check fap.continuity judges it): the guard's
// result is a continuous function of the DFFD's positions, so a FAP ramp gives a
// continuous motion, and it starts acting early. Every term fades in: a triangle
// crossing kOnset adds no penalty, no curvature and frees no vertex (rho = 0 pins it:
// kappa is infinite); a vertex enters the patch pinned and is freed gradually; no
// threshold, retry, branch or iteration count depends on the frame's values (only which
// plans moved). kOnset is far above the fold, so that on a ramp from 0 to a limit that
// folds, the correction grows over most of the ramp: a vertex the DFFD barely moves and
// the guard moves never takes its whole correction in the last few steps (the check
// compares each vertex's largest step with its mean step).
//
// Never moved: the feature points a FAP moves this frame (`held`: they keep its
// displacement exactly), border control points, vertices of regions that did not move
// this frame (the FAP's locality), and anything that is not skin, except where a vertex
// may give way next to a held point (`give_way`: the triangles around a moving feature
// point are its FAP's; a triangle between a held point and vertices that may not move
// could not turn back otherwise). A feature point whose FAPs are neutral is skin like any
// other here.
//
// One instance per Deformer; apply() allocates nothing. Only the screen looks at every
// triangle of the moved plans (a float test each); the solver works on the patch. Its
// time is bounded by the patch size (kMaxFree vertices) and the fixed iteration counts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "simd.h"

namespace m4face::deform {

class FoldGuard {
 public:
  // The ratio below which a triangle counts as squeezed (see above).
  static constexpr double kOnset = 0.4;

  FoldGuard() = default;
  // `neutral`: #V by 3. `triangles`: the skin triangles, #T by 3. `movable`: #V, 1 where the
  // guard may move the vertex. `plan`: #V, the index (< 64) of the region plan whose DFFD
  // moves the vertex, or -1.
  // `give_way`: #V or empty, 1 where the guard may move a vertex next to a held one
  // although `movable` or this frame's plans do not let it (border points, still regions).
  FoldGuard(std::span<const float> neutral, std::span<const uint32_t> triangles,
            std::span<const uint8_t> movable, std::span<const int8_t> plan,
            std::span<const uint8_t> give_way = {});

  // Relaxes the squeezed skin of the plans in `moved_plans` (bit i: plan i moved) in
  // `x` (#V positions, `stride` values apart, the first three x y z). `held`: #V, or
  // null; a movable vertex with held[v] != 0 stays this frame (the deformer holds the
  // feature points its FAPs move). Returns how many vertices it may have changed;
  // changed() lists them.
  size_t apply(float* x, size_t stride, uint64_t moved_plans, const uint8_t* held = nullptr) {
    return run(x, stride, moved_plans, held);
  }
  size_t apply(double* x, size_t stride, uint64_t moved_plans, const uint8_t* held = nullptr) {
    return run(x, stride, moved_plans, held);
  }
  std::span<const uint32_t> changed() const { return {changed_.data(), changed_count_}; }
  // The plans (bit i: plan i) of the changed vertices that are outside `moved_plans`: the
  // ones that gave way next to a held point this frame.
  uint64_t gave_way() const { return gave_way_; }

 private:
  template <class T>
  size_t run(T* x, size_t stride, uint64_t moved, const uint8_t* held);
  template <class T>
  double ratio(const T* x, size_t stride, size_t t) const;
  double ratio_of(const double* a, const double* b, const double* c, size_t t) const;
  float quick_ratio(const float* x, size_t t) const;  // x: 4 floats per vertex, 16-byte aligned
  // May the guard move v this frame?
  bool free_able(uint32_t v, uint64_t moved) const;
  template <class T>
  bool pass(T* x, size_t stride, uint64_t moved, bool at_frame);
  template <class T>
  void build_patch(const T* x, size_t stride, uint64_t moved);
  template <class T>
  void solve(const T* x, size_t stride);
  template <class T>
  double fold_amplitude(const T* x, size_t stride, size_t t, double* b, double* c) const;
  // Vertex v's coordinate k at mu_ times the frame's motion.
  template <class T>
  double at(const T* x, size_t stride, uint32_t v, size_t k) const {
    const double n = neutral_[3 * v + k];
    return n + mu_ * (double(x[stride * v + k]) - n);
  }
  double mu_ = 1;
  const double* pos(uint32_t v, const double* fixed) const {
    return stamp_[v] == mark_ ? &p_[3 * slot_[v]] : fixed;
  }

  std::vector<double> neutral_;          // #V by 3
  std::vector<uint32_t> tris_;           // #T by 3, skin triangles with a vertex that may move
  std::vector<double> tri_scale_;        // #T by 3: neutral normal / its squared length
  std::vector<V4f> tri_scale4_;          // #T: the same in float, padded
  std::vector<uint64_t> tri_plans_;      // #T: plans of the triangle's vertices
  std::vector<uint32_t> adj_off_, adj_;  // #V + 1, the skin one-ring of each vertex (CSR)
  std::vector<uint32_t> vt_off_, vt_;    // #V + 1, the guard's triangles around each vertex
  std::vector<double> edge_w_;           // per entry of adj_: 1 / squared neutral length
  std::vector<double> step_len_;         // #V: the mean neutral edge length at v
  std::vector<uint8_t> movable_, give_way_;
  std::vector<int8_t> plan_;

  // Per-frame scratch, sized at construction.
  const uint8_t* held_ = nullptr;
  uint64_t gave_way_ = 0;
  uint32_t mark_ = 0, ring_mark_ = 0, tri_mark_ = 0;
  std::vector<uint32_t> stamp_, slot_, ring_stamp_, tri_stamp_;
  size_t free_ = 0, low_count_ = 0, tri_count_ = 0;
  std::vector<uint32_t> changed_, changed_stamp_;  // the frame's changed vertices
  uint32_t changed_mark_ = 0;
  size_t changed_count_ = 0;
  std::vector<uint32_t> free_v_;            // the patch's vertices, in order of entry
  std::vector<uint32_t> low_;               // this frame's squeezed triangles
  std::vector<double> phi_, phi2_;          // per entry of low_: its phi (first B, C)
  std::vector<uint32_t> front_, next_;      // the freedom's breadth-first frontiers
  std::vector<uint32_t> ptris_;             // the triangles with a corner in the patch
  std::vector<double> rho_, kappa_;         // per slot
  std::vector<double> p_, ref_, g_, diag_;  // per slot, 3 (diag_: 1)
  std::vector<double> d_, r_, z_, s_, hs_;  // per slot, 3: the CG's vectors
  std::vector<double> tri_grad_, tri_c_;    // per entry of ptris_: d r / d corners (9), psi''
  std::vector<uint32_t> e_off_;             // per slot + 1: its edges in e_*
  std::vector<int32_t> e_slot_;             // the neighbour's slot, -1 fixed
  std::vector<double> e_w_, e_pos_;         // stiffness x 1 / l^2; a fixed neighbour's x
};

template <class T>
double FoldGuard::ratio(const T* x, size_t stride, size_t t) const {
  double p[3][3];
  for (size_t c = 0; c < 3; ++c) {
    const T* q = x + stride * tris_[3 * t + c];
    for (size_t k = 0; k < 3; ++k) p[c][k] = double(q[k]);
  }
  return ratio_of(p[0], p[1], p[2], t);
}

}  // namespace m4face::deform
