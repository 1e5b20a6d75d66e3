// The fold guard: keeps the skin from folding over itself where a frame's DFFD squeezes
// it harder than its control points are spaced (a lip corner pulled past its neighbour,
// a brow or an ear at the range limit). Not part of METHOD.md: this player's answer to
// the folds the weighted DFFD alone produces at large amplitudes.
//
// Runs after the regions' DFFD and the lid rotation, before the rigid head motion, on
// the skin of the regions that moved this frame. A triangle whose signed area, projected
// on its neutral normal, falls below kSqueeze of its neutral area is squeezed. Its
// movable corners and kRings rings around them form a patch, whose displacements u are
// replaced by a thin-plate fill: the minimum of sum_r |(L u)_r|^2 over the rows r (the
// patch's vertices and the held feature points next to them), L the mean-value-weighted
// Laplacian of the neutral skin, the skin around the patch fixed (conjugate gradients,
// matrix-free). Mean-value weights reproduce linear fields on flat rings, so rigid and
// evenly stretching motion passes through the fill unchanged however unevenly the mesh
// is tessellated. The fill is blended with the DFFD by sigma, 0 at kSqueeze and 1 at
// half of it, so that over an animation the guard fades in instead of popping.
//
// Then each triangle around the patch is reviewed: one still squeezed makes the patch
// grow around it (rings doubling, at full strength, a few rounds, while the count of such
// triangles falls); where the patch cannot grow, vertices of triangles the fill itself
// squeezed go back to the DFFD for a last fill. The round that leaves the fewest
// triangles turned over stays, and none if none leaves fewer than the DFFD (do no harm).
//
// A thin plate mends a fold around a held point exactly but overshoots where a squeeze
// has to spread wide (a brow pushed down onto the lid); so when skin is still turned over
// after it, the whole procedure runs again from the DFFD with a membrane term added,
// mu sum_edges |u_i - u_j|^2, and the fill that leaves fewer triangles turned over stays.
//
// The untangler (fold_untangle.cpp) lifts turned-over (or nearly) triangles by a penalty
// on their ratios, Gauss-Newton, the skin free to bulge out of its surface, changing the
// rest as little as it can. It runs first, from the DFFD; only where it leaves skin turned
// over do the fills above run, and then the untangler again after them (a fill is linear
// in the displacements: where a point travels further than the skin ahead of it is wide,
// every fill folds that skin, however large its patch).
//
// What makes the guarded output jump on a FAP ramp (fap.continuity; measured with
// bench/guard_ramp --trace, which logs FoldGuardTrace per step): on the default head the
// untangler's first pass alone ran at both steps of the jump in 73 of the 87 failing ramps
// with the corrective shapes off and 26 of 34 with them on; the jumping vertex entered its
// free set at that step (40 of 87) or stayed in it while its correction changed by half the
// step or more (39 of 87; 16 of 34 on). Its Gauss-Newton stops at the 40-step cap in such
// frames, but run to convergence (up to 200 steps: 85 / 38 failures) the minimum still jumps with
// the same free set (raise_b_lip_lm -1860, correctives on, step 24: lip vertex 678's correction
// 0.61 -> 1.73 mm and back at step 28): the energy is not convex, and each frame started from the
// DFFD. A trigger that fades in (the untangler's result blended in by a smoothstep of the deepest
// squeeze) changed none of that; see the reverted experiment 0a885f5 for its figures and the
// variants'. What helps is a continuation: the untangler's first solve takes its input from the
// neutral face to the frame's in stages (fold_untangle.cpp, kStages), so that every frame of a
// ramp follows the same branch from rest (with the corrective shapes on, failures 34 -> 12 on
// the default head, 41 -> 33 procedural, 22 -> 13 coarse; off, 87 -> 85, 76, 74 -> 72: there
// the jumps are the guard's whole correction arriving in the last steps of the ramp).
//
// Where a triangle between a held point and vertices that may not move stays turned over,
// the untangler's last pass lets the held point's one-ring give way (border points and
// regions that did not move included; gave_way() says which plans): the triangles around
// a moving feature point are its FAP's (the conformance probe's locality says the same).
//
// Otherwise never moved: the feature points a FAP moves this frame (they keep its
// displacement exactly: `held`), border control points, vertices of regions that did not
// move this frame (the FAP's locality), and anything that is not skin. A feature point whose FAPs
// are neutral is skin like any other here: at the range limits one FAP's point can pass
// another's (raise_ear pulls the top of the ear below its lobe, 10.3, which pull_ear
// moves), and the skin between them can only stay unfolded if the second point gives way.
//
// The guard walks the skin through a face::Topology (topology.h) of the triangles it is
// given, built once in the constructor: their one-rings (the Laplacian's rows, the
// patches' growth, the untangler's edges) and each vertex's triangles (corners / 3). Its
// own, not the face's: it is given the skin triangles only (the deformer's subset, or a test's
// sheet), and a skin vertex's ring must not reach into eyes or teeth through a triangle
// the subset left out, nor its triangles be mixed with theirs; the guard's triangle t is
// the subset's triangle t, so the corners index its per-triangle arrays directly. One
// build at load, linear in the skin. (A triangle that names a vertex twice, which the
// face loader drops, gives no edge from the vertex to itself, as the guard's own
// adjacency used to; everything else, and so every result on a loaded face, is as it
// was.)
//
// One instance per Deformer; apply() allocates nothing. Only the screen looks at every
// triangle of the moved plans (a float test each); everything after it works on the
// squeezed triangles it found and the patches around them. Its time is bounded by the patch
// size limit and the solvers' iteration limits: at most two fills of four rounds of 250
// conjugate-gradient steps over 1500 vertices (fold_guard.cpp), then at most three
// untangling passes over 1200 vertices, of 11 x 40 + 2 x 40 Gauss-Newton steps
// (fold_untangle.cpp: the stages of the continuation and its fallback, then two growths).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "m4face/face/topology.h"
#include "m4face/face/vec3.h"
#include "simd.h"

namespace m4face::deform {

// What one apply() did, for diagnosis (tests/conformance/guard_ramp.cpp logs it per step
// of a FAP ramp): set_fold_guard_trace() points the calling thread's guards at a record
// that each apply() overwrites; null (the default) records nothing.
struct FoldGuardTrace {
  uint32_t squeezed = 0;            // triangles below kSqueeze at the screen
  double sigma = 0;                 // the fills' strength from the deepest squeeze
  bool stuck_only = false;          // nothing to fill; only giving way could help
  bool untangled_first = false;     // the first untangling left nothing turned over (done)
  int fills = 0;                    // fill attempts made (0: none)
  int fill_rounds[2] = {0, 0};      // rounds of each attempt
  uint32_t fill_patch[2] = {0, 0};  // its patch size at the end
  long fill_net[2] = {0, 0};        // its change in triangles turned over
  int fill_kept = -1;               // the attempt kept (-1: none, the DFFD)
  int untangle_calls = 0;           // untangle() calls that kept something
  int untangle_pass = -1;           // the last kept call's pass (2: the give-way pass)
  uint32_t untangle_free = 0;       // its free set
  int untangle_steps = 0;           // Gauss-Newton steps of every untangling pass
  int untangle_restarts = 0;        // continuations that left skin turned over (solved from x)
  uint64_t gave_way = 0;
  uint32_t changed = 0;  // vertices changed (patch_size_)
  // Set by the caller: a vertex whose correction this apply() records (its input position,
  // and how far the guard moved it from there, in model units).
  uint32_t watch = UINT32_MAX;
  double watch_in[3] = {0, 0, 0};
  double watch_moved = 0;
};
void set_fold_guard_trace(FoldGuardTrace* trace);
namespace detail {
extern thread_local FoldGuardTrace* fold_guard_trace;  // set_fold_guard_trace's
}

class FoldGuard {
 public:
  // A triangle counts as squeezed below this signed projected area ratio: nearly turned
  // over. (At 0.1 or 0.25 the guard also reshaped skin that was only strongly foreshortened,
  // such as a lip rolling in, and streams that never folded, xface/joy.fap, disgust.fap,
  // gained jumps of up to 1 cm; at 0.02 they are left exactly as the DFFD has them.)
  static constexpr double kSqueeze = 0.02;
  // The untangler's free set's size limit (fold_untangle.cpp), in vertices.
  static constexpr size_t kUntangleMaxFree = 1200;

  FoldGuard() = default;
  // `neutral`: #V by 3. `triangles`: the skin triangles, #T by 3. `movable`: #V, 1 where the
  // guard may move the vertex. `plan`: #V, the index (< 64) of the region plan whose DFFD
  // moves the vertex, or -1.
  // `give_way`: #V or empty, 1 where the untangler may move a vertex next to a held one
  // although `movable` or this frame's plans do not let it (border points, still regions).
  FoldGuard(std::span<const float> neutral, std::span<const uint32_t> triangles,
            std::span<const uint8_t> movable, std::span<const int8_t> plan,
            std::span<const uint8_t> give_way = {});

  // Relaxes the squeezed skin of the plans in `moved_plans` (bit i: plan i moved) in
  // `x` (#V positions, `stride` values apart, the first three x y z). `held`: #V, or
  // null; a movable vertex with held[v] != 0 stays this frame (the deformer holds the
  // feature points its FAPs move). Returns how many vertices it changed; changed() lists
  // them.
  size_t apply(float* x, size_t stride, uint64_t moved_plans, const uint8_t* held = nullptr) {
    return run(x, stride, moved_plans, held);
  }
  size_t apply(double* x, size_t stride, uint64_t moved_plans, const uint8_t* held = nullptr) {
    return run(x, stride, moved_plans, held);
  }
  std::span<const uint32_t> changed() const { return {patch_.data(), patch_size_}; }
  // The plans (bit i: plan i) of the changed vertices that are outside `moved_plans`: the
  // ones that gave way next to a held point this frame.
  uint64_t gave_way() const { return gave_way_; }
  // The untangling stage (fold_untangle.cpp) on or off; on by default. Off only to show
  // what the fills alone leave.
  void set_untangle(bool on) { untangle_on_ = on; }

 private:
  template <class T>
  size_t run(T* x, size_t stride, uint64_t moved_plans, const uint8_t* held);
  template <class T>
  long attempt(T* x, size_t stride, uint64_t moved, size_t seeds, double sigma, double membrane);
  double ratio_of(const double* a, const double* b, const double* c, size_t t) const;
  float quick_ratio(const float* x, size_t t) const;  // x: 4 floats per vertex, 16-byte aligned
  template <class T>
  double ratio(const T* x, size_t stride, size_t t) const;
  bool movable_now(uint32_t v, uint64_t moved) const {
    return movable_[v] && !(held_ && held_[v]) && ((moved >> plan_[v]) & 1);
  }
  bool next_to_held(uint32_t v) const {
    for (uint32_t e = topo_.ring_offsets[v]; e < topo_.ring_offsets[v + 1]; ++e)
      if (held_[topo_.ring[e]]) return true;
    return false;
  }
  // The untangler's candidate triangles (cand_): the screen's squeezed ones (low_) and
  // those around the vertices changed since (patch_), in triangle order.
  void untangle_candidates();
  void new_patch();  // an empty patch (changed() lists nothing until add())
  void add(uint32_t v);
  void laplacian_weights();
  uint32_t next_mark();
  template <class T>
  void load(const T* x, size_t stride, size_t from);
  void grow(size_t front_size, int rings, uint64_t moved);
  template <class T>
  void relax(const T* x, size_t stride);
  template <class T>
  double ratio_before(const T* x, size_t stride, size_t t) const;
  template <class T>
  size_t review(T* x, size_t stride, uint64_t moved, bool freeze, size_t* made,
                size_t* flipped_before, size_t* flipped_after);
  template <class T>
  size_t snapshot(const T* x, size_t stride, std::vector<uint32_t>& v,
                  std::vector<double>& p) const;
  template <class T>
  void undo(T* x, size_t stride) const;
  // The untangler (fold_untangle.cpp): returns how many vertices it moved. With
  // `only_if_clean` (the first try, before the fills) it keeps its result only if nothing
  // is left turned over, and does not let skin give way; `clean` says which it was.
  template <class T>
  size_t untangle(T* x, size_t stride, uint64_t moved, bool only_if_clean = false,
                  bool* clean = nullptr);
  template <class T>
  long un_pass(const T* x, size_t stride, uint64_t moved, int rings);
  template <class T>
  const double* un_pos(const T* x, size_t stride, uint32_t v, double* tmp) const;
  template <class T>
  double un_ratio(const T* x, size_t stride, size_t t) const;
  template <class T>
  void un_grow(const T* x, size_t stride, uint64_t moved, bool first, int rings);
  template <class T>
  double un_energy(const T* x, size_t stride, size_t* flipped, size_t* low) const;
  // The untangler's: movable_now, or next to a held point and allowed to give way. Notes
  // in un_gw_seen_ a vertex that giving way alone would free (where a pass meets none, the
  // same pass allowed to give way does exactly what it did).
  bool un_movable(uint32_t v, uint64_t moved);
  // Corner c (0-2) of the i-th triangle of un_tris_: its free slot's position or, fixed,
  // its position in x (un_grow keeps both for the pass).
  const double* un_corner(size_t i, size_t c) const {
    const int32_t s = un_tri_slot_[3 * i + c];
    return s >= 0 ? &un_p_[3 * static_cast<size_t>(s)] : &un_tri_pos_[9 * i + 3 * c];
  }
  bool is_free(uint32_t v) const { return stamp_[v] == frame_ && !frozen_[slot_[v]]; }
  bool untangle_on_ = true;

  std::vector<double> neutral_;      // #V by 3
  std::vector<uint32_t> tris_;       // #T by 3, the skin triangles (tri_plans_ 0: none it may move)
  std::vector<double> tri_scale_;    // #T by 3: neutral normal / its squared length
  std::vector<V4f> tri_scale4_;      // #T: the same in float, padded
  std::vector<uint64_t> tri_plans_;  // #T: plans of the triangle's vertices
  // The skin's one-rings (ring) and each vertex's triangles (corners / 3), over tris_.
  face::Topology topo_;
  std::vector<uint8_t> movable_, give_way_;
  std::vector<int8_t> plan_;
  uint64_t gave_way_ = 0;     // this frame's
  bool un_give_way_ = false;  // this untangling pass may use give_way_

  // Per-frame scratch, sized at construction.
  std::vector<uint32_t> stamp_, slot_, tri_stamp_, ring_stamp_;
  uint32_t frame_ = 0, ring_mark_ = 0, tri_mark_ = 0;
  const uint8_t* held_ = nullptr;          // this frame's
  double membrane_ = 0;                    // this fill's membrane weight
  size_t remaining_ = 0;                   // triangles turned over after the last attempt
  std::vector<uint32_t> seeds_, saved_v_;  // the squeezed corners; the first fill's patch
  std::vector<double> saved_x_;            // and its positions
  std::vector<uint32_t> best_v_;           // an attempt's best round: its patch
  std::vector<double> best_x_;             // and positions
  std::vector<uint32_t> patch_;            // vertices in the patch, in order of entry
  std::vector<uint32_t> front_, next_;     // breadth-first frontiers
  size_t patch_size_ = 0;
  size_t max_patch_ = 0;         // the patch's size limit (fold_guard.cpp: kPatchShare)
  std::vector<double> u0_, u_;   // per slot: the DFFD's displacement, the fill's
  std::vector<uint8_t> frozen_;  // per slot: held at the DFFD's place (the fill folded it)
  std::vector<double> b_, res_, dir_, ap_;  // per slot, the solver's vectors
  // The solve's rows as a compact sparse matrix over slots (see relax()).
  std::vector<uint32_t> row_ptr_, col_;
  std::vector<int32_t> self_;
  std::vector<double> val_, q0_;
  // Per entry of topo_.ring (v -> m): the weight of m in v's Laplacian row, and of v in m's.
  std::vector<double> w_out_, w_in_;
  // The untangler's: free vertices (un_stamp_[v] == un_mark_) and their slots, positions,
  // the fills' positions, the solver's vectors; the triangles with a free corner; per
  // entry of topo_.ring, 1 / the edge's squared neutral length.
  std::vector<uint32_t> un_stamp_, un_slot_, un_v_, un_tris_, un_best_v_;
  // This frame's triangles below kSqueeze at the screen (in order), and the untangler's
  // candidates: nothing else can be below its trigger, so it never scans the whole mesh.
  std::vector<uint32_t> low_, cand_;
  size_t low_count_ = 0, cand_count_ = 0;
  uint32_t un_mark_ = 0;
  size_t un_free_ = 0, un_tri_count_ = 0, un_stuck_ = 0;
  std::vector<double> un_p_, un_ref_, un_g_, un_d_, un_r_, un_z_, un_s_, un_hs_, un_diag_,
      un_best_p_;
  std::vector<int32_t> un_act_slot_;  // per active triangle, 3: its corners' slots (-1: fixed)
  std::vector<double> un_blk_;        // per free slot, 9: the inverse of H's 3x3 block
  // The free vertices' edges (un_grow): per free slot its range, the neighbour, its slot
  // (-1: fixed) and position when fixed, 1 / the edge's squared neutral length.
  std::vector<uint32_t> un_e_off_, un_e_m_;
  std::vector<int32_t> un_e_slot_;
  std::vector<double> un_e_pos_, un_e_w_;
  std::vector<double> un_grad_;  // per active triangle, 9: d r / d corners, once per step
  std::vector<double> un_edge_w_;
  // Per free vertices' edge, kStiffness / the edge's squared neutral length; the free-free
  // edges alone (per free slot its range, the neighbour's slot, that weight) for apply_h.
  std::vector<double> un_e_kw_;
  std::vector<uint32_t> un_ff_off_;
  std::vector<uint32_t> un_ff_slot_;
  std::vector<double> un_ff_w_;
  // Per triangle of un_tris_, 3: its corners' free slots (-1: fixed) and, 9, the fixed
  // ones' positions (x does not change during a pass).
  std::vector<int32_t> un_tri_slot_;
  std::vector<double> un_tri_pos_;
  bool un_gw_seen_ = false;  // un_movable
  // un_energy's last result, valid until the free set or its positions change (un_grow,
  // the backtracking): a step's start is the last step's end.
  mutable bool un_e_valid_ = false;
  mutable double un_e_f_ = 0;
  mutable size_t un_e_flipped_ = 0, un_e_low_ = 0;
  int un_reach_rings_ = 0;  // the rings a pass with rings < 0 takes (un_grow)
};

// Defined here, not in fold_guard.cpp: fold_untangle.cpp uses it too, and a template
// defined in one file links from another only while that file happens to emit a copy
// (RelWithDebInfo's -O2 does; Release's -O3 inlines every use and emits none).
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
