#include "fold_guard.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace m4face::deform {

using face::operator-;
namespace {

// Rings around the squeezed vertices that the fill spans.
constexpr int kRings = 4;
// A triangle still below this ratio after the fill makes the patch grow around it (rings
// x2 each round, at full strength), at most kRounds times.
constexpr double kStillBad = 0.02;
constexpr int kRounds = 3;
// The tries' membrane (Dirichlet) weights against the thin plate's (whose rows are
// normalised), in order: a thin plate, then mostly a membrane.
constexpr double kMembranes[] = {0, 10};
// The float screen's margin over kSqueeze (its rounding is far below).
constexpr float kScreenMargin = 0.01f;
// The patch's size limit (a bound on the guard's time per frame): kPatchShare of the
// guarded skin's vertices (those the guard may move), at least kMinPatch, so that a finer
// mesh of the same face gets the same reach (the same share of its skin). It was a fixed
// 1,500 vertices: 41% of the default head's guarded skin but 1.9% of the dense test face's
// (the procedural head subdivided 3 times, 79,494 guarded vertices), which left 69 triangles of
// puff_l_cheek's fold at the limit (fold_cause --face dense --fap 39 --fraction -1 --guard;
// 0 with 6,000). kPatchShare is the default head's 1,500 of its 3,690 guarded vertices, so
// that on the default, procedural and coarse faces the limit stays 1,500 (their guarded
// skins are 3,690, 1,135 and 59 vertices) and nothing there changes. Time: each fill
// attempt (2) runs at most kRounds + 1 rounds of at most kMaxIterations CG iterations over
// the patch's one-ring rows, so the fills' work per frame is
//   O(2 (kRounds + 1) kMaxIterations max_patch_ d),  d the skin's largest degree,
// linear in the guarded skin's vertex count on faces above 3,690 of them; the buffers are
// sized #V at construction, so nothing is allocated per frame.
constexpr double kPatchShare = 1500.0 / 3690.0;
constexpr size_t kMinPatch = 1500;
// Conjugate gradients until the residual is kTolerance of the right-hand side.
constexpr int kMaxIterations = 250;
constexpr double kTolerance = 1e-4;

// How far the fill replaces the DFFD: 0 at kSqueeze, 1 from half of it down.
double strength(double r) {
  return std::clamp((FoldGuard::kSqueeze - r) / (0.5 * FoldGuard::kSqueeze), 0.0, 1.0);
}

}  // namespace

namespace detail {
thread_local FoldGuardTrace* fold_guard_trace = nullptr;
}
void set_fold_guard_trace(FoldGuardTrace* trace) {
  detail::fold_guard_trace = trace;
}

FoldGuard::FoldGuard(std::span<const float> neutral, std::span<const uint32_t> triangles,
                     std::span<const uint8_t> movable, std::span<const int8_t> plan,
                     std::span<const uint8_t> give_way)
    : neutral_(neutral.begin(), neutral.end()),
      movable_(movable.begin(), movable.end()),
      give_way_(give_way.begin(), give_way.end()),
      plan_(plan.begin(), plan.end()) {
  const size_t nv = movable.size();
  if (give_way_.size() != nv) give_way_.assign(nv, 0);
  for (size_t v = 0; v < nv; ++v) {
    if (plan_[v] < 0) movable_[v] = give_way_[v] = 0;
  }
  // The skin's one-rings and corners (fold_guard.h: why the skin's own topology). The
  // guard's triangle t is the skin's triangle t.
  topo_ = face::build_topology(triangles, nv);
  tris_.assign(triangles.begin(), triangles.begin() + 3 * static_cast<long>(topo_.triangle_count));
  const size_t nt = topo_.triangle_count;
  // The guard's triangles: those with a vertex it may move. The others never change in
  // apply() (nothing walks to them: every vertex walked from may move) and have no plans,
  // so the screen passes them by.
  auto guarded = [&](size_t t) {
    const uint32_t a = tris_[3 * t], b = tris_[3 * t + 1], c = tris_[3 * t + 2];
    return a < nv && b < nv && c < nv &&
           (movable_[a] || movable_[b] || movable_[c] || give_way_[a] || give_way_[b] ||
            give_way_[c]);
  };
  double mean_area = 0;
  size_t counted = 0;
  std::vector<face::Vec3> n0(nt, face::Vec3{});
  for (size_t t = 0; t < nt; ++t) {
    if (!guarded(t)) continue;
    const face::Vec3 pa = face::vertex(neutral_, tris_[3 * t]);
    n0[t] = face::cross(face::vertex(neutral_, tris_[3 * t + 1]) - pa,
                        face::vertex(neutral_, tris_[3 * t + 2]) - pa);
    mean_area += face::norm(n0[t]);
    ++counted;
  }
  mean_area /= std::max<size_t>(counted, 1);
  {
    size_t guarded_vertices = 0;
    for (size_t v = 0; v < nv; ++v) guarded_vertices += movable_[v] != 0;
    max_patch_ =
        std::max(kMinPatch, static_cast<size_t>(std::ceil(kPatchShare * double(guarded_vertices))));
  }
  // Degenerate neutral triangles (and their corners' normals) say nothing about folding.
  tri_scale_.assign(3 * nt, 0.0);
  tri_plans_.assign(nt, 0);
  tri_scale4_.assign(nt, V4f{0, 0, 0, 0});
  for (size_t t = 0; t < nt; ++t) {
    if (!guarded(t)) continue;
    const face::Vec3& n = n0[t];
    const double a2 = face::norm2(n);
    if (a2 > 1e-12 * mean_area * mean_area) {
      for (size_t k = 0; k < 3; ++k) tri_scale_[3 * t + k] = n[k] / a2;
      tri_scale4_[t] = V4f{float(n[0] / a2), float(n[1] / a2), float(n[2] / a2), 0};
    } else {
      tri_scale4_[t] = V4f{0, 0, 0, 0};  // never squeezed: the screen says 0, the exact ratio 1
    }
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = tris_[3 * t + k];
      if (plan_[v] >= 0) tri_plans_[t] |= uint64_t{1} << plan_[v];
    }
  }
  laplacian_weights();

  stamp_.assign(nv, 0);
  slot_.assign(nv, 0);
  tri_stamp_.assign(nt, 0);
  ring_stamp_.assign(nv, 0);
  patch_.resize(nv);
  front_.resize(nv);
  next_.resize(nv);
  u0_.resize(3 * nv);
  u_.resize(3 * nv);
  frozen_.resize(nv);
  seeds_.resize(nv);
  saved_v_.resize(nv);
  saved_x_.resize(3 * nv);
  best_v_.resize(nv);
  best_x_.resize(3 * nv);
  b_.resize(3 * nv);
  res_.resize(3 * nv);
  dir_.resize(3 * nv);
  ap_.resize(3 * nv);
  row_ptr_.resize(nv + 1);
  self_.resize(nv);
  q0_.resize(3 * nv);
  un_stamp_.assign(nv, 0);
  un_slot_.assign(nv, 0);
  un_v_.resize(nv);
  low_.resize(nt);
  cand_.resize(nt);
  un_best_v_.resize(nv);
  un_tris_.resize(nt);
  un_act_slot_.resize(3 * nt);
  un_grad_.resize(9 * nt);
  {
    size_t max_degree = 0;
    for (size_t v = 0; v < nv; ++v)
      max_degree = std::max<size_t>(max_degree, topo_.ring_offsets[v + 1] - topo_.ring_offsets[v]);
    const size_t free_cap = std::min(nv, kUntangleMaxFree);
    un_e_off_.resize(free_cap + 1);
    un_e_m_.resize(free_cap * max_degree);
    un_e_slot_.resize(free_cap * max_degree);
    un_e_w_.resize(free_cap * max_degree);
    un_e_pos_.resize(3 * free_cap * max_degree);
    un_e_kw_.resize(free_cap * max_degree);
    un_ff_off_.resize(free_cap + 1);
    un_ff_slot_.resize(free_cap * max_degree);
    un_ff_w_.resize(free_cap * max_degree);
    size_t max_tris = 0;
    for (size_t v = 0; v < nv; ++v)
      max_tris = std::max<size_t>(max_tris, topo_.corner_offsets[v + 1] - topo_.corner_offsets[v]);
    const size_t tri_cap = std::min(nt, free_cap * max_tris);
    un_tri_slot_.resize(3 * tri_cap);
    un_tri_pos_.resize(9 * tri_cap);
  }
  for (auto* v : {&un_p_, &un_ref_, &un_g_, &un_d_, &un_r_, &un_z_, &un_s_, &un_hs_, &un_best_p_})
    v->resize(3 * nv);
  un_diag_.resize(nv);
  un_blk_.resize(9 * nv);
  un_edge_w_.resize(topo_.ring.size());
  for (size_t v = 0; v < nv; ++v) {
    for (uint32_t e = topo_.ring_offsets[v]; e < topo_.ring_offsets[v + 1]; ++e) {
      const uint32_t m = topo_.ring[e];
      double l2 = 0;
      for (size_t k = 0; k < 3; ++k)
        l2 += (neutral_[3 * v + k] - neutral_[3 * m + k]) *
              (neutral_[3 * v + k] - neutral_[3 * m + k]);
      un_edge_w_[e] = l2 > 0 ? 1 / l2 : 0;
    }
  }
  col_.resize(topo_.ring.size());
  val_.resize(topo_.ring.size());
}

// Mean-value weights (Floater): w_vm = (tan(a1 / 2) + tan(a2 / 2)) / |x_m - x_v|, a1 and a2
// the angles at v of the two triangles on edge vm, normalised to sum 1 over v's ring.
// Positive, and exact for linear fields on a flat ring, so that the fill leaves a rigid
// motion or an even stretch alone however unevenly the mesh is tessellated (uniform
// weights would not: on the lips' fine corners they bend a linear field into folds).
void FoldGuard::laplacian_weights() {
  const size_t nv = movable_.size();
  w_out_.assign(topo_.ring.size(), 0.0);
  auto entry = [&](uint32_t v, uint32_t m) {
    const auto begin = topo_.ring.begin() + topo_.ring_offsets[v],
               end = topo_.ring.begin() + topo_.ring_offsets[v + 1];
    return static_cast<size_t>(std::lower_bound(begin, end, m) - topo_.ring.begin());
  };
  for (size_t t = 0; t < tris_.size(); t += 3) {
    if (tris_[t] >= nv || tris_[t + 1] >= nv || tris_[t + 2] >= nv) continue;  // not in topo_
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = tris_[t + k], b = tris_[t + (k + 1) % 3], c = tris_[t + (k + 2) % 3];
      double e1[3], e2[3];
      for (size_t j = 0; j < 3; ++j) {
        e1[j] = neutral_[3 * b + j] - neutral_[3 * v + j];
        e2[j] = neutral_[3 * c + j] - neutral_[3 * v + j];
      }
      const double l1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
      const double l2 = std::sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
      if (!(l1 > 0) || !(l2 > 0)) continue;
      const double cosine =
          std::clamp((e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2]) / (l1 * l2), -1.0, 1.0);
      const double half_tan = std::sqrt((1 - cosine) / (1 + cosine + 1e-12));  // tan(a / 2)
      w_out_[entry(v, b)] += half_tan / l1;
      w_out_[entry(v, c)] += half_tan / l2;
    }
  }
  for (size_t v = 0; v < nv; ++v) {
    double sum = 0;
    for (uint32_t e = topo_.ring_offsets[v]; e < topo_.ring_offsets[v + 1]; ++e) sum += w_out_[e];
    const uint32_t degree = topo_.ring_offsets[v + 1] - topo_.ring_offsets[v];
    for (uint32_t e = topo_.ring_offsets[v]; e < topo_.ring_offsets[v + 1]; ++e) {
      w_out_[e] = sum > 0 && std::isfinite(sum) ? w_out_[e] / sum : 1.0 / degree;
    }
  }
  w_in_.resize(topo_.ring.size());
  for (size_t v = 0; v < nv; ++v) {
    for (uint32_t e = topo_.ring_offsets[v]; e < topo_.ring_offsets[v + 1]; ++e)
      w_in_[e] = w_out_[entry(topo_.ring[e], static_cast<uint32_t>(v))];
  }
}

float FoldGuard::quick_ratio(const float* x, size_t t) const {
  using V4i = int __attribute__((vector_size(16)));
  const V4f* p = reinterpret_cast<const V4f*>(x);
  const V4f a = p[tris_[3 * t]], e1 = p[tris_[3 * t + 1]] - a, e2 = p[tris_[3 * t + 2]] - a;
  const V4f n = __builtin_shuffle(e1, V4i{1, 2, 0, 3}) * __builtin_shuffle(e2, V4i{2, 0, 1, 3}) -
                __builtin_shuffle(e1, V4i{2, 0, 1, 3}) * __builtin_shuffle(e2, V4i{1, 2, 0, 3});
  const V4f r = tri_scale4_[t] * n;
  return r[0] + r[1] + r[2];
}

double FoldGuard::ratio_of(const double* a, const double* b, const double* c, size_t t) const {
  const double* q = &tri_scale_[3 * t];
  if (q[0] == 0 && q[1] == 0 && q[2] == 0) return 1;
  const face::Vec3 pa{a[0], a[1], a[2]};
  return face::dot(face::Vec3{q[0], q[1], q[2]}, face::cross(face::Vec3{b[0], b[1], b[2]} - pa,
                                                             face::Vec3{c[0], c[1], c[2]} - pa));
}

uint32_t FoldGuard::next_mark() {
  if (++ring_mark_ == 0) {
    std::fill(ring_stamp_.begin(), ring_stamp_.end(), 0);
    ring_mark_ = 1;
  }
  return ring_mark_;
}

void FoldGuard::new_patch() {
  if (++frame_ == 0) {  // the stamps wrapped: start again
    std::fill(stamp_.begin(), stamp_.end(), 0);
    frame_ = 1;
  }
  patch_size_ = 0;
}

void FoldGuard::add(uint32_t v) {
  if (stamp_[v] == frame_) return;
  stamp_[v] = frame_;
  slot_[v] = static_cast<uint32_t>(patch_size_);
  patch_[patch_size_] = v;
  frozen_[patch_size_] = 0;
  ++patch_size_;
}

template <class T>
void FoldGuard::load(const T* x, size_t stride, size_t from) {
  for (size_t i = from; i < patch_size_; ++i) {
    const uint32_t v = patch_[i];
    for (size_t k = 0; k < 3; ++k)
      u_[3 * i + k] = u0_[3 * i + k] = double(x[stride * v + k]) - neutral_[3 * v + k];
  }
}

// Breadth-first from front_[0, front_size), `rings` rings over movable vertices (through
// those already in the patch too), adding each to the patch.
void FoldGuard::grow(size_t front_size, int rings, uint64_t moved) {
  const uint32_t seen = next_mark();
  for (size_t i = 0; i < front_size; ++i) ring_stamp_[front_[i]] = seen;
  for (int ring = 0; ring < rings && front_size > 0; ++ring) {
    size_t next_size = 0;
    for (size_t i = 0; i < front_size; ++i) {
      const uint32_t p = front_[i];
      for (uint32_t e = topo_.ring_offsets[p]; e < topo_.ring_offsets[p + 1]; ++e) {
        const uint32_t n = topo_.ring[e];
        if (ring_stamp_[n] == seen || !movable_now(n, moved)) continue;
        if (stamp_[n] != frame_ && patch_size_ >= max_patch_) return;
        ring_stamp_[n] = seen;
        add(n);
        next_[next_size++] = n;
      }
    }
    std::swap(front_, next_);
    front_size = next_size;
  }
}

// Minimises  sum_r |(L u)_r|^2  over the patch's displacements u (the others fixed), L the
// uniform Laplacian of the skin, the rows r the patch and its one-ring: a thin-plate
// (biharmonic) fill, which bends smoothly around a feature point that moves far past its
// one-ring (a harmonic fill would spike there) and meets the fixed skin around the patch
// without a crease. Conjugate gradients, matrix-free, on the normal equations
// (A = L_F^T L_F, positive definite as long as the patch touches a fixed vertex).
template <class T>
void FoldGuard::relax(const T* x, size_t stride) {
  // The rows as a compact sparse matrix over the patch's slots: row j is
  // (L u)_r = sum_e val[e] u[col[e]] - u[self[j]] + fixed_j, free columns only.
  const uint32_t rows = next_mark();
  size_t nr = 0, ne = 0;
  row_ptr_[0] = 0;
  auto add_row = [&](uint32_t r) {
    if (ring_stamp_[r] == rows) return;
    ring_stamp_[r] = rows;
    double fixed[3] = {0, 0, 0};
    for (uint32_t e = topo_.ring_offsets[r]; e < topo_.ring_offsets[r + 1]; ++e) {
      const uint32_t m = topo_.ring[e];
      if (is_free(m)) {
        col_[ne] = slot_[m];
        val_[ne++] = w_out_[e];
      } else {
        for (size_t k = 0; k < 3; ++k)
          fixed[k] += w_out_[e] * (double(x[stride * m + k]) - neutral_[3 * m + k]);
      }
    }
    const bool free_row = is_free(r);
    self_[nr] = free_row ? static_cast<int32_t>(slot_[r]) : -1;
    for (size_t k = 0; k < 3; ++k) {
      q0_[3 * nr + k] =
          fixed[k] - (free_row ? 0.0 : double(x[stride * r + k]) - neutral_[3 * r + k]);
    }
    row_ptr_[++nr] = static_cast<uint32_t>(ne);
  };
  // Rows: the free vertices, and the held feature points next to them (so that the fill
  // bends smoothly around a held point instead of meeting it in a cone). The patch's
  // outer edge has no rows: the fill may meet the still skin at an angle.
  for (size_t i = 0; i < patch_size_; ++i) {
    if (frozen_[i]) continue;
    const uint32_t v = patch_[i];
    add_row(v);
    for (uint32_t e = topo_.ring_offsets[v]; e < topo_.ring_offsets[v + 1]; ++e) {
      if (held_ && held_[topo_.ring[e]]) add_row(topo_.ring[e]);
    }
  }
  const size_t n = 3 * patch_size_;
  const double mu = membrane_;
  // out = L_F^T (L_F in + q0 * with_fixed), frozen slots the identity.
  auto normal = [&](const std::vector<double>& in, std::vector<double>& out, bool with_fixed) {
    std::fill_n(out.begin(), n, 0.0);
    for (size_t j = 0; j < nr; ++j) {
      double q[3] = {0, 0, 0};
      if (with_fixed) q[0] = q0_[3 * j], q[1] = q0_[3 * j + 1], q[2] = q0_[3 * j + 2];
      for (uint32_t e = row_ptr_[j]; e < row_ptr_[j + 1]; ++e) {
        const double* p = &in[3 * col_[e]];
        q[0] += val_[e] * p[0], q[1] += val_[e] * p[1], q[2] += val_[e] * p[2];
      }
      const int32_t self = self_[j];
      if (self >= 0) {
        const double* p = &in[3 * static_cast<size_t>(self)];
        q[0] -= p[0], q[1] -= p[1], q[2] -= p[2];
        double* o = &out[3 * static_cast<size_t>(self)];
        o[0] -= q[0], o[1] -= q[1], o[2] -= q[2];
      }
      for (uint32_t e = row_ptr_[j]; e < row_ptr_[j + 1]; ++e) {
        double* o = &out[3 * col_[e]];
        o[0] += val_[e] * q[0], o[1] += val_[e] * q[1], o[2] += val_[e] * q[2];
      }
    }
    if (mu > 0) {
      // + mu K: the membrane (Dirichlet) energy over the patch's edges, uniform weights.
      for (size_t i = 0; i < patch_size_; ++i) {
        if (frozen_[i]) continue;
        const uint32_t v = patch_[i];
        double acc[3] = {0, 0, 0};
        for (uint32_t e = topo_.ring_offsets[v]; e < topo_.ring_offsets[v + 1]; ++e) {
          const uint32_t m = topo_.ring[e];
          const bool mf = is_free(m);
          for (size_t k = 0; k < 3; ++k) {
            const double um =
                mf ? in[3 * slot_[m] + k]
                   : (with_fixed ? double(x[stride * m + k]) - neutral_[3 * m + k] : 0.0);
            acc[k] += (with_fixed ? 0.0 : in[3 * i + k]) - um;
          }
        }
        for (size_t k = 0; k < 3; ++k) out[3 * i + k] += mu * acc[k];
      }
    }
    for (size_t i = 0; i < patch_size_; ++i) {
      if (!frozen_[i]) continue;
      for (size_t k = 0; k < 3; ++k) out[3 * i + k] = with_fixed ? 0.0 : in[3 * i + k];
    }
  };
  // b = -L_F^T q0 (frozen: their DFFD place).
  std::fill_n(dir_.begin(), n, 0.0);
  normal(dir_, b_, true);
  double bnorm = 0;
  for (size_t i = 0; i < n; ++i) {
    b_[i] = frozen_[i / 3] ? u0_[i] : -b_[i];
    bnorm += b_[i] * b_[i];
  }
  normal(u_, ap_, false);
  double rr = 0;
  for (size_t i = 0; i < n; ++i) {
    res_[i] = b_[i] - ap_[i];
    dir_[i] = res_[i];
    rr += res_[i] * res_[i];
  }
  const double stop = kTolerance * kTolerance * bnorm;
  int it = 0;
  for (; it < kMaxIterations && rr > stop; ++it) {
    normal(dir_, ap_, false);
    double pap = 0;
    for (size_t i = 0; i < n; ++i) pap += dir_[i] * ap_[i];
    if (!(pap > 0)) break;
    const double alpha = rr / pap;
    double next = 0;
    for (size_t i = 0; i < n; ++i) {
      u_[i] += alpha * dir_[i];
      res_[i] -= alpha * ap_[i];
      next += res_[i] * res_[i];
    }
    const double beta = next / rr;
    rr = next;
    for (size_t i = 0; i < n; ++i) dir_[i] = res_[i] + beta * dir_[i];
  }
}

// The signed projected area ratio of triangle t with the patch at its DFFD place.
template <class T>
double FoldGuard::ratio_before(const T* x, size_t stride, size_t t) const {
  double p[3][3];
  for (size_t c = 0; c < 3; ++c) {
    const uint32_t v = tris_[3 * t + c];
    for (size_t k = 0; k < 3; ++k) {
      p[c][k] = stamp_[v] == frame_ ? neutral_[3 * v + k] + u0_[3 * slot_[v] + k]
                                    : double(x[stride * v + k]);
    }
  }
  return ratio_of(p[0], p[1], p[2], t);
}

// Looks at the guard's triangles around the patch after a fill: the movable corners of
// each one below kStillBad go into front_ (returns how many); `made` counts those the fill
// itself pushed below (they were not before). With `freeze`, those corners of the made
// ones that are in the patch are held at their DFFD place instead. Counts the triangles
// turned over before and after into `flipped_before` / `flipped_after`.
template <class T>
size_t FoldGuard::review(T* x, size_t stride, uint64_t moved, bool freeze, size_t* made,
                         size_t* flipped_before, size_t* flipped_after) {
  const uint32_t mark = next_mark();
  if (++tri_mark_ == 0) {
    std::fill(tri_stamp_.begin(), tri_stamp_.end(), 0);
    tri_mark_ = 1;
  }
  size_t count = 0;
  *made = *flipped_before = *flipped_after = 0;
  for (size_t i = 0; i < patch_size_; ++i) {
    const uint32_t v = patch_[i];
    for (uint32_t e = topo_.corner_offsets[v]; e < topo_.corner_offsets[v + 1]; ++e) {
      const uint32_t t = topo_.corners[e] / 3;
      if (tri_stamp_[t] == tri_mark_) continue;
      tri_stamp_[t] = tri_mark_;
      const double after = ratio(x, stride, t);
      const double before = ratio_before(x, stride, t);
      *flipped_before += before <= 0;
      *flipped_after += after <= 0;
      if (after >= kStillBad) continue;
      const bool made_here = before >= kStillBad;
      *made += made_here;
      for (size_t k = 0; k < 3; ++k) {
        const uint32_t w = tris_[3 * t + k];
        if (freeze && made_here && stamp_[w] == frame_) {
          const uint32_t j = slot_[w];
          frozen_[j] = 1;
          for (size_t c = 0; c < 3; ++c) {
            u_[3 * j + c] = u0_[3 * j + c];
            x[stride * w + c] = static_cast<T>(neutral_[3 * w + c] + u0_[3 * j + c]);
          }
        }
        if (!movable_now(w, moved) || ring_stamp_[w] == mark) continue;
        ring_stamp_[w] = mark;
        front_[count++] = w;
      }
    }
  }
  return count;
}

// Copies the patch's vertices and positions into (v, p); returns how many.
template <class T>
size_t FoldGuard::snapshot(const T* x, size_t stride, std::vector<uint32_t>& v,
                           std::vector<double>& p) const {
  for (size_t i = 0; i < patch_size_; ++i) {
    v[i] = patch_[i];
    for (size_t k = 0; k < 3; ++k) p[3 * i + k] = double(x[stride * patch_[i] + k]);
  }
  return patch_size_;
}

// Puts the patch's vertices back at their DFFD place (exactly: u0 is x - neutral in
// double, so neutral + u0 rounds back to the same float).
template <class T>
void FoldGuard::undo(T* x, size_t stride) const {
  for (size_t i = 0; i < patch_size_; ++i) {
    const uint32_t v = patch_[i];
    for (size_t k = 0; k < 3; ++k)
      x[stride * v + k] = static_cast<T>(neutral_[3 * v + k] + u0_[3 * i + k]);
  }
}

template <class T>
size_t FoldGuard::run(T* x, size_t stride, uint64_t moved, const uint8_t* held) {
  patch_size_ = 0;
  gave_way_ = 0;
  held_ = held;
  FoldGuardTrace* const trace = detail::fold_guard_trace;
  if (trace) {
    const uint32_t w = trace->watch;
    *trace = {};
    trace->watch = w;
    if (w < movable_.size())
      for (size_t k = 0; k < 3; ++k) trace->watch_in[k] = double(x[stride * w + k]);
  }
  if (tris_.empty()) return 0;
  double sigma = 0;
  size_t seeds = 0;
  bool stuck = false;  // a triangle turned over with no corner the fills may move
  low_count_ = 0;
  const uint32_t mark = next_mark();
  const size_t nt = tri_plans_.size();
  for (size_t t = 0; t < nt; ++t) {
    if (!(tri_plans_[t] & moved)) continue;
    // A float screen first (the fast path's padded positions, 4 lanes), the exact ratio
    // only near the threshold: most frames squeeze nothing, and this loop is their cost.
    if constexpr (std::is_same_v<T, float>) {
      if (stride == 4 && quick_ratio(x, t) >= kSqueeze + kScreenMargin) continue;
    }
    const double r = ratio(x, stride, t);
    if (r >= kSqueeze) continue;
    low_[low_count_++] = static_cast<uint32_t>(t);
    sigma = std::max(sigma, strength(r));
    bool any = false;
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = tris_[3 * t + k];
      if (!movable_now(v, moved)) continue;
      any = true;
      if (ring_stamp_[v] == mark) continue;
      ring_stamp_[v] = mark;
      seeds_[seeds++] = v;
    }
    stuck = stuck || (!any && r <= 0);
  }
  if (trace) trace->squeezed = static_cast<uint32_t>(low_count_), trace->sigma = sigma;
  // What the trace reports at the end of the frame.
  auto done = [&] {
    if (trace) {
      trace->changed = static_cast<uint32_t>(patch_size_);
      trace->gave_way = gave_way_;
      if (const uint32_t w = trace->watch; w < movable_.size()) {
        double d2 = 0;
        for (size_t k = 0; k < 3; ++k)
          d2 += (double(x[stride * w + k]) - trace->watch_in[k]) *
                (double(x[stride * w + k]) - trace->watch_in[k]);
        trace->watch_moved = std::sqrt(d2);
      }
    }
    held_ = nullptr;
    return patch_size_;
  };
  if (seeds == 0) {
    if (stuck && untangle_on_) {  // only giving way can help
      new_patch();
      untangle(x, stride, moved);
      if (trace) trace->stuck_only = true;
    }
    return done();
  }
  // The untangler first, from the DFFD: where it unfolds everything, it changes the least
  // (a fill reshapes its whole patch; on the samples its corrections were up to 17 mm, the
  // untangler's under 2 mm, and ten times faster). Squeezes that turn nothing over (or
  // nearly) are the fills' alone, which fade in with the squeeze.
  if (untangle_on_) {
    new_patch();
    bool clean = false;
    untangle(x, stride, moved, true, &clean);
    if (clean) {
      if (trace) trace->untangled_first = true;
      return done();
    }
  }
  // First a thin-plate fill, which mends a fold around a feature point exactly; while
  // skin is still turned over, more from the DFFD with a membrane term, which spreads a
  // wide squeeze further (a thin plate overshoots there); the fill that leaves the fewest
  // triangles turned over stays.
  long best = 0;
  size_t kept = 0;
  for (size_t m = 0; m < std::size(kMembranes); ++m) {
    if (trace) trace->fills = static_cast<int>(m) + 1;
    const long net = attempt(x, stride, moved, seeds, sigma, kMembranes[m]);
    if (trace) trace->fill_net[m] = net, trace->fill_patch[m] = static_cast<uint32_t>(patch_size_);
    if (remaining_ == 0 && m == 0) {
      // Nothing turned over; the untangler lifts what the fill left barely above it.
      if (trace) trace->fill_kept = 0;
      if (untangle_on_) untangle(x, stride, moved);
      return done();
    }
    if (net < best) {
      if (trace) trace->fill_kept = static_cast<int>(m);
      best = net;
      kept = snapshot(x, stride, saved_v_, saved_x_);
    }
    undo(x, stride);  // back to the DFFD for the next try (or the best one's positions below)
    if (remaining_ == 0) break;
  }
  // changed() lists the best fill's patch; every other vertex is back at its DFFD place.
  new_patch();
  for (size_t i = 0; i < kept; ++i) {
    const uint32_t v = saved_v_[i];
    for (size_t k = 0; k < 3; ++k) x[stride * v + k] = static_cast<T>(saved_x_[3 * i + k]);
    add(v);
  }
  if (untangle_on_) untangle(x, stride, moved);
  return done();
}

// One fill from the DFFD's displacements in x: a patch around `seeds` (in seeds_), grown
// while triangles stay squeezed, then kept or undone. Returns the change in the count of
// triangles turned over (0 when undone) and leaves the count after it in remaining_.
template <class T>
long FoldGuard::attempt(T* x, size_t stride, uint64_t moved, size_t seeds, double sigma,
                        double membrane) {
  new_patch();
  membrane_ = membrane;
  for (size_t i = 0; i < seeds; ++i) {
    add(seeds_[i]);
    front_[i] = seeds_[i];
  }
  grow(seeds, kRings, moved);
  load(x, stride, 0);
  int rings = kRings;
  size_t flipped_before = 0, flipped_after = 0;
  bool freeze = false;
  size_t last_bad = 0;
  // The best round so far, by the change in the count of turned-over triangles (the
  // counts cover the triangles around the patch, outside which nothing changes): 0 with
  // nothing kept is the DFFD itself.
  long best = 0;
  size_t best_size = 0;
  size_t best_remaining = 0;
  bool first_review = true;
  for (int round = 0; round <= kRounds; ++round) {
    if (FoldGuardTrace* t = detail::fold_guard_trace; t && t->fills > 0)
      t->fill_rounds[t->fills - 1] = round + 1;
    relax(x, stride);
    // The fill fades in with the squeeze (sigma), so that over an animation the guard
    // takes over gradually; a triangle still turned over takes it fully.
    for (size_t i = 0; i < patch_size_; ++i) {
      const uint32_t v = patch_[i];
      for (size_t k = 0; k < 3; ++k) {
        const double u = u0_[3 * i + k] + sigma * (u_[3 * i + k] - u0_[3 * i + k]);
        x[stride * v + k] = static_cast<T>(neutral_[3 * v + k] + u);
      }
    }
    size_t made = 0;
    const size_t bad = review(x, stride, moved, freeze, &made, &flipped_before, &flipped_after);
    if (first_review) best_remaining = flipped_before;
    first_review = false;
    const long net = static_cast<long>(flipped_after) - static_cast<long>(flipped_before);
    if (net < best) {
      best = net;
      best_remaining = flipped_after;
      best_size = snapshot(x, stride, best_v_, best_x_);
    }
    if (bad == 0 || freeze) break;
    // No progress since the last round (the fold is not the patch's size): stop.
    if (round > 0 && bad >= last_bad) break;
    last_bad = bad;
    // Too little room: the patch grows around what is still squeezed. When it cannot
    // grow any more, what the fill itself squeezed goes back to the DFFD for one last fill.
    sigma = 1;
    rings *= 2;
    const size_t before = patch_size_;
    for (size_t i = 0; i < bad; ++i) add(front_[i]);
    grow(bad, rings, moved);
    load(x, stride, before);
    if (patch_size_ == before) {
      if (made == 0) break;
      freeze = true;
      review(x, stride, moved, true, &made, &flipped_before, &flipped_after);
    }
  }
  // The best round stays (the DFFD, undone, when no fill leaves fewer triangles turned
  // over: do no harm). The patch only grows, so the best round's vertices are in it.
  const long last = static_cast<long>(flipped_after) - static_cast<long>(flipped_before);
  if (last > best || best_size == 0) {
    undo(x, stride);
    for (size_t i = 0; i < best_size; ++i) {
      const uint32_t v = best_v_[i];
      for (size_t k = 0; k < 3; ++k) x[stride * v + k] = static_cast<T>(best_x_[3 * i + k]);
    }
  }
  remaining_ = best_remaining;
  return best;
}

template size_t FoldGuard::run<float>(float*, size_t, uint64_t, const uint8_t*);
template size_t FoldGuard::run<double>(double*, size_t, uint64_t, const uint8_t*);
// Used from fold_untangle.cpp: without these, only the inlining of an -O2 build hides the
// missing definitions (a Release build fails to link).
template double FoldGuard::ratio<float>(const float*, size_t, size_t) const;
template double FoldGuard::ratio<double>(const double*, size_t, size_t) const;

}  // namespace m4face::deform
