// The fold guard's last stage: untangling what the linear fills leave turned over.
//
// A fill is linear in the displacements, so where a feature point moves further than the
// skin ahead of it is wide (a brow pushed onto the lid, an ear pulled down past its
// attachment) every smooth fill folds that skin, however large the patch. The folds can
// still go: the skin can bulge out of its surface, the way real skin bunches. This stage
// looks for such a shape directly. Over the turned-over (or nearly) triangles' movable
// corners and a few rings around them it minimises
//
//   F(p) = 1/2 sum_t max(0, kTarget - r_t(p))^2 + 1/2 kStiffness sum_e |d_e|^2 / l_e^2
//
// r_t the triangle's signed area projected on its neutral normal, over its neutral area
// (1 at rest, <= 0 turned over); d_e the change of edge e's vector from the fill's
// result, l_e its neutral length (so that the skin keeps the fill's shape where nothing
// folds). A quadratic penalty, not a barrier: it starts from skin that is already turned
// over. Gauss-Newton: each step solves the linearised problem, damped, by block-
// preconditioned conjugate gradients (matrix-free) to convergence and backtracks until F
// falls. It stops when every triangle is above kDone, or after kSteps steps; while
// triangles stay turned over the free set grows by kRings rings, at most kGrowths times. When that
// pass leaves skin turned over, a second one starts again with as many rings as the bad triangles'
// corners travelled (the skin ahead of a point has to make room for all of its travel; when the
// fills gave up, the untangler starts from the DFFD itself), and a third lets the held points'
// one-ring give way (see untangle()). The pass that turns the most triangles back stays,
// none if none helps. Otherwise nothing that the fills hold moves (held feature points,
// border control points, regions that did not move), so the FAP's locality is kept.
// The first growth's solve is a continuation: its input (the free vertices' reference and
// the fixed neighbours' positions) goes from the neutral face to x in kStages stages, each
// solved from the last one's result moved by the input's change, so that the frames of a
// ramp follow one branch of this non-convex energy from rest (each started from x, they fell
// into different basins between two steps: fap.continuity); where the last stage leaves skin
// turned over, the solve from x runs as before.
// Bounded: three passes of at most (kStages + 1 + 2) x 40 steps of 40 CG iterations over at
// most kMaxFree vertices; allocation-free (the buffers are the guard's, sized at construction).
#include <algorithm>
#include <cmath>

#include "fold_guard.h"

namespace m4face::deform {

using face::operator-;
namespace {

constexpr double kTrigger = 0.005;    // untangle when a triangle is below this ratio
constexpr double kTarget = 0.2;       // the penalty pushes triangles up to this ratio
constexpr double kDone = 0.02;        // done when every triangle is above this
constexpr double kStiffness = 0.003;  // the edge term's weight against the penalty's
constexpr int kRings = 3;
constexpr int kMaxRings = 24;
constexpr int kGrowths = 2;
constexpr int kSteps = 40;
constexpr int kStages = 10;
// Each step's linear system is solved until its residual is kCgTolerance of the first
// (at most kCgSteps iterations), preconditioned by the inverse of each free vertex's 3x3
// block of H and damped by kDamping times the edge term's diagonal (see un_pass()).
constexpr int kCgSteps = 40;
constexpr double kCgTolerance = 1e-6;
constexpr double kDamping = 0.5;
constexpr size_t kMaxFree = FoldGuard::kUntangleMaxFree;

// d r_t / d corner, for the corners a, b, c of a triangle with scaled normal q:
// r = q . ((b - a) x (c - a)), so dr/db = (c - a) x q, dr/dc = q x (b - a), dr/da = -(both).
void ratio_gradient(const double* a, const double* b, const double* c, const double* q,
                    double g[3][3]) {
  const face::Vec3 pa{a[0], a[1], a[2]}, n{q[0], q[1], q[2]};
  const face::Vec3 u = face::Vec3{b[0], b[1], b[2]} - pa, w = face::Vec3{c[0], c[1], c[2]} - pa;
  const face::Vec3 gb = face::cross(w, n), gc = face::cross(n, u);
  for (size_t k = 0; k < 3; ++k) {
    g[1][k] = gb[k];
    g[2][k] = gc[k];
    g[0][k] = -g[1][k] - g[2][k];
  }
}

}  // namespace

// Positions of vertex v during the untangling: its free slot's, or x's.
template <class T>
const double* FoldGuard::un_pos(const T* x, size_t stride, uint32_t v, double* tmp) const {
  if (un_stamp_[v] == un_mark_) return &un_p_[3 * un_slot_[v]];
  for (size_t k = 0; k < 3; ++k) tmp[k] = double(x[stride * v + k]);
  return tmp;
}

template <class T>
double FoldGuard::un_ratio(const T* x, size_t stride, size_t t) const {
  double ta[3], tb[3], tc[3];
  return ratio_of(un_pos(x, stride, tris_[3 * t], ta), un_pos(x, stride, tris_[3 * t + 1], tb),
                  un_pos(x, stride, tris_[3 * t + 2], tc), t);
}

bool FoldGuard::un_movable(uint32_t v, uint64_t moved) {
  if (movable_now(v, moved)) return true;
  if (!held_ || !give_way_[v] || held_[v] || !next_to_held(v)) return false;
  if (!un_give_way_) un_gw_seen_ = true;
  return un_give_way_;
}

// First (`first`): the movable corners of the moved plans' triangles below kTrigger, and
// `rings` rings around them, make the free set. Later: the set grows by `rings` rings
// around the corners of its triangles that are still turned over.
template <class T>
void FoldGuard::un_grow(const T* x, size_t stride, uint64_t moved, bool first, int rings) {
  un_e_valid_ = false;
  size_t front = 0;
  // Frees v (at its place in x) if it may move; true if it was added.
  auto free = [&](uint32_t v) {
    if (un_stamp_[v] == un_mark_ || un_free_ >= kMaxFree || !un_movable(v, moved)) return false;
    un_stamp_[v] = un_mark_;
    un_slot_[v] = static_cast<uint32_t>(un_free_);
    un_v_[un_free_] = v;
    for (size_t k = 0; k < 3; ++k)
      un_p_[3 * un_free_ + k] = un_ref_[3 * un_free_ + k] = double(x[stride * v + k]);
    ++un_free_;
    return true;
  };
  auto take = [&](uint32_t v) {
    if (free(v)) front_[front++] = v;
  };
  if (first) {
    // rings < 0: as many rings as the furthest-moved corner of a bad triangle has moved,
    // in edge lengths: the skin ahead of a point has to make room for all its travel.
    double reach = 0;
    un_stuck_ = 0;
    for (size_t i = 0; i < cand_count_; ++i) {
      const uint32_t t = cand_[i];
      if (!(tri_plans_[t] & moved)) continue;
      const double r = ratio(x, stride, t);
      if (r >= kTrigger) continue;
      bool stuck = true;
      for (size_t k = 0; k < 3; ++k) stuck = stuck && !un_movable(tris_[3 * t + k], moved);
      un_stuck_ += stuck && r <= 0;  // turned over, and no corner may move
      for (size_t k = 0; k < 3; ++k) {
        const uint32_t v = tris_[3 * t + k];
        take(v);
        double d2 = 0, edges = 0;
        for (size_t j = 0; j < 3; ++j)
          d2 += (double(x[stride * v + j]) - neutral_[3 * v + j]) *
                (double(x[stride * v + j]) - neutral_[3 * v + j]);
        for (uint32_t e = topo_.ring_offsets[v]; e < topo_.ring_offsets[v + 1]; ++e)
          edges += un_edge_w_[e];
        const uint32_t degree = topo_.ring_offsets[v + 1] - topo_.ring_offsets[v];
        if (degree > 0 && edges > 0) reach = std::max(reach, std::sqrt(d2 * edges / degree));
      }
    }
    un_reach_rings_ = std::clamp(static_cast<int>(std::ceil(1.5 * reach)), kRings, kMaxRings);
    if (rings < 0) rings = un_reach_rings_;
  } else {
    const uint32_t seen = next_mark();
    for (size_t i = 0; i < un_tri_count_; ++i) {
      const uint32_t t = un_tris_[i];
      if (un_ratio(x, stride, t) > 0) continue;
      for (size_t k = 0; k < 3; ++k) {
        const uint32_t v = tris_[3 * t + k];
        if (ring_stamp_[v] == seen) continue;
        ring_stamp_[v] = seen;
        if (un_stamp_[v] == un_mark_)
          front_[front++] = v;  // grow from it again
        else
          take(v);
      }
    }
  }
  for (int ring = 0; ring < rings && front > 0; ++ring) {
    size_t next = 0;
    for (size_t i = 0; i < front; ++i) {
      const uint32_t p = front_[i];
      for (uint32_t e = topo_.ring_offsets[p]; e < topo_.ring_offsets[p + 1]; ++e) {
        const uint32_t n = topo_.ring[e];
        if (free(n)) next_[next++] = n;
      }
    }
    std::swap(front_, next_);
    front = next;
  }
  // The triangles with a free corner.
  if (++tri_mark_ == 0) {
    std::fill(tri_stamp_.begin(), tri_stamp_.end(), 0);
    tri_mark_ = 1;
  }
  un_tri_count_ = 0;
  for (size_t i = 0; i < un_free_; ++i) {
    const uint32_t v = un_v_[i];
    for (uint32_t e = topo_.corner_offsets[v]; e < topo_.corner_offsets[v + 1]; ++e) {
      const uint32_t t = topo_.corners[e] / 3;
      if (tri_stamp_[t] == tri_mark_) continue;
      tri_stamp_[t] = tri_mark_;
      const size_t j = un_tri_count_++;
      un_tris_[j] = t;
      for (size_t c = 0; c < 3; ++c) {
        const uint32_t w = tris_[3 * t + c];
        const bool is_free_w = un_stamp_[w] == un_mark_;
        un_tri_slot_[3 * j + c] = is_free_w ? static_cast<int32_t>(un_slot_[w]) : -1;
        if (!is_free_w)
          for (size_t k = 0; k < 3; ++k) un_tri_pos_[9 * j + 3 * c + k] = double(x[stride * w + k]);
      }
    }
  }
  // The free vertices' edges, with the neighbour's slot (-1: fixed, with its position), so
  // that the solver's edge loops read flat arrays instead of stamps over every vertex.
  size_t ne = 0, nf = 0;
  un_e_off_[0] = 0;
  un_ff_off_[0] = 0;
  for (size_t i = 0; i < un_free_; ++i) {
    const uint32_t v = un_v_[i];
    for (uint32_t e = topo_.ring_offsets[v]; e < topo_.ring_offsets[v + 1]; ++e) {
      const uint32_t m = topo_.ring[e];
      un_e_m_[ne] = m;
      un_e_w_[ne] = un_edge_w_[e];
      un_e_kw_[ne] = kStiffness * un_edge_w_[e];
      if (un_stamp_[m] == un_mark_) {
        un_e_slot_[ne] = static_cast<int32_t>(un_slot_[m]);
        un_ff_slot_[nf] = un_slot_[m];
        un_ff_w_[nf++] = un_e_kw_[ne];
      } else {
        un_e_slot_[ne] = -1;
        for (size_t k = 0; k < 3; ++k) un_e_pos_[3 * ne + k] = double(x[stride * m + k]);
      }
      ++ne;
    }
    un_e_off_[i + 1] = static_cast<uint32_t>(ne);
    un_ff_off_[i + 1] = static_cast<uint32_t>(nf);
  }
}

// F at the current free positions; counts the triangles at or below 0 and below kDone.
// (The fixed corners' positions in x are the pass's copies: un_corner.)
template <class T>
double FoldGuard::un_energy(const T* /*x*/, size_t /*stride*/, size_t* flipped, size_t* low) const {
  if (un_e_valid_) {
    *flipped = un_e_flipped_, *low = un_e_low_;
    return un_e_f_;
  }
  double f = 0;
  *flipped = *low = 0;
  for (size_t i = 0; i < un_tri_count_; ++i) {
    const double r = ratio_of(un_corner(i, 0), un_corner(i, 1), un_corner(i, 2), un_tris_[i]);
    *flipped += r <= 0;
    *low += r < kDone;
    if (r < kTarget) f += 0.5 * (kTarget - r) * (kTarget - r);
  }
  for (size_t i = 0; i < un_free_; ++i) {
    const uint32_t v = un_v_[i];
    for (uint32_t e = un_e_off_[i]; e < un_e_off_[i + 1]; ++e) {
      const int32_t ms = un_e_slot_[e];
      const bool mfree = ms >= 0;
      if (mfree && un_e_m_[e] < v) continue;  // each free-free edge once
      const double* pm = mfree ? &un_p_[3 * static_cast<size_t>(ms)] : &un_e_pos_[3 * e];
      double d2 = 0;
      for (size_t k = 0; k < 3; ++k) {
        const double refm = mfree ? un_ref_[3 * static_cast<size_t>(ms) + k] : pm[k];
        const double d = (un_p_[3 * i + k] - pm[k]) - (un_ref_[3 * i + k] - refm);
        d2 += d * d;
      }
      f += 0.5 * kStiffness * d2 * un_e_w_[e];
    }
  }
  un_e_valid_ = true, un_e_f_ = f, un_e_flipped_ = *flipped, un_e_low_ = *low;
  return f;
}

template <class T>
long FoldGuard::un_pass(const T* x, size_t stride, uint64_t moved, int rings) {
  if (++un_mark_ == 0) {
    std::fill(un_stamp_.begin(), un_stamp_.end(), 0);
    un_mark_ = 1;
  }
  // The one-ring of every held point may give way (see give_way_, un_movable): a
  // triangle between a held point and two vertices that may not move cannot turn back
  // otherwise.
  un_free_ = 0;
  un_tri_count_ = 0;
  un_grow(x, stride, moved, true, rings);
  if (un_free_ == 0) return 0;
  size_t flipped = 0, low = 0;
  un_energy(x, stride, &flipped, &low);
  if (flipped == 0 && low == 0) return 0;
  for (int growth = 0; growth <= kGrowths; ++growth) {
    const size_t n = 3 * un_free_;
    // Continuation (first growth only): the pass's input is taken from the neutral face to
    // x in kStages stages, each stage's solve starting from the last one's result moved by
    // its input's change, so that the solution follows one branch from rest instead of
    // falling into whichever basin a start at x lies in.
    const int stages = growth == 0 ? kStages : 1;
    for (int stage = 1; stage <= stages + (stages > 1); ++stage) {
      if (stage > stages) {
        // Where the branch followed from rest leaves skin turned over, the solve from x as
        // before (a switch, but only where the continuation cannot unfold the skin).
        un_energy(x, stride, &flipped, &low);
        if (flipped == 0) break;
        std::copy_n(un_ref_.begin(), n, un_p_.begin());
        un_e_valid_ = false;
        if (FoldGuardTrace* t = detail::fold_guard_trace) ++t->untangle_restarts;
      } else if (stages > 1) {
        const double lam = double(stage) / stages;
        auto at = [&](uint32_t v, size_t k) {
          return neutral_[3 * v + k] + lam * (double(x[stride * v + k]) - neutral_[3 * v + k]);
        };
        for (size_t i = 0; i < un_free_; ++i) {
          const uint32_t v = un_v_[i];
          for (size_t k = 0; k < 3; ++k) {
            const double r = at(v, k);
            un_p_[3 * i + k] = stage == 1 ? r : un_p_[3 * i + k] + (r - un_ref_[3 * i + k]);
            un_ref_[3 * i + k] = r;
          }
        }
        for (size_t j = 0; j < un_tri_count_; ++j)
          for (size_t c = 0; c < 3; ++c)
            if (un_tri_slot_[3 * j + c] < 0)
              for (size_t k = 0; k < 3; ++k)
                un_tri_pos_[9 * j + 3 * c + k] = at(tris_[3 * un_tris_[j] + c], k);
        for (size_t i = 0; i < un_free_; ++i)
          for (uint32_t e = un_e_off_[i]; e < un_e_off_[i + 1]; ++e)
            if (un_e_slot_[e] < 0)
              for (size_t k = 0; k < 3; ++k) un_e_pos_[3 * e + k] = at(un_e_m_[e], k);
        un_e_valid_ = false;
      }
      for (int step = 0; step < kSteps; ++step) {
        const double f0 = un_energy(x, stride, &flipped, &low);
        if (FoldGuardTrace* t = detail::fold_guard_trace) ++t->untangle_steps;
        if (low == 0) break;  // every triangle above kDone
        // Each step solves its linear system to convergence, so that the step is a smooth
        // function of the positions: the result must not depend on how the path that led
        // here was rounded (the fast path's float DFFD and the reference's double one differ
        // by 3e-5 mm). H is badly conditioned by design: a triangle's penalty stiffens its
        // corners only within its neutral plane (r is a projected area), so the skin's bulge
        // out of it, which untangling needs, is held by the weak edge term alone. With a
        // scalar (Jacobi) preconditioner, 40 iterations left the step unconverged in those
        // directions, and what was left depended on rounding: from step to step the two
        // paths drew apart ~100 times their input difference (a random frame on the
        // procedural head: 5e-3 mm on the upper lip, vertex 775, against the fast-path
        // test's 4.1e-3), while every discrete choice (patch, passes, steps, backtracking)
        // was the same. The 3x3 block preconditioner makes those directions as well scaled
        // as the others, and the damping (a proximal term, kDamping times the edge term's
        // diagonal) bounds the soft modes' eigenvalues away from 0: the solve now converges
        // to a residual of 1e-6 (at most kCgSteps iterations; the old one, on that frame,
        // never reached its 1e-3 in 40), and the two paths agree to 2e-4 mm on random
        // folding frames (DeformerTest.GuardedFastPathMatchesTheReferenceOnFoldingFrames).
        // It takes more iterations (about 1.2-1.3 times on the default head's random
        // frames); the compact arrays below make each cheaper.
        //
        // The gradient, the active triangles' corners and gradients (compact, for apply_h),
        // and each free vertex's 3x3 block of H (for the preconditioner).
        std::fill_n(un_g_.begin(), n, 0.0);
        std::fill_n(un_blk_.begin(), 9 * un_free_, 0.0);
        size_t active = 0;
        for (size_t i = 0; i < un_tri_count_; ++i) {
          const uint32_t t = un_tris_[i];
          double g[3][3];
          const double* a = un_corner(i, 0);
          const double* b = un_corner(i, 1);
          const double* c = un_corner(i, 2);
          const double r = ratio_of(a, b, c, t);
          if (r >= kTarget) continue;
          ratio_gradient(a, b, c, &tri_scale_[3 * t], g);
          for (size_t k = 0; k < 3; ++k) {
            const int32_t sk = un_tri_slot_[3 * i + k];
            const bool is_free_v = sk >= 0;
            const size_t s = is_free_v ? static_cast<size_t>(sk) : 0;
            un_act_slot_[3 * active + k] = sk;
            for (size_t j = 0; j < 3; ++j) un_grad_[9 * active + 3 * k + j] = g[k][j];
            if (!is_free_v) continue;
            for (size_t j = 0; j < 3; ++j) un_g_[3 * s + j] -= (kTarget - r) * g[k][j];
            double* bl = &un_blk_[9 * s];
            for (size_t j = 0; j < 3; ++j)
              for (size_t l = 0; l < 3; ++l) bl[3 * j + l] += g[k][j] * g[k][l];
          }
          ++active;
        }
        for (size_t i = 0; i < un_free_; ++i) {
          double edges = 0;
          for (uint32_t e = un_e_off_[i]; e < un_e_off_[i + 1]; ++e) {
            const int32_t ms = un_e_slot_[e];
            const bool mfree = ms >= 0;
            const double* pm = mfree ? &un_p_[3 * static_cast<size_t>(ms)] : &un_e_pos_[3 * e];
            const double w = un_e_kw_[e];
            for (size_t k = 0; k < 3; ++k) {
              const double refm = mfree ? un_ref_[3 * static_cast<size_t>(ms) + k] : pm[k];
              un_g_[3 * i + k] += w * ((un_p_[3 * i + k] - pm[k]) - (un_ref_[3 * i + k] - refm));
            }
            edges += w;
          }
          // The edge term's diagonal and the damping, isotropic; then the block's inverse.
          un_diag_[i] = (1 + kDamping) * edges;
          double* bl = &un_blk_[9 * i];
          for (size_t k = 0; k < 3; ++k) bl[4 * k] += un_diag_[i];
          const double a00 = bl[0], a01 = bl[1], a02 = bl[2], a11 = bl[4], a12 = bl[5], a22 = bl[8];
          const double c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22,
                       c02 = a01 * a12 - a02 * a11;
          const double c11 = a00 * a22 - a02 * a02, c12 = a01 * a02 - a00 * a12,
                       c22 = a00 * a11 - a01 * a01;
          const double det = a00 * c00 + a01 * c01 + a02 * c02;
          if (det > 1e-12 * a00 * a11 * a22) {
            const double inv = 1 / det;
            bl[0] = c00 * inv, bl[1] = bl[3] = c01 * inv, bl[2] = bl[6] = c02 * inv;
            bl[4] = c11 * inv, bl[5] = bl[7] = c12 * inv, bl[8] = c22 * inv;
          } else {  // degenerate (no edge of positive length): its diagonal
            for (size_t k = 0; k < 9; ++k) bl[k] = k % 4 == 0 && bl[k] > 0 ? 1 / bl[k] : 0;
          }
        }
        auto precond = [&](const std::vector<double>& r, std::vector<double>& z) {
          for (size_t i = 0; i < un_free_; ++i) {
            const double* bl = &un_blk_[9 * i];
            const double* q = &r[3 * i];
            for (size_t k = 0; k < 3; ++k)
              z[3 * i + k] = bl[3 * k] * q[0] + bl[3 * k + 1] * q[1] + bl[3 * k + 2] * q[2];
          }
        };
        // H d = -g by preconditioned conjugate gradients; H = sum over the active triangles
        // of grad r grad r^T, plus the edge term's Laplacian and the damping.
        auto apply_h = [&](const std::vector<double>& in, std::vector<double>& out) {
          for (size_t i = 0; i < un_free_; ++i) {
            double acc[3] = {un_diag_[i] * in[3 * i], un_diag_[i] * in[3 * i + 1],
                             un_diag_[i] * in[3 * i + 2]};
            for (uint32_t e = un_ff_off_[i]; e < un_ff_off_[i + 1]; ++e) {
              const double w = un_ff_w_[e];
              const double* m = &in[3 * static_cast<size_t>(un_ff_slot_[e])];
              acc[0] -= w * m[0], acc[1] -= w * m[1], acc[2] -= w * m[2];
            }
            out[3 * i] = acc[0], out[3 * i + 1] = acc[1], out[3 * i + 2] = acc[2];
          }
          for (size_t a = 0; a < active; ++a) {
            const int32_t* sl = &un_act_slot_[3 * a];
            const double* g = &un_grad_[9 * a];
            double dot = 0;
            for (size_t k = 0; k < 3; ++k) {
              if (sl[k] < 0) continue;
              const double* d = &in[3 * static_cast<size_t>(sl[k])];
              dot += g[3 * k] * d[0] + g[3 * k + 1] * d[1] + g[3 * k + 2] * d[2];
            }
            for (size_t k = 0; k < 3; ++k) {
              if (sl[k] < 0) continue;
              double* o = &out[3 * static_cast<size_t>(sl[k])];
              o[0] += dot * g[3 * k], o[1] += dot * g[3 * k + 1], o[2] += dot * g[3 * k + 2];
            }
          }
        };
        std::fill_n(un_d_.begin(), n, 0.0);
        double rz = 0, bnorm = 0;
        for (size_t i = 0; i < n; ++i) un_r_[i] = -un_g_[i];
        precond(un_r_, un_z_);
        for (size_t i = 0; i < n; ++i) {
          un_s_[i] = un_z_[i];
          rz += un_r_[i] * un_z_[i];
          bnorm += un_r_[i] * un_r_[i];
        }
        if (!(bnorm > 0)) break;
        for (int it = 0; it < kCgSteps; ++it) {
          apply_h(un_s_, un_hs_);
          double shs = 0;
          for (size_t i = 0; i < n; ++i) shs += un_s_[i] * un_hs_[i];
          if (!(shs > 0)) break;
          const double alpha = rz / shs;
          // The step, the preconditioner and both sums in one sweep over the free slots
          // (each sum in index order, as two separate loops would make it).
          double rr = 0, next = 0;
          {
            double* d = un_d_.data();
            double* res = un_r_.data();
            double* z = un_z_.data();
            const double* sv = un_s_.data();
            const double* hs = un_hs_.data();
            const double* blk = un_blk_.data();
            for (size_t j = 0; j < un_free_; ++j) {
              double* q = res + 3 * j;
              for (size_t k = 0; k < 3; ++k) {
                d[3 * j + k] += alpha * sv[3 * j + k];
                q[k] -= alpha * hs[3 * j + k];
                rr += q[k] * q[k];
              }
              const double* bl = blk + 9 * j;
              for (size_t k = 0; k < 3; ++k)
                z[3 * j + k] = bl[3 * k] * q[0] + bl[3 * k + 1] * q[1] + bl[3 * k + 2] * q[2];
              for (size_t k = 0; k < 3; ++k) next += q[k] * z[3 * j + k];
            }
          }
          if (rr < kCgTolerance * kCgTolerance * bnorm) break;
          const double beta = next / rz;
          rz = next;
          for (size_t i = 0; i < n; ++i) un_s_[i] = un_z_[i] + beta * un_s_[i];
        }
        // Backtracking: the step stays when F falls.
        for (size_t i = 0; i < n; ++i) un_hs_[i] = un_p_[i];  // the step's start
        bool fell = false;
        double s = 1;
        for (int tries = 0; tries < 8 && !fell; ++tries, s *= 0.5) {
          for (size_t i = 0; i < n; ++i) un_p_[i] = un_hs_[i] + s * un_d_[i];
          un_e_valid_ = false;
          fell = un_energy(x, stride, &flipped, &low) < f0;
        }
        if (!fell) {
          for (size_t i = 0; i < n; ++i) un_p_[i] = un_hs_[i];
          un_e_valid_ = false;
          break;
        }
        if (low == 0) break;  // every triangle above kDone
      }
    }
    un_energy(x, stride, &flipped, &low);
    if (flipped == 0 || growth == kGrowths || un_free_ >= kMaxFree) break;
    // Still turned over: more room around what is.
    const size_t before = un_free_;
    un_grow(x, stride, moved, false, kRings);
    if (un_free_ == before) break;
  }
  un_energy(x, stride, &flipped, &low);
  // Against the same triangles as they were (the set only grew; nothing else changed).
  long start = 0;
  for (size_t i = 0; i < un_tri_count_; ++i) start += ratio(x, stride, un_tris_[i]) <= 0;
  return static_cast<long>(flipped) - start;
}

// Up to three passes while skin stays turned over: a few rings around the bad triangles;
// as many as their corners travelled (un_grow); that again with the one-ring of the held
// points free to give way (a triangle between a held point and two vertices that may not
// move cannot turn back otherwise). The pass that turns the most triangles back stays.
// The screen's squeezed triangles, and every triangle around a vertex changed since (a
// fill's patch), sorted and without repeats: a triangle outside both is as the screen saw
// it, at or above kSqueeze, so not below the untangler's trigger.
void FoldGuard::untangle_candidates() {
  if (++tri_mark_ == 0) {
    std::fill(tri_stamp_.begin(), tri_stamp_.end(), 0);
    tri_mark_ = 1;
  }
  cand_count_ = 0;
  for (size_t i = 0; i < low_count_; ++i) {
    tri_stamp_[low_[i]] = tri_mark_;
    cand_[cand_count_++] = low_[i];
  }
  const size_t sorted = cand_count_;
  for (size_t i = 0; i < patch_size_; ++i) {
    const uint32_t v = patch_[i];
    for (uint32_t e = topo_.corner_offsets[v]; e < topo_.corner_offsets[v + 1]; ++e) {
      const uint32_t t = topo_.corners[e] / 3;
      if (tri_stamp_[t] == tri_mark_) continue;
      tri_stamp_[t] = tri_mark_;
      cand_[cand_count_++] = t;
    }
  }
  if (cand_count_ > sorted)
    std::sort(cand_.begin(), cand_.begin() + static_cast<long>(cand_count_));
}

template <class T>
size_t FoldGuard::untangle(T* x, size_t stride, uint64_t moved, bool only_if_clean, bool* clean) {
  untangle_candidates();
  long best = 0;
  size_t kept = 0, kept_flipped = 0;
  int kept_pass = -1;
  // Giving way is the last resort: not before the fills have had their try.
  for (int pass = 0; pass < (only_if_clean ? 2 : 3); ++pass) {
    un_give_way_ = pass == 2;
    // A pass that would repeat the one before it exactly (un_pass depends on nothing
    // else) would keep nothing the loop has not kept, nor break differently: pass 1 when
    // its rings are pass 0's, pass 2 when the pass before met no vertex that giving way
    // alone frees. Skipped.
    if (pass == 1 && un_reach_rings_ == kRings) continue;
    if (pass == 2 && !un_gw_seen_) break;
    un_gw_seen_ = false;
    const long net = un_pass(x, stride, moved, pass == 0 ? kRings : -1);
    size_t flipped = 0, low = 0;
    if (un_free_ > 0) un_energy(x, stride, &flipped, &low);
    flipped += un_stuck_;
    if (un_free_ > 0 && (net < best || (pass == 0 && net == 0))) {
      best = net;
      kept = un_free_;
      std::copy_n(un_v_.begin(), kept, un_best_v_.begin());
      std::copy_n(un_p_.begin(), 3 * kept, un_best_p_.begin());
      kept_flipped = flipped;
      kept_pass = pass;
    }
    if (flipped == 0) break;
  }
  un_give_way_ = false;
  const bool done = kept > 0 && kept_flipped == 0;
  if (clean) *clean = done;
  if (only_if_clean && !done) return 0;
  if (FoldGuardTrace* t = detail::fold_guard_trace; t && kept > 0) {
    ++t->untangle_calls;
    t->untangle_pass = kept_pass;
    t->untangle_free = static_cast<uint32_t>(kept);
  }
  for (size_t i = 0; i < kept; ++i) {
    const uint32_t v = un_best_v_[i];
    for (size_t k = 0; k < 3; ++k) x[stride * v + k] = static_cast<T>(un_best_p_[3 * i + k]);
    add(v);
    if (!((moved >> plan_[v]) & 1)) gave_way_ |= uint64_t{1} << plan_[v];
  }
  return kept;
}

template size_t FoldGuard::untangle<float>(float*, size_t, uint64_t, bool, bool*);
template size_t FoldGuard::untangle<double>(double*, size_t, uint64_t, bool, bool*);
template long FoldGuard::un_pass<float>(const float*, size_t, uint64_t, int);
template long FoldGuard::un_pass<double>(const double*, size_t, uint64_t, int);

}  // namespace m4face::deform
