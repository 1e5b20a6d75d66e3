// The fold guard: keeps the skin from folding over itself where a frame's DFFD squeezes
// it harder than its control points are spaced (a lip corner pulled past its neighbour, a
// brow or an ear at the range limit). Not part of METHOD.md: this player's answer to the
// folds the weighted DFFD alone still produces at large amplitudes. One solver, one file
// (fold_guard.cpp):
//
// Runs after the regions' DFFD and the lid rotation, before the rigid head motion, on the
// skin of the regions that moved this frame. r_t, a triangle's signed area projected on
// its neutral normal over its neutral area, is 1 at rest and <= 0 turned over. Every
// triangle with r_t < kOnset is a seed; the free vertices are the seeds' movable corners
// and some rings around them (the patch: as many rings as the corners travelled, in edge
// lengths, so that the skin ahead of a point has room for its travel, within
// [kMinRings, kMaxRings], at most kMaxFree vertices). Over the patch it minimises
//
//   F(u) = 1/2 sum_t max(0, kOnset - r_t)^2 + 1/2 kStiffness sum_e |u_i - u_j|^2 / l_e^2
//
// u the change from the DFFD's positions (0 outside the patch), l_e the edge's neutral
// length: the skin bulges out of its surface where it must, the way real skin bunches,
// and keeps the DFFD's shape elsewhere. The penalty and its slope are 0 at kOnset, so the
// correction grows continuously from nothing as a squeeze deepens: a FAP ramp gives a
// smooth motion (no threshold where the guard switches on; the conformance ramp check,
// fap.continuity, measures it). Gauss-Newton steps, each solved by Jacobi-preconditioned
// conjugate gradients with the triangles' gradients computed once per step, backtracking
// until F falls, until F stops falling (converged, not "good enough": a fixed point is
// what makes the result continuous in the input).
//
// Never moved: the feature points a FAP moves this frame (`held`: they keep its
// displacement exactly), border control points, vertices of regions that did not move
// this frame (the FAP's locality), and anything that is not skin; except that a vertex in
// the one-ring of a held point may give way where `give_way` allows it (border points and
// still regions included: the triangles around a moving feature point are its FAP's, the
// conformance probe's locality says the same, and a triangle between a held point and two
// vertices that may not move could never turn back otherwise). gave_way() says which plans
// did.
//
// Bounded in time: kMaxFree free vertices, kSteps Gauss-Newton steps of kCgSteps CG
// iterations. Allocates nothing per frame: every buffer is sized at construction; the
// per-frame work is a screen over the moved plans' triangles and the patch's own arrays.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "simd.h"

namespace m4face::deform {

class FoldGuard {
 public:
  // The ratio below which a triangle's penalty starts (0 above it). Low enough that skin
  // only foreshortened (a lip rolling in, ~0.2-0.5) is left as the DFFD has it.
  static constexpr double kOnset = 0.1;

  FoldGuard() = default;
  // `neutral`: #V by 3. `triangles`: the skin triangles, #T by 3. `movable`: #V, 1 where the
  // guard may move the vertex. `plan`: #V, the index (< 64) of the region plan whose DFFD
  // moves the vertex, or -1. `give_way`: #V or empty, 1 where a vertex next to a held one
  // may move although `movable` or this frame's plans do not let it.
  FoldGuard(std::span<const float> neutral, std::span<const uint32_t> triangles,
            std::span<const uint8_t> movable, std::span<const int8_t> plan,
            std::span<const uint8_t> give_way = {});

  // Relaxes the squeezed skin of the plans in `moved_plans` (bit i: plan i moved) in `x`
  // (#V positions, `stride` values apart, the first three x y z). `held`: #V, or null; a
  // vertex with held[v] != 0 stays. Returns how many vertices it changed; changed() lists
  // them.
  size_t apply(float* x, size_t stride, uint64_t moved_plans, const uint8_t* held = nullptr) {
    return run(x, stride, moved_plans, held);
  }
  size_t apply(double* x, size_t stride, uint64_t moved_plans, const uint8_t* held = nullptr) {
    return run(x, stride, moved_plans, held);
  }
  std::span<const uint32_t> changed() const { return {free_v_.data(), changed_}; }
  // The plans (bit i: plan i) of the changed vertices that are outside `moved_plans`: the
  // ones that gave way next to a held point this frame.
  uint64_t gave_way() const { return gave_way_; }

 private:
  template <class T>
  size_t run(T* x, size_t stride, uint64_t moved, const uint8_t* held);
  template <class T>
  size_t screen(const T* x, size_t stride, uint64_t moved);
  template <class T>
  bool free_vertex(const T* x, size_t stride, uint32_t v, uint64_t moved);
  template <class T>
  void build_patch(const T* x, size_t stride, uint64_t moved, size_t seeds);
  void start_from_fill();
  void solve();
  double energy();
  double ratio_of(const double* a, const double* b, const double* c, size_t t) const;
  float quick_ratio(const float* x, size_t t) const;  // x: 4 floats per vertex, 16-byte aligned
  template <class T>
  double ratio(const T* x, size_t stride, size_t t) const;
  bool next_to_held(uint32_t v) const;
  bool may_move(uint32_t v, uint64_t moved) const;
  uint32_t next_mark(std::vector<uint32_t>& stamps, uint32_t& mark);

  std::vector<double> neutral_;              // #V by 3
  std::vector<uint32_t> tris_;               // #T by 3, the skin triangles with a movable vertex
  std::vector<double> tri_scale_;            // #T by 3: neutral normal / its squared length
  std::vector<V4f> tri_scale4_;              // #T: the same in float, padded
  std::vector<uint64_t> tri_plans_;          // #T: plans of the triangle's vertices
  std::vector<uint32_t> adj_offsets_, adj_;  // #V + 1, the skin one-ring of each vertex
  std::vector<double> edge_w_;               // per entry of adj_: 1 / neutral length^2
  std::vector<uint32_t> vt_offsets_, vt_;    // #V + 1, the guard's triangles around each vertex
  std::vector<uint8_t> movable_, give_way_;
  std::vector<int8_t> plan_;
  size_t max_free_ = 0, max_tris_ = 0;

  // Per-frame state, sized at construction.
  const uint8_t* held_ = nullptr;
  uint64_t gave_way_ = 0;
  size_t changed_ = 0;
  double r_min_ = 0;                    // the deepest seed's ratio
  std::vector<uint32_t> stamp_, slot_;  // #V: in the patch this frame (stamp_ == mark_), its slot
  std::vector<uint32_t> tri_stamp_;     // #T
  uint32_t mark_ = 0, tri_mark_ = 0;
  std::vector<uint32_t> seeds_;  // triangles below kOnset
  std::vector<double> seed_r_;   // and their ratios
  std::vector<uint32_t> front_;  // the freedom's spreading queue
  // The patch: slots [0, free_) are free, [free_, slots_) their fixed neighbours.
  size_t free_ = 0, slots_ = 0, ptri_count_ = 0;
  std::vector<uint32_t> free_v_;         // slot -> vertex
  std::vector<double> p_, ref_;          // per slot: position, the DFFD's
  std::vector<double> rho_, anchor_;     // per free slot: freedom, pull to the DFFD's place
  std::vector<uint32_t> ptri_;           // the patch's triangles (a free corner)
  std::vector<int32_t> pcorner_;         // per patch triangle, 3 slots
  std::vector<uint32_t> pedge_offsets_;  // per free slot: its edges in pedge_
  std::vector<int32_t> pedge_;           // the neighbour's slot (free or fixed)
  std::vector<double> pedge_w_;          // kStiffness / l^2
  std::vector<double> grad_r_;           // per patch triangle, 9: d r / d corners
  std::vector<double> resid_;            // per patch triangle: kOnset - r, 0 when inactive
  std::vector<double> g_, d_, r_, z_, s_, hs_, diag_, start_;  // per free slot x 3 (diag: x 1)
};

}  // namespace m4face::deform
