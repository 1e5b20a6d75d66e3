// The fast path of the weighted DFFD: the regions' coefficients merged into one
// vertex-ordered table of float weights, evaluated in one fused pass per frame with the
// lid rotation and the rigid motion (AVX2 when the CPU has it), and normals recomputed
// only where what they depend on moved. It matches the scalar reference
// (dffd_reference.cpp) within the tolerances of tests/deform/test_fast_path.cpp.
#include <array>
#include <cmath>
#include <span>
#include <vector>

#include "deformer_impl.h"
#include "m4face/face/geometry.h"
#include "m4face/face/topology.h"

namespace m4face::deform::detail {
namespace {

// The neck's turn of a vertex with fade weight 0 < h < 1 (Neck, deformer_impl.h).
[[gnu::noinline]] V4f neck_turn(const Neck& n, const V4f& p, float h) {
  const Vec3 x{double(p[0]) - n.pivot[0], double(p[1]) - n.pivot[1], double(p[2]) - n.pivot[2]};
  const Vec3 r = n.pivot + rotate_about(n.axis, n.base + double(h) * n.bend, x);
  return V4f{float(r[0]), float(r[1]), float(r[2]), 0};
}

// The fast vertex pass's flat inputs and outputs for one frame (#V entries unless said).
struct VertexPass {
  size_t nv = 0;
  const V4f* neutral = nullptr;       // neutral positions, fourth lane 0
  const uint32_t* offsets = nullptr;  // #V + 1, into entries
  const FastEntry* entries = nullptr;
  const V4f* d4 = nullptr;                   // #C: (dx, dy, dz, lid angle) this frame
  const int8_t* plan = nullptr;              // the vertex's plan, or -1
  const uint8_t* plan_moved = nullptr;       // per plan
  const int8_t* lid = nullptr;               // the eye whose lid the vertex is on, or -1
  const V4f* lid_centre = nullptr;           // 2: the eyeball centres
  const uint8_t* cls = nullptr;              // transform class
  const std::array<V4f, 4>* cols = nullptr;  // 4 classes: m's columns, then t
  const float* h = nullptr;                  // neck fade weight
  const Neck* neck = nullptr;                // the head's axis and angle, for 0 < h < 1
  bool moves = false;                        // any rigid motion this frame
  float* out = nullptr;                      // #V by 3
  V4f* out4 = nullptr;
  V4f* local4 = nullptr;  // #V: with rigid motion, the positions before it (fold guard)
};

// In float, one 4-lane vector per vertex: the DFFD sum (skipped when the vertex's plan did
// not move), the lid rotation, then the vertex's class transform with the neck fade.
[[gnu::always_inline]] inline void vertex_pass_body(const VertexPass& a) {
  // Locals: the lid's sine and cosine are a library call, after which fields read through
  // `a` would have to be loaded again.
  const V4f* neutral = a.neutral;
  const uint32_t* offsets = a.offsets;
  const FastEntry* entries = a.entries;
  const V4f* d4 = a.d4;
  const int8_t* plan = a.plan;
  const uint8_t* plan_moved = a.plan_moved;
  const int8_t* lid = a.lid;
  const V4f* lid_centre = a.lid_centre;
  const uint8_t* cls = a.cls;
  const std::array<V4f, 4>* cols = a.cols;
  const float* h = a.h;
  const bool moves = a.moves;
  float* out = a.out;
  V4f* out4 = a.out4;
  V4f* local4 = a.local4;
  for (size_t v = 0, nv = a.nv; v < nv; ++v) {
    V4f p = neutral[v];
    if (plan[v] >= 0 && plan_moved[plan[v]]) {
      for (uint32_t e = offsets[v]; e < offsets[v + 1]; ++e) p += entries[e].w * d4[entries[e].col];
    }
    if (lid[v] >= 0 && p[3] != 0) {
      const V4f& c = lid_centre[static_cast<size_t>(lid[v])];
      const float cs = std::cos(p[3]), sn = std::sin(p[3]);
      const float ry = p[1] - c[1], rz = p[2] - c[2];
      p[1] = c[1] + cs * ry - sn * rz;
      p[2] = c[2] + sn * ry + cs * rz;
    }
    p[3] = 0;
    if (moves) {
      local4[v] = p;
      // Neck-fade vertices are skin, whose class transform is the head's alone.
      const float hv = h[v];
      if (hv == 1.0f) {
        const std::array<V4f, 4>& m = cols[cls[v]];
        p = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3];
      } else if (a.neck->turns() && (hv != 0.0f || a.neck->base != 0)) {  // only with the head
        p = neck_turn(*a.neck, p, hv);
      }
    }
    out4[v] = p;
    out[3 * v] = p[0];
    out[3 * v + 1] = p[1];
    out[3 * v + 2] = p[2];
  }
}
void vertex_pass_baseline(const VertexPass& a) {
  vertex_pass_body(a);
}
M4FACE_TARGET_AVX2 void vertex_pass_avx2(const VertexPass& a) {
  vertex_pass_body(a);
}
void vertex_pass(const VertexPass& a) {
  if (simd_level() == SimdLevel::kAvx2) {
    vertex_pass_avx2(a);
  } else {
    vertex_pass_baseline(a);
  }
}

}  // namespace

// The fast path: the regions' vertex rows merged into one vertex-ordered table of
// (column, float weight) entries, evaluated in one fused pass with the rigid motion.
void DeformerImpl::build_fast_layout() {
  std::vector<uint32_t> count(nv_ + 1, 0);
  for (size_t i = 0; i < plans_.size(); ++i) {
    const SparseRows& rows = coef_[i].vertex_rows;
    for (size_t j = 0; j < plans_[i].vertices.size(); ++j) {
      count[plans_[i].vertices[j] + 1] = rows.offsets[j + 1] - rows.offsets[j];
    }
  }
  fast_offsets_.assign(nv_ + 1, 0);
  for (size_t v = 0; v < nv_; ++v) fast_offsets_[v + 1] = fast_offsets_[v] + count[v + 1];
  fast_entries_.resize(fast_offsets_[nv_]);
  fast_class_.resize(nv_);
  fast_lid_.assign(nv_, -1);
  for (const RegionPlan& p : plans_) {
    for (uint32_t v : p.vertices) fast_lid_[v] = static_cast<int8_t>(lid_eye(p.region));
  }
  for (size_t v = 0; v < nv_; ++v) {
    switch (rigid_.motion[v]) {
      case VertexMotion::kJaw:
      case VertexMotion::kDffdJaw:
        fast_class_[v] = kClassJaw;
        break;
      case VertexMotion::kEyeLeft:
        fast_class_[v] = kClassEyeLeft;
        break;
      case VertexMotion::kEyeRight:
        fast_class_[v] = kClassEyeRight;
        break;
      case VertexMotion::kStill:
      case VertexMotion::kDffd:
        fast_class_[v] = kClassSkin;
        break;
    }
  }
  for (size_t i = 0; i < plans_.size(); ++i) {
    const SparseRows& rows = coef_[i].vertex_rows;
    for (size_t j = 0; j < plans_[i].vertices.size(); ++j) {
      uint32_t dst = fast_offsets_[plans_[i].vertices[j]];
      for (uint32_t e = rows.offsets[j]; e < rows.offsets[j + 1]; ++e) {
        fast_entries_[dst++] = {rows.indices[e], static_cast<float>(rows.weights[e])};
      }
    }
  }
  neutral4_.resize(nv_);
  for (size_t v = 0; v < nv_; ++v)
    neutral4_[v] = V4f{neutral_[3 * v], neutral_[3 * v + 1], neutral_[3 * v + 2], 0};
  pos4_ = neutral4_;
  d4_.assign(nc_, V4f{0, 0, 0, 0});
  for (uint32_t v = 0; v < nv_; ++v) {
    if (fast_offsets_[v + 1] == fast_offsets_[v] + 1 && fast_entries_[fast_offsets_[v]].w == 1.0f) {
      direct_vertices_.push_back(v);
    }
  }
  // Per plan, the columns its vertex rows read: when none of them moved this frame, its
  // vertices keep their neutral place (before the rigid motion) and their sums are skipped.
  fast_plan_.assign(nv_, -1);
  plan_cols_.assign(plans_.size(), {});
  plan_moved_.assign(plans_.size(), 0);
  for (size_t i = 0; i < plans_.size(); ++i) {
    std::vector<uint8_t> used(nc_, 0);
    for (uint32_t v : plans_[i].vertices) {
      fast_plan_[v] = static_cast<int8_t>(i);
      for (uint32_t e = fast_offsets_[v]; e < fast_offsets_[v + 1]; ++e)
        used[fast_entries_[e].col] = 1;
    }
    for (uint32_t c = 0; c < nc_; ++c) {
      if (used[c]) plan_cols_[i].push_back(c);
    }
  }
}

// One pass over the vertices in float, one 4-lane vector per vertex: the DFFD sum over
// each control point's (dx, dy, dz, lid angle) (d4_, packed once per frame), the lid
// rotation, then the vertex's composed rigid transform. Writes `out` and the padded copy
// the normals read. In a frame without rigid motion, the direct vertices are then done
// again in double as in the reference, so that they follow their control point exactly
// (a float sum would round twice); with rigid motion the float transform rounds anyway.
void DeformerImpl::apply_fast(const FrameRigid& fr, std::span<float> out) {
  for (size_t i = 0; i < plans_.size(); ++i) passives(i);
  for (size_t c = 0; c < nc_; ++c) {
    d4_[c] = V4f{static_cast<float>(disp_[3 * c]), static_cast<float>(disp_[3 * c + 1]),
                 static_cast<float>(disp_[3 * c + 2]), static_cast<float>(angle_[c])};
  }
  bool moves = fr.head_moves, classes_apart = false;
  for (size_t k = 1; k < 4; ++k) {
    moves = moves || fr.class_m[k] != kIdentity || fr.class_t[k] != Vec3{};
    classes_apart =
        classes_apart || fr.class_m[k] != fr.class_m[0] || fr.class_t[k] != fr.class_t[0];
  }
  frame_moved_ = (fr.head_moves ? bit(kNeckBit) : 0) | (classes_apart ? bit(kClassMixBit) : 0);
  for (size_t e = 0; e < 2; ++e) {
    if (fr.pupil[e] != 1 && fr.pupil[e] > 0) frame_moved_ |= bit(kIrisBit + static_cast<int>(e));
  }
  for (size_t i = 0; i < plans_.size(); ++i) {
    bool m = false;
    for (uint32_t c : plan_cols_[i]) {
      const V4f d = d4_[c];
      m = m || d[0] != 0 || d[1] != 0 || d[2] != 0 || d[3] != 0;
    }
    plan_moved_[i] = m;
    if (m) frame_moved_ |= bit(static_cast<int>(i));
  }
  // The transform of each class as four columns (m's three, then t).
  std::array<std::array<V4f, 4>, 4>& cols = class_cols_;
  for (size_t k = 0; k < 4; ++k) {
    const Mat3& m = fr.class_m[k];
    const Vec3& t = fr.class_t[k];
    for (size_t j = 0; j < 3; ++j) {
      cols[k][j] = V4f{static_cast<float>(m[j]), static_cast<float>(m[3 + j]),
                       static_cast<float>(m[6 + j]), 0};
    }
    cols[k][3] =
        V4f{static_cast<float>(t[0]), static_cast<float>(t[1]), static_cast<float>(t[2]), 0};
  }
  std::array<V4f, 2> lid_centre;
  for (size_t e = 0; e < 2; ++e) {
    const Vec3& c = rigid_.eye_centre[e];
    lid_centre[e] =
        V4f{static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]), 0};
  }
  VertexPass pass;
  pass.nv = nv_;
  pass.neutral = neutral4_.data();
  pass.offsets = fast_offsets_.data();
  pass.entries = fast_entries_.data();
  pass.d4 = d4_.data();
  pass.plan = fast_plan_.data();
  pass.plan_moved = plan_moved_.data();
  pass.lid = fast_lid_.data();
  pass.lid_centre = lid_centre.data();
  pass.cls = fast_class_.data();
  pass.cols = cols.data();
  pass.h = rigid_.head_weight.data();
  neck_ = fr.head_moves ? Neck{rigid_.pivot, fr.head_axis, fr.neck_base, fr.neck_bend} : Neck{};
  pass.neck = &neck_;
  pass.moves = moves;
  pass.out = out.data();
  pass.out4 = pos4_.data();
  pass.local4 = local4_.data();
  vertex_pass(pass);
  if (!moves) {
    for (uint32_t v : direct_vertices_) {
      const uint32_t c = fast_entries_[fast_offsets_[v]].col;
      double x[3];
      for (size_t k = 0; k < 3; ++k)
        x[k] = static_cast<double>(neutral_[3 * v + k]) + disp_[3 * c + k];
      if (fast_lid_[v] >= 0) rotate_lid(static_cast<size_t>(fast_lid_[v]), angle_[c], x);
      for (size_t k = 0; k < 3; ++k) out[3 * v + k] = static_cast<float>(x[k]);
      pos4_[v] = V4f{out[3 * v], out[3 * v + 1], out[3 * v + 2], 0};
    }
  }
  const uint64_t plans_moved = frame_moved_ & (bit(static_cast<int>(plans_.size())) - 1);
  if (plans_moved == 0) return;
  // The eye clearance and the guard work before the rigid motion: on pos4_ itself in a
  // frame without one.
  V4f* local = moves ? local4_.data() : pos4_.data();
  if (clearance_.apply(reinterpret_cast<float*>(local), 4, fr.eye_offset)) {
    frame_moved_ |= clearance_.plans();
    place_skin(clearance_.changed(), local, moves, out);
  }
  const uint8_t* held = settings_.fold_guard ? hold() : nullptr;
  if (corrective_frame_ && correctives_.apply(reinterpret_cast<float*>(local), 4, held)) {
    frame_moved_ |= correctives_.plans();
    place_skin(correctives_.changed(), local, moves, out);
  }
  if (settings_.fold_guard && guard_.apply(reinterpret_cast<float*>(local), 4, plans_moved, held)) {
    frame_moved_ |= guard_.gave_way();  // their normals change too
    place_skin(guard_.changed(), local, moves, out);
  }
}

void DeformerImpl::place_skin(std::span<const uint32_t> changed, const V4f* local, bool moves,
                              std::span<float> out) {
  const std::array<std::array<V4f, 4>, 4>& cols = class_cols_;
  for (uint32_t v : changed) {
    V4f p = local[v];
    if (moves) {  // guarded vertices are skin: the head's transform, faded on the neck
      const float h = rigid_.head_weight[v];
      if (h == 1.0f) {
        const std::array<V4f, 4>& m = cols[kClassSkin];
        p = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3];
      } else if (neck_.turns() && (h != 0.0f || neck_.base != 0)) {
        p = neck_turn(neck_, p, h);
      }
      pos4_[v] = p;
    }
    for (size_t k = 0; k < 3; ++k) out[3 * v + k] = p[k];
  }
}

// Normals in the fast path: a vertex's normal changes shape only through the DFFD of its
// one-ring's plans, the neck fade, pupil dilation, or its triangles' corners moving with
// different transform classes (normal_deps_). Each frame, a vertex none of whose sources
// moved keeps its neutral normal turned by its class transform; the others are
// recomputed from their triangles.
void DeformerImpl::plan_fast_normals(const face::FaceModel& f) {
  std::vector<uint64_t> source(nv_, 0);
  for (uint32_t v = 0; v < nv_; ++v) {
    if (fast_plan_[v] >= 0) source[v] |= bit(fast_plan_[v]);
    if (rigid_.head_weight[v] != 1.0f) source[v] |= bit(kNeckBit);
  }
  for (size_t e = 0; e < 2; ++e) {
    for (const IrisVertex& iv : rigid_.iris[e])
      source[iv.vertex] |= bit(kIrisBit + static_cast<int>(e));
  }
  normal_deps_.assign(nv_, 0);
  for (size_t t = 0; t + 2 < triangles_.size(); t += 3) {
    const uint32_t a = triangles_[t], b = triangles_[t + 1], c = triangles_[t + 2];
    const bool mixed = fast_class_[a] != fast_class_[b] || fast_class_[a] != fast_class_[c];
    const uint64_t deps = source[a] | source[b] | source[c] | (mixed ? bit(kClassMixBit) : 0);
    normal_deps_[a] |= deps;
    normal_deps_[b] |= deps;
    normal_deps_[c] |= deps;
  }
  std::vector<uint32_t> changing, all(nv_);
  std::vector<uint64_t> changing_deps;
  for (uint32_t v = 0; v < nv_; ++v) {
    all[v] = v;
    if (normal_deps_[v] == 0) continue;
    changing.push_back(v);
    changing_deps.push_back(normal_deps_[v]);
  }
  face::Topology scratch;
  const face::Topology& topology = face::current_topology(f, scratch);
  normal_builder_ = NormalBuilder(topology, triangles_, changing, changing_deps);
  std::vector<float> neutral_normals(3 * nv_);
  NormalBuilder(topology, triangles_, all).compute(neutral4_, neutral_normals);
  neutral_normals4_.resize(nv_);
  for (size_t v = 0; v < nv_; ++v) {
    const float* n = &neutral_normals[3 * v];
    neutral_normals4_[v] = V4f{n[0], n[1], n[2], 0};
  }
}

// After apply_fast (which leaves this frame's class transforms in class_cols_ and what
// moved in frame_moved_).
void DeformerImpl::fast_normals(std::span<const float> positions, std::span<float> normals) {
  // Pupil dilation moved the iris vertices after the vertex pass.
  for (const auto& iris : rigid_.iris) {
    for (const IrisVertex& iv : iris) {
      for (size_t k = 0; k < 3; ++k) pos4_[iv.vertex][k] = positions[3 * iv.vertex + k];
    }
  }
  const uint64_t moved = frame_moved_;
  normal_builder_.compute(pos4_, normals, moved);
  float* o = normals.data();
  const uint64_t* deps = normal_deps_.data();
  const uint8_t* cls = fast_class_.data();
  const V4f* neutral = neutral_normals4_.data();
  for (size_t v = 0; v < nv_; ++v) {
    if (deps[v] & moved) continue;
    const std::array<V4f, 4>& m = class_cols_[cls[v]];
    const V4f n = neutral[v];
    const V4f r = m[0] * n[0] + m[1] * n[1] + m[2] * n[2];
    o[3 * v] = r[0];
    o[3 * v + 1] = r[1];
    o[3 * v + 2] = r[2];
  }
}

}  // namespace m4face::deform::detail
