// The fold guard's one solver (see fold_guard.h for what it minimises and why).
#include "fold_guard.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace m4face::deform {
namespace {

// The edge term's weight against the penalty's: how much the skin resists leaving the
// DFFD's shape. Small, so that a turned-over triangle is lifted back above 0.
constexpr double kStiffness = 0.003;
// A tiny pull of every free vertex to its DFFD place (relative to its edges' weight), so
// that a patch touching no fixed vertex still has one minimum.
constexpr double kAnchor = 1e-6;
// The pull of a partly free vertex (freedom rho in (0, 1), fold_guard.h) to its DFFD place:
// kPartial (1 / rho - 1) times its edges' weight, infinite (fixed) at rho = 0.
constexpr double kPartial = 1.0;
// The patch: as many rings around the seeds' corners as they travelled (x kReach, in edge
// lengths), within [kMinRings, kMaxRings], at most kMaxFree vertices.
constexpr double kReach = 1.5;
constexpr int kMinRings = 2;
constexpr int kMaxRings = 24;
constexpr size_t kMaxFree = 1500;
// Gauss-Newton steps and CG iterations per step; a step that lowers F by less than
// kConverged of it ends the solve.
constexpr int kSteps = 16;
constexpr int kCgSteps = 40;
constexpr double kConverged = 1e-5;
// CG iterations of the membrane fill the solve starts from.
constexpr int kFillSteps = 200;
// The float screen's margin over kOnset (its rounding is far below).
constexpr float kScreenMargin = 0.01f;

// d r / d corner, for the corners a, b, c of a triangle with scaled normal q:
// r = q . ((b - a) x (c - a)), so dr/db = (c - a) x q, dr/dc = q x (b - a), dr/da = -(both).
void ratio_gradient(const double* a, const double* b, const double* c, const double* q, double* g) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  g[3] = w[1] * q[2] - w[2] * q[1];
  g[4] = w[2] * q[0] - w[0] * q[2];
  g[5] = w[0] * q[1] - w[1] * q[0];
  g[6] = q[1] * u[2] - q[2] * u[1];
  g[7] = q[2] * u[0] - q[0] * u[2];
  g[8] = q[0] * u[1] - q[1] * u[0];
  for (size_t k = 0; k < 3; ++k) g[k] = -g[3 + k] - g[6 + k];
}

// Compressed sparse rows from (row, value) pairs.
void build_rows(size_t rows, const std::vector<std::pair<uint32_t, uint32_t>>& pairs,
                std::vector<uint32_t>& offsets, std::vector<uint32_t>& values) {
  offsets.assign(rows + 1, 0);
  for (const auto& p : pairs) ++offsets[p.first + 1];
  for (size_t i = 0; i < rows; ++i) offsets[i + 1] += offsets[i];
  values.resize(pairs.size());
  std::vector<uint32_t> fill(offsets.begin(), offsets.end() - 1);
  for (const auto& p : pairs) values[fill[p.first]++] = p.second;
}

}  // namespace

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
  double mean_area = 0;
  size_t counted = 0;
  std::vector<double> n0;
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const uint32_t a = triangles[t], b = triangles[t + 1], c = triangles[t + 2];
    if (!movable_[a] && !movable_[b] && !movable_[c] && !give_way_[a] && !give_way_[b] &&
        !give_way_[c])
      continue;
    const double* pa = &neutral_[3 * a];
    const double* pb = &neutral_[3 * b];
    const double* pc = &neutral_[3 * c];
    const double e1[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
    const double e2[3] = {pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]};
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    tris_.insert(tris_.end(), {a, b, c});
    n0.insert(n0.end(), n, n + 3);
    mean_area += std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    ++counted;
  }
  mean_area /= std::max<size_t>(counted, 1);
  // Degenerate neutral triangles say nothing about folding: ratio 1 always.
  const size_t nt = tris_.size() / 3;
  tri_scale_.assign(3 * nt, 0.0);
  tri_plans_.assign(nt, 0);
  tri_scale4_.assign(nt, V4f{0, 0, 0, 0});
  std::vector<std::pair<uint32_t, uint32_t>> vt, adj;
  for (size_t t = 0; t < nt; ++t) {
    const double* n = &n0[3 * t];
    const double a2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    if (a2 > 1e-12 * mean_area * mean_area) {
      for (size_t k = 0; k < 3; ++k) tri_scale_[3 * t + k] = n[k] / a2;
      tri_scale4_[t] = V4f{float(n[0] / a2), float(n[1] / a2), float(n[2] / a2), 0};
    }
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = tris_[3 * t + k];
      if (plan_[v] >= 0) tri_plans_[t] |= uint64_t{1} << plan_[v];
      vt.emplace_back(v, static_cast<uint32_t>(t));
    }
  }
  // One-rings over every skin triangle (a free vertex's fixed neighbours hold the patch).
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = triangles[t + k], w = triangles[t + (k + 1) % 3];
      adj.emplace_back(v, w);
      adj.emplace_back(w, v);
    }
  }
  std::sort(adj.begin(), adj.end());
  adj.erase(std::unique(adj.begin(), adj.end()), adj.end());
  build_rows(nv, adj, adj_offsets_, adj_);
  build_rows(nv, vt, vt_offsets_, vt_);
  edge_w_.resize(adj_.size());
  size_t max_degree = 1, max_vt = 1;
  for (size_t v = 0; v < nv; ++v) {
    max_degree = std::max<size_t>(max_degree, adj_offsets_[v + 1] - adj_offsets_[v]);
    max_vt = std::max<size_t>(max_vt, vt_offsets_[v + 1] - vt_offsets_[v]);
    for (uint32_t e = adj_offsets_[v]; e < adj_offsets_[v + 1]; ++e) {
      const uint32_t m = adj_[e];
      double l2 = 0;
      for (size_t k = 0; k < 3; ++k)
        l2 += (neutral_[3 * v + k] - neutral_[3 * m + k]) *
              (neutral_[3 * v + k] - neutral_[3 * m + k]);
      edge_w_[e] = l2 > 0 ? 1 / l2 : 0;
    }
  }

  max_free_ = std::min(nv, kMaxFree);
  max_tris_ = std::min(nt, max_free_ * max_vt);
  const size_t max_slots = std::min(nv, max_free_ * (1 + max_degree + 2 * max_vt));
  stamp_.assign(nv, 0);
  slot_.assign(nv, 0);
  tri_stamp_.assign(nt, 0);
  seeds_.resize(max_free_);
  seed_r_.resize(max_free_);
  front_.resize(8 * max_free_);  // a vertex re-enters when its freedom rises
  rho_.resize(max_free_);
  anchor_.resize(max_free_);
  free_v_.resize(max_slots);
  p_.resize(3 * max_slots);
  ref_.resize(3 * max_slots);
  ptri_.resize(max_tris_);
  pcorner_.resize(3 * max_tris_);
  grad_r_.resize(9 * max_tris_);
  resid_.resize(max_tris_);
  pedge_offsets_.resize(max_free_ + 1);
  pedge_.resize(max_free_ * max_degree);
  pedge_w_.resize(max_free_ * max_degree);
  for (auto* b : {&g_, &d_, &r_, &z_, &s_, &hs_, &start_}) b->resize(3 * max_free_);
  diag_.resize(max_free_);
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
  const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double* q = &tri_scale_[3 * t];
  if (q[0] == 0 && q[1] == 0 && q[2] == 0) return 1;
  return q[0] * (e1[1] * e2[2] - e1[2] * e2[1]) + q[1] * (e1[2] * e2[0] - e1[0] * e2[2]) +
         q[2] * (e1[0] * e2[1] - e1[1] * e2[0]);
}

template <class T>
double FoldGuard::ratio(const T* x, size_t stride, size_t t) const {
  double p[3][3];
  for (size_t c = 0; c < 3; ++c) {
    const T* q = x + stride * tris_[3 * t + c];
    for (size_t k = 0; k < 3; ++k) p[c][k] = double(q[k]);
  }
  return ratio_of(p[0], p[1], p[2], t);
}

uint32_t FoldGuard::next_mark(std::vector<uint32_t>& stamps, uint32_t& mark) {
  if (++mark == 0) {  // wrapped: start again (once in 4 billion frames)
    std::fill(stamps.begin(), stamps.end(), 0);
    mark = 1;
  }
  return mark;
}

bool FoldGuard::next_to_held(uint32_t v) const {
  if (!held_) return false;
  for (uint32_t e = adj_offsets_[v]; e < adj_offsets_[v + 1]; ++e)
    if (held_[adj_[e]]) return true;
  return false;
}

bool FoldGuard::may_move(uint32_t v, uint64_t moved) const {
  if (held_ && held_[v]) return false;
  if (movable_[v] && ((moved >> plan_[v]) & 1)) return true;
  return give_way_[v] && next_to_held(v);
}

// The seeds: the moved plans' triangles below kOnset (at most max_free_ of them).
template <class T>
size_t FoldGuard::screen(const T* x, size_t stride, uint64_t moved) {
  size_t seeds = 0;
  r_min_ = kOnset;
  const size_t nt = tri_plans_.size();
  for (size_t t = 0; t < nt && seeds < max_free_; ++t) {
    if (!(tri_plans_[t] & moved)) continue;
    // A float screen first (the fast path's padded positions): most frames squeeze
    // nothing, and this loop is their whole cost.
    if constexpr (std::is_same_v<T, float>) {
      if (stride == 4 && quick_ratio(x, t) >= float(kOnset) + kScreenMargin) continue;
    }
    const double r = ratio(x, stride, t);
    if (r < kOnset) {
      seed_r_[seeds] = r;
      seeds_[seeds++] = static_cast<uint32_t>(t);
      r_min_ = std::min(r_min_, r);
    }
  }
  return seeds;
}

// Adds v to the free set if it may move and there is room; true if added.
template <class T>
bool FoldGuard::free_vertex(const T* x, size_t stride, uint32_t v, uint64_t moved) {
  if (stamp_[v] == mark_ || free_ >= max_free_ || !may_move(v, moved)) return false;
  stamp_[v] = mark_;
  slot_[v] = static_cast<uint32_t>(free_);
  free_v_[free_] = v;
  for (size_t k = 0; k < 3; ++k)
    p_[3 * free_ + k] = ref_[3 * free_ + k] = double(x[stride * v + k]);
  ++free_;
  return true;
}

template <class T>
void FoldGuard::build_patch(const T* x, size_t stride, uint64_t moved, size_t seeds) {
  next_mark(stamp_, mark_);
  free_ = slots_ = ptri_count_ = 0;
  // Each seed's corners get a freedom rho_t = w_t R_t: w_t = smoothstep of its squeeze
  // (0 at kOnset, 1 turned over), R_t = kReach x how far its corners travelled, in edge
  // lengths (at least kMinRings). Freedom spreads over the skin that may move, one less
  // per ring (rho_i = max over neighbours of rho_j - 1); vertices with rho > 0 are free,
  // pulled to their DFFD place the more the closer rho is to 0 (anchor_). Every step is
  // continuous in the positions, so a vertex joins the patch with no motion at all.
  size_t queue = 0;
  auto raise = [&](uint32_t v, double rho) {
    if (rho <= 0) return;
    if (stamp_[v] == mark_) {
      const uint32_t i = slot_[v];
      if (rho <= rho_[i]) return;
      rho_[i] = rho;
    } else {
      if (!free_vertex(x, stride, v, moved)) return;
      rho_[free_ - 1] = rho;
    }
    if (queue < front_.size()) front_[queue++] = v;
  };
  for (size_t i = 0; i < seeds; ++i) {
    const uint32_t t = seeds_[i];
    const double q = std::clamp((kOnset - seed_r_[i]) / kOnset, 0.0, 1.0);
    const double w = q * q * (3 - 2 * q);
    double reach = 0;
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = tris_[3 * t + k];
      double d2 = 0, ew = 0;
      for (size_t j = 0; j < 3; ++j) {
        const double d = double(x[stride * v + j]) - neutral_[3 * v + j];
        d2 += d * d;
      }
      const uint32_t degree = adj_offsets_[v + 1] - adj_offsets_[v];
      for (uint32_t e = adj_offsets_[v]; e < adj_offsets_[v + 1]; ++e) ew += edge_w_[e];
      if (degree > 0) reach = std::max(reach, std::sqrt(d2 * ew / degree));
    }
    const double rho = w * std::clamp(kReach * reach, double(kMinRings), double(kMaxRings));
    for (size_t k = 0; k < 3; ++k) raise(tris_[3 * t + k], rho);
  }
  // Label-correcting spread (a vertex whose freedom rose spreads again), bounded by the
  // queue's size and kMaxFree.
  for (size_t head = 0; head < queue; ++head) {
    const uint32_t v = front_[head];
    const double rho = rho_[slot_[v]] - 1;
    if (rho <= 0) continue;
    for (uint32_t e = adj_offsets_[v]; e < adj_offsets_[v + 1]; ++e) raise(adj_[e], rho);
  }
  for (size_t i = 0; i < free_; ++i) {
    double wsum = 0;
    const uint32_t v = free_v_[i];
    for (uint32_t e = adj_offsets_[v]; e < adj_offsets_[v + 1]; ++e)
      wsum += kStiffness * edge_w_[e];
    anchor_[i] = wsum * (kAnchor + kPartial * (1 / std::min(1.0, rho_[i]) - 1));
  }
  // Fixed slots for the free vertices' other neighbours: their positions stay.
  slots_ = free_;
  auto slot_of = [&](uint32_t v) -> int32_t {
    if (stamp_[v] != mark_) {
      if (slots_ >= free_v_.size()) return -1;
      stamp_[v] = mark_;
      slot_[v] = static_cast<uint32_t>(slots_);
      free_v_[slots_] = v;
      for (size_t k = 0; k < 3; ++k)
        p_[3 * slots_ + k] = ref_[3 * slots_ + k] = double(x[stride * v + k]);
      ++slots_;
    }
    return static_cast<int32_t>(slot_[v]);
  };
  // The patch's triangles (those with a free corner) and the free vertices' edges.
  next_mark(tri_stamp_, tri_mark_);
  size_t ne = 0;
  pedge_offsets_[0] = 0;
  for (size_t i = 0; i < free_; ++i) {
    const uint32_t v = free_v_[i];
    for (uint32_t e = vt_offsets_[v]; e < vt_offsets_[v + 1]; ++e) {
      const uint32_t t = vt_[e];
      if (tri_stamp_[t] == tri_mark_ || ptri_count_ >= max_tris_) continue;
      tri_stamp_[t] = tri_mark_;
      int32_t c[3];
      for (size_t k = 0; k < 3; ++k) c[k] = slot_of(tris_[3 * t + k]);
      if (c[0] < 0 || c[1] < 0 || c[2] < 0) continue;
      ptri_[ptri_count_] = t;
      for (size_t k = 0; k < 3; ++k) pcorner_[3 * ptri_count_ + k] = c[k];
      ++ptri_count_;
    }
    for (uint32_t e = adj_offsets_[v]; e < adj_offsets_[v + 1]; ++e) {
      const int32_t m = slot_of(adj_[e]);
      if (m < 0 || ne >= pedge_.size()) continue;
      pedge_[ne] = m;
      pedge_w_[ne++] = kStiffness * edge_w_[e];
    }
    pedge_offsets_[i + 1] = static_cast<uint32_t>(ne);
  }
}

// F at the current positions (fold_guard.h).
double FoldGuard::energy() {
  double f = 0;
  for (size_t i = 0; i < ptri_count_; ++i) {
    const int32_t* c = &pcorner_[3 * i];
    const double r = ratio_of(&p_[3 * c[0]], &p_[3 * c[1]], &p_[3 * c[2]], ptri_[i]);
    if (r < kOnset) f += 0.5 * (kOnset - r) * (kOnset - r);
  }
  for (size_t i = 0; i < free_; ++i) {
    double wsum = 0;
    for (uint32_t e = pedge_offsets_[i]; e < pedge_offsets_[i + 1]; ++e) {
      const size_t m = static_cast<size_t>(pedge_[e]);
      if (m < free_ && m < i) continue;  // each free-free edge once
      double d2 = 0;
      for (size_t k = 0; k < 3; ++k) {
        const double um = m < free_ ? p_[3 * m + k] - ref_[3 * m + k] : 0.0;
        const double d = (p_[3 * i + k] - ref_[3 * i + k]) - um;
        d2 += d * d;
      }
      f += 0.5 * pedge_w_[e] * d2;
      wsum += pedge_w_[e];
    }
    double u2 = 0;
    for (size_t k = 0; k < 3; ++k)
      u2 += (p_[3 * i + k] - ref_[3 * i + k]) * (p_[3 * i + k] - ref_[3 * i + k]);
    (void)wsum;
    f += 0.5 * anchor_[i] * u2;
  }
  return f;
}

// The start of the solve: the DFFD blended towards a membrane fill of the displacements
// (the free vertices' displacement the edge-weighted mean of their neighbours', the
// fixed ones, held points included, as they are), by beta = (kOnset - r_min) / kOnset
// clamped to [0, 1], r_min the deepest seed: the DFFD itself at the onset, the fill once
// a triangle is turned over. A fill drags the skin ahead of a far-travelled point along,
// which the solve alone, from the DFFD, cannot always do (it stops with the triangles
// ahead still turned over); the blend keeps the start, and so the result, continuous.
void FoldGuard::start_from_fill() {
  const double beta = std::clamp((kOnset - r_min_) / kOnset, 0.0, 1.0);
  if (beta == 0) return;
  const size_t n = 3 * free_;
  auto u_of = [&](size_t s, size_t k) { return p_[3 * s + k] - neutral_[3 * free_v_[s] + k]; };
  // L u = b over the free slots, by Jacobi-preconditioned CG from the DFFD's u (in d_).
  for (size_t i = 0; i < free_; ++i) {
    double wsum = 0, b[3] = {0, 0, 0};
    for (uint32_t e = pedge_offsets_[i]; e < pedge_offsets_[i + 1]; ++e) {
      const size_t m = static_cast<size_t>(pedge_[e]);
      wsum += pedge_w_[e];
      if (m >= free_)
        for (size_t k = 0; k < 3; ++k) b[k] += pedge_w_[e] * u_of(m, k);
    }
    diag_[i] = wsum + anchor_[i];
    for (size_t k = 0; k < 3; ++k) {
      g_[3 * i + k] = b[k] + anchor_[i] * u_of(i, k);  // b (the anchor: to the DFFD's u)
      d_[3 * i + k] = u_of(i, k);
    }
  }
  auto apply_l = [&](const std::vector<double>& in, std::vector<double>& out) {
    for (size_t i = 0; i < free_; ++i) {
      double acc[3] = {0, 0, 0};
      for (uint32_t e = pedge_offsets_[i]; e < pedge_offsets_[i + 1]; ++e) {
        const size_t m = static_cast<size_t>(pedge_[e]);
        if (m < free_)
          for (size_t k = 0; k < 3; ++k) acc[k] += pedge_w_[e] * in[3 * m + k];
      }
      for (size_t k = 0; k < 3; ++k) out[3 * i + k] = diag_[i] * in[3 * i + k] - acc[k];
    }
  };
  apply_l(d_, hs_);
  double rz = 0, bnorm = 0;
  for (size_t i = 0; i < n; ++i) {
    r_[i] = g_[i] - hs_[i];
    z_[i] = r_[i] / std::max(diag_[i / 3], 1e-30);
    s_[i] = z_[i];
    rz += r_[i] * z_[i];
    bnorm += g_[i] * g_[i];
  }
  for (int it = 0; it < kFillSteps && rz > 0; ++it) {
    apply_l(s_, hs_);
    double shs = 0;
    for (size_t i = 0; i < n; ++i) shs += s_[i] * hs_[i];
    if (!(shs > 0)) break;
    const double alpha = rz / shs;
    double rr = 0, next = 0;
    for (size_t i = 0; i < n; ++i) {
      d_[i] += alpha * s_[i];
      r_[i] -= alpha * hs_[i];
      rr += r_[i] * r_[i];
      z_[i] = r_[i] / std::max(diag_[i / 3], 1e-30);
      next += r_[i] * z_[i];
    }
    if (rr < 1e-12 * bnorm) break;
    const double beta_cg = next / rz;
    rz = next;
    for (size_t i = 0; i < n; ++i) s_[i] = z_[i] + beta_cg * s_[i];
  }
  for (size_t i = 0; i < free_; ++i) {
    const double* q = &neutral_[3 * free_v_[i]];
    for (size_t k = 0; k < 3; ++k) {
      const double filled = q[k] + d_[3 * i + k];
      if (std::isfinite(filled))
        p_[3 * i + k] = ref_[3 * i + k] + beta * (filled - ref_[3 * i + k]);
    }
  }
}

void FoldGuard::solve() {
  const size_t n = 3 * free_;
  start_from_fill();
  double f0 = energy();
  for (int step = 0; step < kSteps && f0 > 0; ++step) {
    // The residuals and gradients of the active triangles, once per step.
    std::fill_n(g_.begin(), n, 0.0);
    std::fill_n(diag_.begin(), free_, 0.0);
    for (size_t i = 0; i < ptri_count_; ++i) {
      const int32_t* c = &pcorner_[3 * i];
      const double* a = &p_[3 * c[0]];
      const double* b = &p_[3 * c[1]];
      const double* cc = &p_[3 * c[2]];
      const double r = ratio_of(a, b, cc, ptri_[i]);
      resid_[i] = r < kOnset ? kOnset - r : 0.0;
      if (resid_[i] == 0) continue;
      double* gr = &grad_r_[9 * i];
      ratio_gradient(a, b, cc, &tri_scale_[3 * ptri_[i]], gr);
      for (size_t k = 0; k < 3; ++k) {
        const size_t s = static_cast<size_t>(c[k]);
        if (s >= free_) continue;
        for (size_t j = 0; j < 3; ++j) g_[3 * s + j] -= resid_[i] * gr[3 * k + j];
        diag_[s] +=
            gr[3 * k] * gr[3 * k] + gr[3 * k + 1] * gr[3 * k + 1] + gr[3 * k + 2] * gr[3 * k + 2];
      }
    }
    for (size_t i = 0; i < free_; ++i) {
      double wsum = 0;
      for (uint32_t e = pedge_offsets_[i]; e < pedge_offsets_[i + 1]; ++e) {
        const size_t m = static_cast<size_t>(pedge_[e]);
        const double w = pedge_w_[e];
        for (size_t k = 0; k < 3; ++k) {
          const double um = m < free_ ? p_[3 * m + k] - ref_[3 * m + k] : 0.0;
          g_[3 * i + k] += w * ((p_[3 * i + k] - ref_[3 * i + k]) - um);
        }
        wsum += w;
      }
      for (size_t k = 0; k < 3; ++k)
        g_[3 * i + k] += anchor_[i] * (p_[3 * i + k] - ref_[3 * i + k]);
      diag_[i] += wsum + anchor_[i];
    }
    // H d = -g, H = sum over the active triangles of grad r grad r^T + the edge Laplacian.
    auto apply_h = [&](const std::vector<double>& in, std::vector<double>& out) {
      std::fill_n(out.begin(), n, 0.0);
      for (size_t i = 0; i < ptri_count_; ++i) {
        if (resid_[i] == 0) continue;
        const int32_t* c = &pcorner_[3 * i];
        const double* gr = &grad_r_[9 * i];
        double dot = 0;
        for (size_t k = 0; k < 3; ++k) {
          const size_t s = static_cast<size_t>(c[k]);
          if (s < free_)
            dot += gr[3 * k] * in[3 * s] + gr[3 * k + 1] * in[3 * s + 1] +
                   gr[3 * k + 2] * in[3 * s + 2];
        }
        for (size_t k = 0; k < 3; ++k) {
          const size_t s = static_cast<size_t>(c[k]);
          if (s >= free_) continue;
          for (size_t j = 0; j < 3; ++j) out[3 * s + j] += dot * gr[3 * k + j];
        }
      }
      for (size_t i = 0; i < free_; ++i) {
        double wsum = 0;
        for (uint32_t e = pedge_offsets_[i]; e < pedge_offsets_[i + 1]; ++e) {
          const size_t m = static_cast<size_t>(pedge_[e]);
          const double w = pedge_w_[e];
          for (size_t k = 0; k < 3; ++k)
            out[3 * i + k] += w * (in[3 * i + k] - (m < free_ ? in[3 * m + k] : 0.0));
          wsum += w;
        }
        for (size_t k = 0; k < 3; ++k) out[3 * i + k] += kAnchor * wsum * in[3 * i + k];
      }
    };
    std::fill_n(d_.begin(), n, 0.0);
    double rz = 0, bnorm = 0;
    for (size_t i = 0; i < n; ++i) {
      r_[i] = -g_[i];
      z_[i] = r_[i] / std::max(diag_[i / 3], 1e-30);
      s_[i] = z_[i];
      rz += r_[i] * z_[i];
      bnorm += r_[i] * r_[i];
    }
    if (!(bnorm > 0)) break;
    for (int it = 0; it < kCgSteps; ++it) {
      apply_h(s_, hs_);
      double shs = 0;
      for (size_t i = 0; i < n; ++i) shs += s_[i] * hs_[i];
      if (!(shs > 0)) break;
      const double alpha = rz / shs;
      double rr = 0, next = 0;
      for (size_t i = 0; i < n; ++i) {
        d_[i] += alpha * s_[i];
        r_[i] -= alpha * hs_[i];
        rr += r_[i] * r_[i];
        z_[i] = r_[i] / std::max(diag_[i / 3], 1e-30);
        next += r_[i] * z_[i];
      }
      if (rr < 1e-10 * bnorm) break;
      const double beta = next / rz;
      rz = next;
      for (size_t i = 0; i < n; ++i) s_[i] = z_[i] + beta * s_[i];
    }
    // Backtracking: the step stays when F falls.
    std::copy_n(p_.begin(), n, start_.begin());
    double f = f0, s = 1;
    bool fell = false;
    for (int tries = 0; tries < 10 && !fell; ++tries, s *= 0.5) {
      for (size_t i = 0; i < n; ++i) p_[i] = start_[i] + s * d_[i];
      f = energy();
      fell = f < f0;
    }
    if (!fell) {
      std::copy_n(start_.begin(), n, p_.begin());
      break;
    }
    const bool converged = f0 - f <= kConverged * f0;
    f0 = f;
    if (converged) break;
  }
}

template <class T>
size_t FoldGuard::run(T* x, size_t stride, uint64_t moved, const uint8_t* held) {
  changed_ = 0;
  gave_way_ = 0;
  held_ = held;
  if (tris_.empty()) return 0;
  const size_t seeds = screen(x, stride, moved);
  if (seeds > 0) build_patch(x, stride, moved, seeds);
  if (seeds == 0 || free_ == 0) {
    held_ = nullptr;
    return 0;
  }
  solve();
  bool finite = true;
  for (size_t i = 0; i < 3 * free_; ++i) finite = finite && std::isfinite(p_[i]);
  if (finite) {
    for (size_t i = 0; i < free_; ++i) {
      const uint32_t v = free_v_[i];
      for (size_t k = 0; k < 3; ++k) x[stride * v + k] = static_cast<T>(p_[3 * i + k]);
      if (!((moved >> plan_[v]) & 1)) gave_way_ |= uint64_t{1} << plan_[v];
    }
    changed_ = free_;
  }
  held_ = nullptr;
  return changed_;
}

template size_t FoldGuard::run<float>(float*, size_t, uint64_t, const uint8_t*);
template size_t FoldGuard::run<double>(double*, size_t, uint64_t, const uint8_t*);

}  // namespace m4face::deform
