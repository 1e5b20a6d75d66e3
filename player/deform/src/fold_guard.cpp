// The fold guard's one solver (fold_guard.h says what it minimises and why).
#include "fold_guard.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

namespace m4face::deform {
namespace {

// phi, a triangle's squeeze: a smoothstep from 0 at kOn to 1 at kFull.
constexpr double kOn = FoldGuard::kOnset;
constexpr double kFull = 0.1;
// psi's curvature grows linearly from 0 at kOn to 1 at kOn - kSoft (C2 penalty:
// a triangle entering the penalty changes neither the gradient nor the Gauss-Newton
// matrix at once).
constexpr double kSoft = 0.2;
// Freedom lost per ring away from a squeezed triangle (so at most 1 / kFalloff rings).
constexpr double kFalloff = 0.2;
// The edge term's weight against the penalty's.
constexpr double kStiffness = 0.003;
// The anchor to the DFFD against a vertex's edge stiffness, at freedom 1/2.
constexpr double kAnchor = 1.0;
// Gauss-Newton steps, and conjugate-gradient iterations per step: fixed (see the rule).
constexpr int kSteps = 20;
constexpr int kCgSteps = 30;
// A frame is corrected when its fold amplitude (fold_amplitude()) is below kHorizon
// times its motion, fully from kFullHorizon; the solve is at kPast times the fold
// amplitude (just past the fold). Triangles whose fold amplitude is above kKeep cannot be
// below kOnset there.
constexpr double kHorizon = 8;
constexpr double kFullHorizon = 4;
constexpr double kPast = 1.25;
constexpr double kKeep = kHorizon * kPast / 0.6 + 1;
// Passes (each on the last one's result); from pass kHomPasses on, a pass solves at the
// frame itself when it is past kPast times its fold amplitude.
constexpr int kPasses = 1;
constexpr int kHomPasses = 1;
// A step moves no vertex further than this many of its neutral edge lengths (a smooth
// scale of the whole step, not a clamp per vertex).
constexpr double kMaxStep = 0.25;
// The patch's size limit, in vertices (the bound on the guard's time per frame).
constexpr size_t kMaxFree = 1500;
// The float screen's margin over kOn (its rounding is far below).
constexpr float kScreenMargin = 0.01f;

double smooth(double a) {
  a = std::clamp(a, 0.0, 1.0);
  return a * a * (3 - 2 * a);
}

double phi(double r) {
  const double a = std::clamp((kOn - r) / (kOn - kFull), 0.0, 1.0);
  return a * a * (3 - 2 * a);
}

// psi'(delta) and psi''(delta), delta = kOn - r.
void penalty(double delta, double* d1, double* d2) {
  if (delta <= 0) {
    *d1 = *d2 = 0;
  } else if (delta < kSoft) {
    *d1 = delta * delta / (2 * kSoft);
    *d2 = delta / kSoft;
  } else {
    *d1 = delta - 0.5 * kSoft;
    *d2 = 1;
  }
}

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

uint32_t next(uint32_t& mark, std::vector<uint32_t>& stamps) {
  if (++mark == 0) {  // wrapped: start again
    std::fill(stamps.begin(), stamps.end(), 0);
    mark = 1;
  }
  return mark;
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
  // Degenerate neutral triangles say nothing about folding: ratio 1, never squeezed.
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
  // One-rings over every skin triangle (the fixed neighbours of a free vertex hold it).
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = triangles[t + k], w = triangles[t + (k + 1) % 3];
      adj.emplace_back(v, w);
      adj.emplace_back(w, v);
    }
  }
  std::sort(adj.begin(), adj.end());
  adj.erase(std::unique(adj.begin(), adj.end()), adj.end());
  build_rows(nv, adj, adj_off_, adj_);
  build_rows(nv, vt, vt_off_, vt_);
  edge_w_.assign(adj_.size(), 0.0);
  step_len_.assign(nv, 1.0);
  size_t max_degree = 0;
  for (size_t v = 0; v < nv; ++v) {
    double sum = 0;
    for (uint32_t e = adj_off_[v]; e < adj_off_[v + 1]; ++e) {
      const uint32_t m = adj_[e];
      double l2 = 0;
      for (size_t k = 0; k < 3; ++k)
        l2 += (neutral_[3 * v + k] - neutral_[3 * m + k]) *
              (neutral_[3 * v + k] - neutral_[3 * m + k]);
      edge_w_[e] = l2 > 0 ? 1 / l2 : 0;
      sum += std::sqrt(l2);
    }
    const uint32_t degree = adj_off_[v + 1] - adj_off_[v];
    if (degree > 0 && sum > 0) step_len_[v] = sum / degree;
    max_degree = std::max<size_t>(max_degree, degree);
  }
  const size_t cap = std::min(nv, kMaxFree);
  stamp_.assign(nv, 0);
  slot_.assign(nv, 0);
  ring_stamp_.assign(nv, 0);
  tri_stamp_.assign(nt, 0);
  free_v_.resize(cap);
  changed_.resize(nv);
  changed_stamp_.assign(nv, 0);
  low_.resize(nt);
  phi_.resize(nt);
  phi2_.resize(nt);
  front_.resize(nv);
  next_.resize(nv);
  ptris_.resize(nt);
  tri_grad_.resize(9 * nt);
  tri_c_.resize(nt);
  rho_.resize(cap);
  kappa_.resize(cap);
  diag_.resize(cap);
  for (auto* v : {&p_, &ref_, &g_, &d_, &r_, &z_, &s_, &hs_}) v->resize(3 * cap);
  e_off_.resize(cap + 1);
  e_slot_.resize(cap * max_degree);
  e_w_.resize(cap * max_degree);
  e_pos_.resize(3 * cap * max_degree);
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

bool FoldGuard::free_able(uint32_t v, uint64_t moved) const {
  if (held_ && held_[v]) return false;
  if (movable_[v] && ((moved >> plan_[v]) & 1)) return true;
  if (!give_way_[v] || !held_) return false;
  for (uint32_t e = adj_off_[v]; e < adj_off_[v + 1]; ++e)
    if (held_[adj_[e]]) return true;
  return false;
}

// The patch: rho from the squeezed triangles (low_, phi_), spread ring by ring (a
// max-minus-kFalloff propagation, so each vertex gets the largest phi_t - kFalloff d(v, t)
// whatever the order), then the free vertices' edges, anchors and triangles.
template <class T>
void FoldGuard::build_patch(const T* x, size_t stride, uint64_t moved) {
  auto enter = [&](uint32_t v, double rho) {
    if (stamp_[v] == mark_) {
      if (rho <= rho_[slot_[v]]) return false;
      rho_[slot_[v]] = rho;
      return true;
    }
    if (free_ >= kMaxFree) return false;
    stamp_[v] = mark_;
    slot_[v] = static_cast<uint32_t>(free_);
    free_v_[free_] = v;
    rho_[free_] = rho;
    for (size_t k = 0; k < 3; ++k) p_[3 * free_ + k] = ref_[3 * free_ + k] = at(x, stride, v, k);
    ++free_;
    return true;
  };
  size_t front = 0;
  uint32_t ring = next(ring_mark_, ring_stamp_);
  for (size_t i = 0; i < low_count_; ++i) {
    if (!(phi_[i] > 0)) continue;
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = tris_[3 * low_[i] + k];
      if (!free_able(v, moved) || !enter(v, phi_[i]) || ring_stamp_[v] == ring) continue;
      ring_stamp_[v] = ring;
      front_[front++] = v;
    }
  }
  while (front > 0) {
    ring = next(ring_mark_, ring_stamp_);
    size_t count = 0;
    for (size_t i = 0; i < front; ++i) {
      const uint32_t p = front_[i];
      const double rho = rho_[slot_[p]] - kFalloff;
      if (!(rho > 0)) continue;
      for (uint32_t e = adj_off_[p]; e < adj_off_[p + 1]; ++e) {
        const uint32_t n = adj_[e];
        if (!free_able(n, moved) || !enter(n, rho) || ring_stamp_[n] == ring) continue;
        ring_stamp_[n] = ring;
        next_[count++] = n;
      }
    }
    std::swap(front_, next_);
    front = count;
  }
  // Edges (the neighbour's slot, or -1 and its fixed position) and anchors.
  size_t ne = 0;
  e_off_[0] = 0;
  for (size_t i = 0; i < free_; ++i) {
    const uint32_t v = free_v_[i];
    double stiffness = 0;
    for (uint32_t e = adj_off_[v]; e < adj_off_[v + 1]; ++e) {
      const uint32_t m = adj_[e];
      e_w_[ne] = kStiffness * edge_w_[e];
      stiffness += e_w_[ne];
      if (stamp_[m] == mark_) {
        e_slot_[ne] = static_cast<int32_t>(slot_[m]);
      } else {
        e_slot_[ne] = -1;
        for (size_t k = 0; k < 3; ++k) e_pos_[3 * ne + k] = at(x, stride, m, k);
      }
      ++ne;
    }
    e_off_[i + 1] = static_cast<uint32_t>(ne);
    kappa_[i] = kAnchor * stiffness * (1 - rho_[i]) / rho_[i];
  }
  // The triangles with a corner in the patch.
  const uint32_t tm = next(tri_mark_, tri_stamp_);
  tri_count_ = 0;
  for (size_t i = 0; i < free_; ++i) {
    const uint32_t v = free_v_[i];
    for (uint32_t e = vt_off_[v]; e < vt_off_[v + 1]; ++e) {
      const uint32_t t = vt_[e];
      if (tri_stamp_[t] == tm) continue;
      tri_stamp_[t] = tm;
      ptris_[tri_count_++] = t;
    }
  }
}

// Gauss-Newton on F (fold_guard.h): kSteps steps, each H d = -g by kCgSteps iterations of
// Jacobi-preconditioned conjugate gradients from d = 0, H the penalty's sum of
// psi'' grad r grad r^T plus the edge term's Laplacian plus the anchors.
template <class T>
void FoldGuard::solve(const T* x, size_t stride) {
  const size_t n = 3 * free_;
  auto corner = [&](size_t t, size_t k, double* tmp) {
    const uint32_t v = tris_[3 * t + k];
    for (size_t j = 0; j < 3; ++j) tmp[j] = at(x, stride, v, j);
    return pos(v, tmp);
  };
  auto apply_h = [&](const std::vector<double>& in, std::vector<double>& out) {
    std::fill_n(out.begin(), n, 0.0);
    for (size_t i = 0; i < tri_count_; ++i) {
      if (!(tri_c_[i] > 0)) continue;
      const uint32_t t = ptris_[i];
      const double* g = &tri_grad_[9 * i];
      double dot = 0;
      for (size_t k = 0; k < 3; ++k) {
        const uint32_t v = tris_[3 * t + k];
        if (stamp_[v] != mark_) continue;
        const double* d = &in[3 * slot_[v]];
        dot += g[3 * k] * d[0] + g[3 * k + 1] * d[1] + g[3 * k + 2] * d[2];
      }
      dot *= tri_c_[i];
      for (size_t k = 0; k < 3; ++k) {
        const uint32_t v = tris_[3 * t + k];
        if (stamp_[v] != mark_) continue;
        double* o = &out[3 * slot_[v]];
        for (size_t j = 0; j < 3; ++j) o[j] += dot * g[3 * k + j];
      }
    }
    for (size_t i = 0; i < free_; ++i) {
      double* o = &out[3 * i];
      const double* a = &in[3 * i];
      for (size_t k = 0; k < 3; ++k) o[k] += kappa_[i] * a[k];
      for (uint32_t e = e_off_[i]; e < e_off_[i + 1]; ++e) {
        const int32_t ms = e_slot_[e];
        for (size_t k = 0; k < 3; ++k)
          o[k] += e_w_[e] * (a[k] - (ms >= 0 ? in[3 * static_cast<size_t>(ms) + k] : 0.0));
      }
    }
  };
  for (int step = 0; step < kSteps; ++step) {
    std::fill_n(g_.begin(), n, 0.0);
    std::fill_n(diag_.begin(), free_, 0.0);
    for (size_t i = 0; i < tri_count_; ++i) {
      const uint32_t t = ptris_[i];
      double ta[3], tb[3], tc[3];
      const double* a = corner(t, 0, ta);
      const double* b = corner(t, 1, tb);
      const double* c = corner(t, 2, tc);
      double d1 = 0, d2 = 0;
      penalty(kOn - ratio_of(a, b, c, t), &d1, &d2);
      tri_c_[i] = d2;
      if (!(d2 > 0)) continue;
      double* g = &tri_grad_[9 * i];
      ratio_gradient(a, b, c, &tri_scale_[3 * t], g);
      for (size_t k = 0; k < 3; ++k) {
        const uint32_t v = tris_[3 * t + k];
        if (stamp_[v] != mark_) continue;
        const size_t s = slot_[v];
        for (size_t j = 0; j < 3; ++j) g_[3 * s + j] -= d1 * g[3 * k + j];
        diag_[s] +=
            d2 * (g[3 * k] * g[3 * k] + g[3 * k + 1] * g[3 * k + 1] + g[3 * k + 2] * g[3 * k + 2]);
      }
    }
    for (size_t i = 0; i < free_; ++i) {
      for (size_t k = 0; k < 3; ++k) g_[3 * i + k] += kappa_[i] * (p_[3 * i + k] - ref_[3 * i + k]);
      diag_[i] += kappa_[i];
      for (uint32_t e = e_off_[i]; e < e_off_[i + 1]; ++e) {
        const int32_t ms = e_slot_[e];
        for (size_t k = 0; k < 3; ++k) {
          double d = p_[3 * i + k] - ref_[3 * i + k];
          if (ms >= 0)
            d -= p_[3 * static_cast<size_t>(ms) + k] - ref_[3 * static_cast<size_t>(ms) + k];
          g_[3 * i + k] += e_w_[e] * d;
        }
        diag_[i] += e_w_[e];
      }
    }
    double rz = 0;
    for (size_t i = 0; i < n; ++i) {
      d_[i] = 0;
      r_[i] = -g_[i];
      z_[i] = r_[i] / diag_[i / 3];
      s_[i] = z_[i];
      rz += r_[i] * z_[i];
    }
    if (!(rz > 0)) break;  // nothing pulls: the DFFD (or the last step) is the minimum
    for (int it = 0; it < kCgSteps; ++it) {
      apply_h(s_, hs_);
      double shs = 0;
      for (size_t i = 0; i < n; ++i) shs += s_[i] * hs_[i];
      if (!(shs > 0)) break;
      const double alpha = rz / shs;
      double next_rz = 0;
      for (size_t i = 0; i < n; ++i) {
        d_[i] += alpha * s_[i];
        r_[i] -= alpha * hs_[i];
        z_[i] = r_[i] / diag_[i / 3];
        next_rz += r_[i] * z_[i];
      }
      if (!(next_rz > 0)) break;  // solved exactly
      const double beta = next_rz / rz;
      rz = next_rz;
      for (size_t i = 0; i < n; ++i) s_[i] = z_[i] + beta * s_[i];
    }
    double worst = 0;
    for (size_t i = 0; i < free_; ++i) {
      const double* d = &d_[3 * i];
      worst = std::max(worst,
                       std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / step_len_[free_v_[i]]);
    }
    const double scale = worst > kMaxStep ? kMaxStep / worst : 1.0;
    for (size_t i = 0; i < n; ++i) p_[i] += scale * d_[i];
  }
}

// The triangle's ratio along the frame's motion scaled by m, x0 + m (x - x0):
// r(m) = 1 + m B + m^2 C (the DFFD is linear in the FAP values). Returns the amplitude
// (in multiples of the frame's) by which a triangle compressing at the rates
// s1 = max(-B, 0), s2^2 = max(-C, 0) would be flat: the root of 1 = m s1 + m^2 s2^2, a
// lower bound of its fold (homogeneous of degree -1 in the motion, continuous).
template <class T>
double FoldGuard::fold_amplitude(const T* x, size_t stride, size_t t, double* b, double* c) const {
  double e[2][3], f[2][3];
  const uint32_t a = tris_[3 * t];
  for (size_t j = 0; j < 2; ++j) {
    const uint32_t v = tris_[3 * t + 1 + j];
    for (size_t k = 0; k < 3; ++k) {
      e[j][k] = neutral_[3 * v + k] - neutral_[3 * a + k];
      f[j][k] = (double(x[stride * v + k]) - neutral_[3 * v + k]) -
                (double(x[stride * a + k]) - neutral_[3 * a + k]);
    }
  }
  auto triple = [&](const double* u, const double* w) {
    const double* q = &tri_scale_[3 * t];
    return q[0] * (u[1] * w[2] - u[2] * w[1]) + q[1] * (u[2] * w[0] - u[0] * w[2]) +
           q[2] * (u[0] * w[1] - u[1] * w[0]);
  };
  *b = triple(e[0], f[1]) + triple(f[0], e[1]);
  *c = triple(f[0], f[1]);
  const double s1 = std::max(-*b, 0.0), s2 = std::max(-*c, 0.0);
  const double den = s1 + std::sqrt(s1 * s1 + 4 * s2);
  return den > 0 ? 2 / den : std::numeric_limits<double>::infinity();
}

// One pass: the frame's motion u = x - x0, its fold amplitude L (the least over the moved
// plans' triangles, fold_amplitude()), the patch solved at mu = kPast L times u (just past
// the fold), and x += w (p - x*) / mu: the correction scaled back to the frame's motion,
// faded in by w as L falls from kHorizon to kFullHorizon. Returns false when nothing
// moved.
template <class T>
bool FoldGuard::pass(T* x, size_t stride, uint64_t moved, bool at_frame) {
  low_count_ = 0;
  double fold = std::numeric_limits<double>::infinity();
  const size_t nt = tri_plans_.size();
  for (size_t t = 0; t < nt; ++t) {
    if (!(tri_plans_[t] & moved)) continue;
    double b = 0, c = 0;
    const double m = fold_amplitude(x, stride, t, &b, &c);
    if (!(m < kKeep)) continue;
    fold = std::min(fold, m);
    low_[low_count_] = static_cast<uint32_t>(t);
    phi_[low_count_] = b;
    phi2_[low_count_++] = c;
  }
  if (!(fold < kHorizon)) return false;
  mu_ = at_frame ? std::max(1.0, kPast * fold) : kPast * fold;
  const double w = smooth((kHorizon - fold) / (kHorizon - kFullHorizon));
  size_t squeezed = 0;
  for (size_t i = 0; i < low_count_; ++i) {
    const double r = 1 + mu_ * phi_[i] + mu_ * mu_ * phi2_[i];
    if (!(r < kOn)) continue;
    low_[squeezed] = low_[i];
    phi_[squeezed++] = phi(r);
  }
  low_count_ = squeezed;
  free_ = 0;
  if (low_count_ > 0) {
    next(mark_, stamp_);
    build_patch(x, stride, moved);
    if (free_ > 0) solve(x, stride);
    for (size_t i = 0; i < free_; ++i) {
      const uint32_t v = free_v_[i];
      for (size_t k = 0; k < 3; ++k)
        x[stride * v + k] =
            static_cast<T>(double(x[stride * v + k]) + w * (p_[3 * i + k] - ref_[3 * i + k]) / mu_);
      if (!((moved >> plan_[v]) & 1)) gave_way_ |= uint64_t{1} << plan_[v];
      if (changed_stamp_[v] != changed_mark_) {
        changed_stamp_[v] = changed_mark_;
        changed_[changed_count_++] = v;
      }
    }
  }
  mu_ = 1;
  return free_ > 0;
}

template <class T>
size_t FoldGuard::run(T* x, size_t stride, uint64_t moved, const uint8_t* held) {
  changed_count_ = 0;
  gave_way_ = 0;
  if (tris_.empty()) return 0;
  held_ = held;
  next(changed_mark_, changed_stamp_);
  for (int i = 0; i < kPasses; ++i) {
    if (!pass(x, stride, moved, i >= kHomPasses)) break;
  }
  held_ = nullptr;
  return changed_count_;
}

template size_t FoldGuard::run<float>(float*, size_t, uint64_t, const uint8_t*);
template size_t FoldGuard::run<double>(double*, size_t, uint64_t, const uint8_t*);

}  // namespace m4face::deform
