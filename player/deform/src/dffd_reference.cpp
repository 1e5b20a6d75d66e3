// The scalar reference of the weighted DFFD (docs/method.md §3-§4), in double, region by
// region: the specification the fast path (dffd_fast.cpp) is tested against
// (tests/deform/test_fast_path.cpp). Per frame, after the control-point displacements
// (deformer.cpp, method.md §4 step 1):
//  2. each region in plan order (drivers first): its passive points D_p = sum_k c_pk D_k,
//     then its vertices v' = v + sum_k c_vk D_k; eyelid vertices then rotate about the
//     eyeball centre by sum_k c_vk a_k;
//  3. the fold guard (fold_guard.h; design.md §7);
//  4. the rigid motion, vertex by vertex (rigid_vertex).
// In real-time mode (DeformSettings::realtime) a region's coefficients are recomputed
// about the current state when one of its points moved past the threshold.
#include <cmath>
#include <span>
#include <utility>
#include <vector>

#include "deformer_impl.h"

namespace m4face::deform::detail {

// out = base + sum over the row of w * (D - D_ref), for one row of a region's rows.
void DeformerImpl::dffd_row(const SparseRows& rows, size_t r, const double* base,
                            double* out) const {
  double x = base[0], y = base[1], z = base[2];
  for (uint32_t e = rows.offsets[r]; e < rows.offsets[r + 1]; ++e) {
    const size_t c = 3 * rows.indices[e];
    const double w = rows.weights[e];
    x += w * (disp_[c] - ref_disp_[c]);
    y += w * (disp_[c + 1] - ref_disp_[c + 1]);
    z += w * (disp_[c + 2] - ref_disp_[c + 2]);
  }
  out[0] = x;
  out[1] = y;
  out[2] = z;
}

// The eyelid's hybrid motion: the lid points' rotation angles spread over the lid by
// the same coefficients (an angle field), and each lid vertex rotates by its angle
// about the eyeball centre, so that the lid skin slides over the eyeball instead of
// cutting through it.
double DeformerImpl::angle_row(const SparseRows& rows, size_t r) const {
  double a = 0;
  for (uint32_t e = rows.offsets[r]; e < rows.offsets[r + 1]; ++e)
    a += rows.weights[e] * angle_[rows.indices[e]];
  return a;
}

void DeformerImpl::rotate_lid(size_t eye, double angle, double* x) const {
  if (angle == 0) return;
  const Vec3& c = rigid_.eye_centre[eye];
  const double cs = std::cos(angle), sn = std::sin(angle);
  const double y = x[1] - c[1], z = x[2] - c[2];
  x[1] = c[1] + cs * y - sn * z;
  x[2] = c[2] + sn * y + cs * z;
}

// Real-time mode: recomputes region i's coefficients about the current state when one
// of its points moved more than the threshold since the last computation.
void DeformerImpl::maybe_recompute(size_t i) {
  const RegionPlan& p = plans_[i];
  bool moved = false;
  for (uint32_t c : p.sites) {
    const Vec3 d{disp_[3 * c] - ref_disp_[3 * c], disp_[3 * c + 1] - ref_disp_[3 * c + 1],
                 disp_[3 * c + 2] - ref_disp_[3 * c + 2]};
    if (norm(d) > thresholds_[i]) moved = true;
  }
  if (!moved) return;
  const RegionCoefficients& old = coef_[i];
  std::vector<double> cur_v(3 * p.vertices.size()), cur_out(3 * p.outgoing.size());
  for (size_t j = 0; j < p.vertices.size(); ++j)
    dffd_row(old.vertex_rows, j, &ref_vertex_[i][3 * j], &cur_v[3 * j]);
  for (size_t j = 0; j < p.outgoing.size(); ++j)
    dffd_row(old.passive_rows, j, &ref_out_[i][3 * j], &cur_out[3 * j]);
  std::vector<double> cp_now(cp_neutral_);
  for (size_t k = 0; k < cp_now.size(); ++k) cp_now[k] += disp_[k];
  std::vector<double> queries(cur_v);
  for (size_t j = 0; j < p.outgoing.size(); ++j) {
    for (size_t k = 0; k < 3; ++k)
      queries.push_back(cp_neutral_[3 * p.outgoing[j] + k] + cur_out[3 * j + k]);
  }
  Vec3 lo = p.box_lo, hi = p.box_hi;
  enclose(queries, lo, hi);
  for (uint32_t c : p.sites) enclose({&cp_now[3 * c], 3}, lo, hi);
  enlarge_box(lo, hi);
  SparseRows all;
  if (!region_coefficients(p, design_, cp_now, queries, lo, hi, all).ok()) return;
  split_rows(all, p.vertices.size(), coef_[i]);
  ref_vertex_[i] = std::move(cur_v);
  ref_out_[i] = std::move(cur_out);
  for (uint32_t c : p.sites) {
    for (size_t k = 0; k < 3; ++k) ref_disp_[3 * c + k] = disp_[3 * c + k];
  }
  ++recomputations_;
}

// Passive points of region i from its DFFD.
void DeformerImpl::passives(size_t i) {
  const RegionPlan& p = plans_[i];
  for (size_t j = 0; j < p.outgoing.size(); ++j) {
    dffd_row(coef_[i].passive_rows, j, &ref_out_[i][3 * j], &disp_[3 * p.outgoing[j]]);
  }
}

uint64_t DeformerImpl::reference_dffd(bool realtime) {
  for (size_t i = 0; i < plans_.size(); ++i) {
    if (realtime) maybe_recompute(i);
    passives(i);
    const RegionPlan& p = plans_[i];
    const int eye = lid_eye(p.region);
    for (size_t j = 0; j < p.vertices.size(); ++j) {
      double* x = &dffd_[3 * p.vertices[j]];
      dffd_row(coef_[i].vertex_rows, j, &ref_vertex_[i][3 * j], x);
      if (eye >= 0) rotate_lid(static_cast<size_t>(eye), angle_row(coef_[i].vertex_rows, j), x);
    }
  }
  uint64_t moved = 0;
  for (size_t i = 0; i < plans_.size(); ++i) {
    for (uint32_t v : plans_[i].vertices) {
      if (dffd_[3 * v] != neutral_[3 * v] || dffd_[3 * v + 1] != neutral_[3 * v + 1] ||
          dffd_[3 * v + 2] != neutral_[3 * v + 2]) {
        moved |= bit(static_cast<int>(i));
        break;
      }
    }
  }
  return moved;
}

// The plain scalar reference: region by region in double, the eye clearance, the
// corrective shapes and the fold guard, then rigid motion vertex by vertex.
void DeformerImpl::apply_reference(const FrameRigid& fr, std::span<float> out) {
  const uint64_t moved = reference_dffd(settings_.realtime);
  if (moved != 0) clearance_.apply(dffd_.data(), 3, fr.eye_offset);
  if (settings_.fold_guard) {
    const uint8_t* held = hold();
    if (corrective_frame_) correctives_.apply(dffd_.data(), 3, held);
    guard_.apply(dffd_.data(), 3, moved, held);
  }
  for (uint32_t v = 0; v < nv_; ++v) {
    Vec3 x{dffd_[3 * v], dffd_[3 * v + 1], dffd_[3 * v + 2]};
    x = rigid_vertex(fr, v, x);
    for (size_t k = 0; k < 3; ++k) out[3 * v + k] = static_cast<float>(x[k]);
  }
}

Vec3 DeformerImpl::rigid_vertex(const FrameRigid& fr, uint32_t v, Vec3 x) const {
  switch (rigid_.motion[v]) {
    case VertexMotion::kJaw:
    case VertexMotion::kDffdJaw:
      x = jaw(fr, x);
      break;
    case VertexMotion::kEyeLeft:
      x = eye(fr, 0, x);
      break;
    case VertexMotion::kEyeRight:
      x = eye(fr, 1, x);
      break;
    case VertexMotion::kStill:
    case VertexMotion::kDffd:
      break;
  }
  return head(fr, v, x);
}

}  // namespace m4face::deform::detail
