// The deformation engine. Per frame (docs/method.md §3-§4):
//  1. control-point displacements D (#C by 3): active points take the caller's values;
//     lower-mouth points then ride the jaw rotation, a lip drop sharing the jaw's
//     (lower_lip_on_jaw); eyelid points get the lid's rotation
//     angle a_k about the eyeball centre; dependent lip points take the Bezier blend of
//     their keys;
//  2. regions in their fixed order (drivers first): the passive points a region drives
//     take its DFFD, D_p = sum_k c_pk D_k; then its vertices v' = v + sum_k c_vk D_k, with
//     the precomputed weighted DFFD coefficients c_k = w_k u_k / sum_j w_j u_j (Sibson u
//     over the region's points and its 8 fixed box corners); eyelid vertices then rotate
//     about the eyeball centre by sum_k c_vk a_k (hybrid: the rotation spreads over the
//     lid by the same coefficients, so the lid slides over the eyeball);
//  3. the fold guard (fold_guard.h) relaxes skin this frame squeezed flat or folded; then
//     skin that went into an eyeball is carried out of it (eye_clearance.h);
//  4. rigid parts: lower teeth and tongue with the jaw, eyeballs about their centres
//     (pupil dilation on the iris), then the head about the pivot, the neck turning by
//     a fraction of the head's angle that fades from 1 at the chin to 0 at its base;
//  5. normals from the deformed triangles.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <limits>
#include <numeric>
#include <thread>
#include <utility>

#include "coefficient_cache.h"
#include "design_internal.h"
#include "eye_clearance.h"
#include "fold_guard.h"
#include "m4face/deform/deformer.h"
#include "m4face/face/geometry.h"
#include "normals.h"
#include "region_plan.h"
#include "rigid.h"
#include "simd.h"

namespace m4face::deform {
namespace {

using face::Region;

// The widest rotation of the jaw about its hinge, radians (about 23 degrees).
constexpr double kMaxJawAngle = 0.4;

enum class Hybrid : uint8_t {
  kNone,
  kJaw,
  kUpperLidLeft,
  kLowerLidLeft,
  kUpperLidRight,
  kLowerLidRight
};

// The rigid transforms of one frame.
struct FrameRigid {
  Mat3 head = kIdentity;
  bool head_moves = false;
  // The head's rotation as an axis and angle. A neck vertex of fade weight h turns by
  // neck_base + h neck_bend about the axis: the neck bends by at most
  // RigidSetup::neck_bend (over the axis's horizontal part), and the rest of a larger
  // turn (neck_base) takes all of it, base included.
  Vec3 head_axis{1, 0, 0};
  double head_angle = 0, neck_base = 0, neck_bend = 0;
  Mat3 jaw = kIdentity;
  Vec3 jaw_offset{};
  std::array<Mat3, 2> eye{kIdentity, kIdentity};
  std::array<Vec3, 2> eye_offset{};
  std::array<double, 2> pupil{1, 1};
  // Lid rotation angles about an x axis through the eyeball centre: upper L, lower L,
  // upper R, lower R.
  std::array<double, 4> lid_angle{};
  // The part of each lid's motion along y that its rotation cannot reach (a lid point
  // raised past the top of the eyeball's circle): a translation of the lid's points.
  std::array<double, 4> lid_residual{};
  // The fast path's composed transforms x' = m x + t per transform class (skin, jaw,
  // left eye, right eye), head rotation included; `head_affine` is the head alone.
  std::array<Mat3, 4> class_m{kIdentity, kIdentity, kIdentity, kIdentity};
  std::array<Vec3, 4> class_t{};
  Mat3 head_m = kIdentity;
  Vec3 head_t{};
};

// Transform classes of the fast path.
enum : uint8_t { kClassSkin, kClassJaw, kClassEyeLeft, kClassEyeRight };

// What a fast-path normal depends on, as bits of a mask: bit i for plan i's DFFD (a plan
// per region, at most kNumRegions), then the neck fade (the head turns), each eye's pupil
// dilation, and triangles spanning transform classes (the classes move apart).
constexpr int kNeckBit = 60, kIrisBit = 61, kClassMixBit = 63;
static_assert(face::kNumRegions <= kNeckBit);
constexpr uint64_t bit(int i) {
  return uint64_t{1} << i;
}

// The neck's turn in the fast path: a vertex with fade weight 0 < h < 1 turns by h times
// the head's angle about its axis through the pivot (in double, out of the hot loop: the
// neck is a small part of the head).
struct Neck {
  Vec3 pivot{}, axis{1, 0, 0};
  double base = 0, bend = 0;  // FrameRigid::neck_base, neck_bend; both 0: the neck stays
  bool turns() const { return base != 0 || bend != 0; }
};
[[gnu::noinline]] V4f neck_turn(const Neck& n, const V4f& p, float h) {
  const Vec3 x{double(p[0]) - n.pivot[0], double(p[1]) - n.pivot[1], double(p[2]) - n.pivot[2]};
  const Vec3 r = n.pivot + rotate_about(n.axis, n.base + double(h) * n.bend, x);
  return V4f{float(r[0]), float(r[1]), float(r[2]), 0};
}

// One entry of the fast path's vertex-ordered coefficient table.
struct FastEntry {
  uint32_t col;  // control point
  float w;
};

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

void split_rows(const SparseRows& all, size_t first_rows, RegionCoefficients& out) {
  out.vertex_rows.clear();
  out.passive_rows.clear();
  for (size_t q = 0; q < all.rows(); ++q) {
    SparseRows& dst = q < first_rows ? out.vertex_rows : out.passive_rows;
    for (uint32_t e = all.offsets[q]; e < all.offsets[q + 1]; ++e) {
      dst.indices.push_back(all.indices[e]);
      dst.weights.push_back(all.weights[e]);
    }
    dst.offsets.push_back(static_cast<uint32_t>(dst.indices.size()));
  }
}

Status check_face(const face::FaceModel& f) {
  const size_t nv = f.vertex_count();
  if (f.positions.size() % 3 != 0 || f.vertex_region.size() != nv || f.triangles.size() % 3 != 0) {
    return make_error(ErrorKind::kInvalid, "the face's arrays have inconsistent sizes");
  }
  for (uint32_t i : f.triangles) {
    if (i >= nv)
      return make_error(ErrorKind::kInvalid, "a triangle refers to vertex " + std::to_string(i));
  }
  for (float x : f.positions) {
    if (!std::isfinite(x))
      return make_error(ErrorKind::kInvalid, "the face has a non-finite position");
  }
  for (Region r : f.vertex_region) {
    if (static_cast<int>(r) >= face::kNumRegions)
      return make_error(ErrorKind::kInvalid, "bad vertex region");
  }
  return {};
}

class DeformerImpl final : public Deformer {
 public:
  DeformerImpl(const face::FaceModel& f, ControlPointDesign d, const DeformSettings& s)
      : design_(std::move(d)),
        settings_(s),
        nv_(f.vertex_count()),
        nc_(design_.points.size()),
        neutral_(f.positions),
        triangles_(f.triangles) {}

  Status init(const face::FaceModel& f) {
    auto plans = plan_regions(f, design_, settings_.global_dffd);
    if (!plans.ok()) return plans.error();
    plans_ = std::move(plans.value());
    cp_neutral_.resize(3 * nc_);
    for (size_t c = 0; c < nc_; ++c) {
      for (size_t k = 0; k < 3; ++k) cp_neutral_[3 * c + k] = design_.points[c].position[k];
    }
    if (Status s = load_or_compute(f); !s) return s;

    std::array<bool, face::kNumRegions> has_plan{};
    for (const RegionPlan& p : plans_) {
      if (p.region == Region::kCount) {
        has_plan.fill(true);
      } else {
        has_plan[static_cast<size_t>(p.region)] = true;
      }
    }
    rigid_ = make_rigid_setup(f, has_plan);

    hybrid_.assign(nc_, Hybrid::kNone);
    jaw_shift_share_.assign(nc_, {1.0, 1.0});
    for (size_t c = 0; c < nc_; ++c) {
      const ControlPoint& cp = design_.points[c];
      if (cp.role == CpRole::kActive) active_.push_back(static_cast<uint32_t>(c));
      if (cp.role == CpRole::kDependent) dependent_.push_back(static_cast<uint32_t>(c));
      if (cp.role != CpRole::kActive) continue;
      if (cp.region == Region::kLowerMouth) {
        hybrid_[c] = Hybrid::kJaw;
        jaw_shift_share_[c] = jaw_shift_shares(f, cp.feature_point, cp.position);
      }
      for (size_t e = 0; e < 2; ++e) {
        if (cp.region != (e == 0 ? Region::kEyelidLeft : Region::kEyelidRight)) continue;
        const bool upper = cp.position[1] >= rigid_.lid_split_y[e];
        hybrid_[c] = e == 0 ? (upper ? Hybrid::kUpperLidLeft : Hybrid::kLowerLidLeft)
                            : (upper ? Hybrid::kUpperLidRight : Hybrid::kLowerLidRight);
      }
    }

    for (const auto& [outer, inner] : {std::pair{"8.3", "2.4"}, std::pair{"8.4", "2.5"}}) {
      const int o = design_.find(outer), i = design_.find(inner);
      if (o < 0 || i < 0) continue;
      const ControlPoint& po = design_.points[static_cast<size_t>(o)];
      const ControlPoint& pi = design_.points[static_cast<size_t>(i)];
      if (po.role != CpRole::kActive || pi.role != CpRole::kActive) continue;
      // Outward: from the inner corner towards the outer one (+x on the face's left).
      const double side = po.position[0] >= pi.position[0] ? 1.0 : -1.0;
      const double gap = side * (po.position[0] - pi.position[0]);
      if (gap > 0)
        lip_corners_.push_back({static_cast<uint32_t>(o), static_cast<uint32_t>(i), side, gap});
    }
    disp_.assign(3 * nc_, 0.0);
    angle_.assign(nc_, 0.0);
    ref_disp_.assign(3 * nc_, 0.0);
    dffd_.resize(3 * nv_);
    for (size_t i = 0; i < 3 * nv_; ++i) dffd_[i] = neutral_[i];
    ref_vertex_.resize(plans_.size());
    ref_out_.resize(plans_.size());
    thresholds_.resize(plans_.size());
    for (size_t i = 0; i < plans_.size(); ++i) {
      for (uint32_t v : plans_[i].vertices) {
        for (size_t k = 0; k < 3; ++k) ref_vertex_[i].push_back(neutral_[3 * v + k]);
      }
      ref_out_[i].assign(3 * plans_[i].outgoing.size(), 0.0);
      thresholds_[i] =
          settings_.realtime_threshold > 0 ? settings_.realtime_threshold : 0.05 * plans_[i].size;
    }
    build_fast_layout();
    plan_fast_normals(f);
    build_fold_guard(f);
    if (settings_.eye_clearance) clearance_ = EyeClearance(f, rigid_, fast_plan_);
    return {};
  }

  const ControlPointDesign& design() const override { return design_; }
  bool loaded_from_cache() const override { return from_cache_; }
  int64_t recomputations() const override { return recomputations_; }

  void apply(std::span<const double> displacements, const RigidMotion& rigid,
             std::span<float> positions_out, std::span<float> normals_out) override {
    if (displacements.size() != 3 * nc_ || positions_out.size() != 3 * nv_ ||
        (!normals_out.empty() && normals_out.size() != 3 * nv_)) {
      return;
    }
    const FrameRigid fr = frame_rigid(rigid);
    control_displacements(displacements, fr);
    if (settings_.realtime || settings_.scalar_reference) {
      apply_reference(fr, positions_out);
    } else {
      apply_fast(fr, positions_out);
    }
    apply_iris(fr, positions_out);
    if (!normals_out.empty()) {
      if (settings_.realtime || settings_.scalar_reference) {
        face::smooth_normals(positions_out, triangles_, normals_out);
      } else {
        fast_normals(positions_out, normals_out);
      }
    }
  }

 private:
  Status load_or_compute(const face::FaceModel& f) {
    const uint64_t key = coefficient_key(f, design_, settings_.global_dffd);
    std::string path;
    if (!settings_.cache_dir.empty()) {
      path = cache_path(settings_.cache_dir, key);
      auto loaded = load_coefficients(path, key, plans_, design_);
      if (loaded.ok()) {
        coef_ = std::move(loaded.value());
        from_cache_ = true;
        return {};
      }
    }
    coef_.resize(plans_.size());
    std::vector<Status> made(plans_.size());
    auto region = [&](size_t i) -> Status {
      const RegionPlan& p = plans_[i];
      std::vector<double> queries;
      queries.reserve(3 * (p.vertices.size() + p.outgoing.size()));
      for (uint32_t v : p.vertices)
        queries.insert(queries.end(), &f.positions[3 * v], &f.positions[3 * v] + 3);
      for (uint32_t c : p.outgoing)
        queries.insert(queries.end(), &cp_neutral_[3 * c], &cp_neutral_[3 * c] + 3);
      SparseRows all;
      if (Status s = region_coefficients(p, design_, cp_neutral_, queries, p.box_lo, p.box_hi, all);
          !s) {
        Error e = s.error();
        e.message =
            "region " +
            std::string(p.region == Region::kCount ? "global" : face::region_name(p.region)) +
            ": " + e.message;
        return e;
      }
      split_rows(all, p.vertices.size(), coef_[i]);
      return {};
    };
    // The regions are independent (each its own triangulation): they are computed on the
    // machine's cores, largest first, each by one thread exactly as alone; the first
    // region that fails (in plan order) is the error.
    std::vector<size_t> order(plans_.size());
    std::iota(order.begin(), order.end(), size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return plans_[a].vertices.size() > plans_[b].vertices.size();
    });
    std::atomic<size_t> next{0};
    auto work = [&] {
      for (size_t j = next++; j < order.size(); j = next++) {
        try {
          made[order[j]] = region(order[j]);
        } catch (const std::exception& e) {
          made[order[j]] = make_error(ErrorKind::kInvalid, std::string("region: ") + e.what());
        }
      }
    };
    {
      const size_t threads =
          std::min<size_t>(std::max(1u, std::thread::hardware_concurrency()), plans_.size());
      std::vector<std::jthread> pool;
      for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
      work();
    }
    for (Status& st : made)
      if (!st) return st.error();
    // The cache only saves time: failing to write it does not fail the deformer.
    if (!path.empty()) (void)save_coefficients(path, key, plans_, coef_);
    return {};
  }

  FrameRigid frame_rigid(const RigidMotion& m) const {
    FrameRigid fr;
    fr.head = mul(rotation_y(m.head_yaw), mul(rotation_x(m.head_pitch), rotation_z(m.head_roll)));
    fr.head_moves = m.head_yaw != 0 || m.head_pitch != 0 || m.head_roll != 0;
    head_axis_angle(m.head_yaw, m.head_pitch, m.head_roll, &fr.head_axis, &fr.head_angle);
    // The limit is on bending, the horizontal part of the axis; twisting (the vertical
    // part) only shears the skin, by atan(twist / neck_bend), kept within 60 degrees.
    const double tilt = std::hypot(fr.head_axis[0], fr.head_axis[2]),
                 twist = std::abs(fr.head_axis[1]);
    double most = std::numeric_limits<double>::infinity();
    if (tilt > 0) most = rigid_.neck_bend / tilt;
    if (twist > 0) most = std::min(most, std::sqrt(3.0) * rigid_.neck_bend / twist);
    fr.neck_bend =
        std::abs(fr.head_angle) <= most ? fr.head_angle : std::copysign(most, fr.head_angle);
    fr.neck_base = fr.head_angle - fr.neck_bend;
    // The jaw turns about the hinge up to kMaxJawAngle; the rest of the chin's descent
    // (and whatever the rotation cannot reach) is a downward slide of the jaw, as the
    // condyles glide forward and down in a wide opening.
    const double jaw_angle = std::clamp(x_rotation_for_dy(rigid_.hinge, rigid_.chin, -m.jaw_open),
                                        -kMaxJawAngle, kMaxJawAngle);
    fr.jaw = rotation_x(jaw_angle);
    const double jaw_slide = -m.jaw_open - x_rotation_dy(rigid_.hinge, rigid_.chin, jaw_angle);
    fr.jaw_offset = {m.jaw_shift, jaw_slide, m.jaw_thrust};
    for (size_t e = 0; e < 2; ++e) {
      fr.eye[e] = mul(rotation_y(m.eye_yaw[e]), rotation_x(m.eye_pitch[e]));
      fr.eye_offset[e] = {0, 0, m.eye_thrust[e]};
      fr.pupil[e] = m.pupil_scale[e];
      const Vec3& c = rigid_.eye_centre[e];
      fr.lid_angle[2 * e] = x_rotation_for_dy(c, rigid_.upper_lid[e], -m.upper_lid_close[e]);
      fr.lid_angle[2 * e + 1] = x_rotation_for_dy(c, rigid_.lower_lid[e], m.lower_lid_close[e]);
      fr.lid_residual[2 * e] =
          -m.upper_lid_close[e] - x_rotation_dy(c, rigid_.upper_lid[e], fr.lid_angle[2 * e]);
      fr.lid_residual[2 * e + 1] =
          m.lower_lid_close[e] - x_rotation_dy(c, rigid_.lower_lid[e], fr.lid_angle[2 * e + 1]);
    }
    // x' = R (x - c) + c + o  is  R x + (c + o - R c); the head then composes on the left.
    auto affine = [](const Mat3& r, const Vec3& centre, const Vec3& offset) {
      return std::make_pair(r, centre + offset - mul(r, centre));
    };
    const auto head_a =
        fr.head_moves ? affine(fr.head, rigid_.pivot, {}) : std::make_pair(kIdentity, Vec3{});
    fr.head_m = head_a.first;
    fr.head_t = head_a.second;
    const std::array<std::pair<Mat3, Vec3>, 4> local = {
        std::make_pair(kIdentity, Vec3{}), affine(fr.jaw, rigid_.hinge, fr.jaw_offset),
        affine(fr.eye[0], rigid_.eye_centre[0], fr.eye_offset[0]),
        affine(fr.eye[1], rigid_.eye_centre[1], fr.eye_offset[1])};
    for (size_t k = 0; k < 4; ++k) {
      fr.class_m[k] = mul(fr.head_m, local[k].first);
      fr.class_t[k] = mul(fr.head_m, local[k].second) + fr.head_t;
    }
    return fr;
  }

  Vec3 jaw(const FrameRigid& fr, const Vec3& x) const {
    return rigid_.hinge + mul(fr.jaw, x - rigid_.hinge) + fr.jaw_offset;
  }
  // Jaw and lower lip (docs/method.md §4 "Jaw and lower lip"). The standard defines
  // open_jaw as "vertical jaw displacement (does not affect mouth opening)" and each lip
  // FAP as the displacement of its feature point, so a lower-lip FAP that lowers the lip
  // gives the lip's drop from the neutral face, the jaw's share included: real producers
  // send both, the lip drop 1.1-1.3 times open_jaw (Xface) or 2.0 times (VREng jag.fap),
  // and adding the two opened their mouths about twice as far and folded the lip. But a
  // stream that sends open_jaw alone must still open the mouth, so the lower lip rests on
  // the jaw. The rule, for an active lower-mouth point p with driver displacement d:
  //  - its depth and sideways parts ride the jaw: carried = jaw(p + (dx, 0, dz));
  //  - the jaw lowers it there by `carry`; the lip FAPs' drop (-dy, when dy < 0) shares
  //    min(drop, carry) with it, so the point ends max(drop, carry) below its neutral
  //    height: exactly the FAP's drop when the lip drops further than the jaw (the real
  //    streams), the jaw's when no lip FAP lowers it, and on the jaw for a drop smaller
  //    than the jaw's (the lip cannot stay behind the teeth it rests on);
  //  - a raise (dy > 0) lifts it from where the jaw put it (a lip closing against an open
  //    jaw: the project's visemes, ARKit MouthClose, depress_chin).
  // Continuous in every input (piecewise linear), and the same as before for a closed jaw.
  Vec3 lower_lip_on_jaw(const FrameRigid& fr, const Vec3& p, const Vec3& d) const {
    const Vec3 base = p + Vec3{d[0], 0, d[2]};
    const Vec3 carried = jaw(fr, base);
    const double carry = base[1] - carried[1];
    const double shared = std::min(std::max(-d[1], 0.0), std::max(carry, 0.0));
    return carried + Vec3{0, d[1] + shared, 0};
  }
  Vec3 eye(const FrameRigid& fr, size_t e, const Vec3& x) const {
    return rigid_.eye_centre[e] + mul(fr.eye[e], x - rigid_.eye_centre[e]) + fr.eye_offset[e];
  }
  Vec3 head(const FrameRigid& fr, uint32_t v, const Vec3& x) const {
    const double h = rigid_.head_weight[v];
    if (!fr.head_moves) return x;
    if (h == 1) return rigid_.pivot + mul(fr.head, x - rigid_.pivot);
    // The neck turns along arcs about the same axis (a blend of positions would cut across
    // them and, at a half turn, squash the neck flat), by its share of the angle.
    const double angle = fr.neck_base + h * fr.neck_bend;
    if (angle == 0) return x;
    return rigid_.pivot + rotate_about(fr.head_axis, angle, x - rigid_.pivot);
  }

  static int lid_eye(Region r) {
    return r == Region::kEyelidLeft ? 0 : r == Region::kEyelidRight ? 1 : -1;
  }

  void control_displacements(std::span<const double> in, const FrameRigid& fr) {
    std::fill(disp_.begin(), disp_.end(), 0.0);
    std::fill(angle_.begin(), angle_.end(), 0.0);
    for (uint32_t c : active_) {
      const Vec3 p{cp_neutral_[3 * c], cp_neutral_[3 * c + 1], cp_neutral_[3 * c + 2]};
      const Vec3 d{in[3 * c], in[3 * c + 1], in[3 * c + 2]};
      const Vec3 moved = p + d;
      Vec3 out = moved;
      switch (hybrid_[c]) {
        case Hybrid::kNone:
          break;
        case Hybrid::kJaw:
          out = lower_lip_on_jaw(fr, p, d);
          // The jaw's sideways shift, in the key's share (rigid.cpp, jaw_shift_shares).
          out[0] -= (1 - jaw_shift_share_[c][fr.jaw_offset[0] > 0 ? 0 : 1]) * fr.jaw_offset[0];
          break;
        default: {
          // Lid points keep their translation here; their rotation is the angle field below.
          // The unreachable rest of the lid's motion is a translation along y after the
          // rotation by a, so before it: R(-a) (0, r, 0).
          const size_t lid =
              static_cast<size_t>(hybrid_[c]) - static_cast<size_t>(Hybrid::kUpperLidLeft);
          const double a = fr.lid_angle[lid], r = fr.lid_residual[lid];
          angle_[c] = a;
          out = out + Vec3{0, std::cos(a) * r, -std::sin(a) * r};
          break;
        }
      }
      for (size_t k = 0; k < 3; ++k) disp_[3 * c + k] = out[k] - p[k];
    }
    keep_lip_corners_apart();
    for (uint32_t c : dependent_) {
      const ControlPoint& cp = design_.points[c];
      for (size_t j = 0; j < 4; ++j) {
        if (cp.bezier_keys[j] < 0) continue;
        const size_t key = static_cast<size_t>(cp.bezier_keys[j]);
        for (size_t k = 0; k < 3; ++k)
          disp_[3 * c + k] += cp.bezier_weights[j] * disp_[3 * key + k];
      }
    }
  }

  // Rule (issue 15, lip corners): an outer lip corner (8.3 / 8.4) never passes its inner
  // corner (2.4 / 2.5) sideways. On most faces the outer corner sits only a millimetre or
  // two outside the inner one (the default head: 1.5 mm), while stretch_*_cornerlip_o
  // pulls it inward by up to 26 mm (600 MW units) and stretch_*_cornerlip moves the inner
  // one as far: once one passes the other, the skin between them folds (25 triangles at a
  // quarter of FAP 53's range on the default head, whatever the DFFD weights). So when
  // their sideways gap closes below half its neutral width, the corner that is not being
  // driven into the other gives way, by a smooth ramp (C1, no switch: the conformance
  // ramp stays continuous), in proportion to how much each one's own motion closes the
  // gap. The driven feature point keeps its FAP's displacement exactly; the other one
  // moves only as far as the gap needs.
  void keep_lip_corners_apart() {
    for (const LipCornerPair& pair : lip_corners_) {
      double* o = &disp_[3 * pair.outer];
      double* i = &disp_[3 * pair.inner];
      const double s = pair.side;  // +1: the face's left (+x), -1: its right
      const double gap = pair.gap + s * (o[0] - i[0]);
      const double deficit = 0.5 * pair.gap - gap;
      const double h = 0.25 * pair.gap;  // the ramp's half width
      if (deficit <= -h) continue;
      const double push = deficit >= h ? deficit : (deficit + h) * (deficit + h) / (4 * h);
      const double outer_in = std::max(0.0, -s * o[0]), inner_out = std::max(0.0, s * i[0]);
      const double cause = outer_in + inner_out;
      if (!(cause > 0)) continue;
      i[0] -= s * push * outer_in / cause;   // the inner corner moves inward
      o[0] += s * push * inner_out / cause;  // the outer corner moves outward
    }
  }

  // out = base + sum over the row of w * (D - D_ref), for one row of a region's rows.
  void dffd_row(const SparseRows& rows, size_t r, const double* base, double* out) const {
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
  double angle_row(const SparseRows& rows, size_t r) const {
    double a = 0;
    for (uint32_t e = rows.offsets[r]; e < rows.offsets[r + 1]; ++e)
      a += rows.weights[e] * angle_[rows.indices[e]];
    return a;
  }
  void rotate_lid(size_t eye, double angle, double* x) const {
    if (angle == 0) return;
    const Vec3& c = rigid_.eye_centre[eye];
    const double cs = std::cos(angle), sn = std::sin(angle);
    const double y = x[1] - c[1], z = x[2] - c[2];
    x[1] = c[1] + cs * y - sn * z;
    x[2] = c[2] + sn * y + cs * z;
  }

  // Real-time mode: recomputes region i's coefficients about the current state when one
  // of its points moved more than the threshold since the last computation.
  void maybe_recompute(size_t i) {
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
  void passives(size_t i) {
    const RegionPlan& p = plans_[i];
    for (size_t j = 0; j < p.outgoing.size(); ++j) {
      dffd_row(coef_[i].passive_rows, j, &ref_out_[i][3 * j], &disp_[3 * p.outgoing[j]]);
    }
  }

  // The plain scalar reference: region by region in double, then rigid motion vertex by
  // vertex.
  void apply_reference(const FrameRigid& fr, std::span<float> out) {
    for (size_t i = 0; i < plans_.size(); ++i) {
      if (settings_.realtime) maybe_recompute(i);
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
    if (moved != 0) clearance_.apply(dffd_.data(), 3, fr.eye_offset);
    if (settings_.fold_guard) guard_.apply(dffd_.data(), 3, moved, hold());
    for (uint32_t v = 0; v < nv_; ++v) {
      Vec3 x{dffd_[3 * v], dffd_[3 * v + 1], dffd_[3 * v + 2]};
      x = rigid_vertex(fr, v, x);
      for (size_t k = 0; k < 3; ++k) out[3 * v + k] = static_cast<float>(x[k]);
    }
  }

  Vec3 rigid_vertex(const FrameRigid& fr, uint32_t v, Vec3 x) const {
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

  // The fast path: the regions' vertex rows merged into one vertex-ordered table of
  // (column, float weight) entries, evaluated in one fused pass with the rigid motion.
  void build_fast_layout() {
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
      if (fast_offsets_[v + 1] == fast_offsets_[v] + 1 &&
          fast_entries_[fast_offsets_[v]].w == 1.0f) {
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
  void apply_fast(const FrameRigid& fr, std::span<float> out) {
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
    if (settings_.fold_guard &&
        guard_.apply(reinterpret_cast<float*>(local), 4, plans_moved, hold())) {
      frame_moved_ |= guard_.gave_way();  // their normals change too
      place_skin(guard_.changed(), local, moves, out);
    }
  }

  // Skin vertices the guard or the clearance changed before the rigid motion: the head's
  // transform, faded on the neck.
  void place_skin(std::span<const uint32_t> changed, const V4f* local, bool moves,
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

  // The vertices of the active control points that move this frame (their FAPs' feature
  // points), for the fold guard.
  const uint8_t* hold() {
    for (uint32_t c : active_) {
      const int32_t v = design_.points[c].vertex;
      if (v < 0) continue;
      held_[static_cast<size_t>(v)] =
          disp_[3 * c] != 0 || disp_[3 * c + 1] != 0 || disp_[3 * c + 2] != 0 || angle_[c] != 0;
    }
    return held_.data();
  }

  // The fold guard over the skin: movable are the DFFD skin vertices that no border
  // control point sits on; each frame, hold() holds the active points that move.
  void build_fold_guard(const face::FaceModel& f) {
    std::vector<uint8_t> skin(nv_, 0), movable(nv_, 0), give_way(nv_, 0);
    for (size_t v = 0; v < nv_; ++v) {
      skin[v] = v < f.vertex_part.size() && f.parts[f.vertex_part[v]].kind == face::PartKind::kSkin;
      movable[v] = give_way[v] =
          skin[v] && rigid_.motion[v] == VertexMotion::kDffd && fast_plan_[v] >= 0;
    }
    for (const ControlPoint& cp : design_.points) {
      if (cp.vertex >= 0 && cp.role == CpRole::kBorder) movable[static_cast<size_t>(cp.vertex)] = 0;
    }
    held_.assign(nv_, 0);
    std::vector<uint32_t> skin_triangles;
    for (size_t t = 0; t + 2 < triangles_.size(); t += 3) {
      if (skin[triangles_[t]] && skin[triangles_[t + 1]] && skin[triangles_[t + 2]]) {
        skin_triangles.insert(skin_triangles.end(), &triangles_[t], &triangles_[t] + 3);
      }
    }
    guard_ = FoldGuard(neutral_, skin_triangles, movable, fast_plan_, give_way);
    local4_ = neutral4_;
  }

  // Normals in the fast path: a vertex's normal changes shape only through the DFFD of its
  // one-ring's plans, the neck fade, pupil dilation, or its triangles' corners moving with
  // different transform classes (normal_deps_). Each frame, a vertex none of whose sources
  // moved keeps its neutral normal turned by its class transform; the others are
  // recomputed from their triangles.
  void plan_fast_normals(const face::FaceModel& f) {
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
  void fast_normals(std::span<const float> positions, std::span<float> normals) {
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

  // Pupil dilation: iris vertices move along the eyeball, away from (or towards) the gaze
  // axis, by the scale at the pupil fading to none at the iris border.
  void apply_iris(const FrameRigid& fr, std::span<float> out) const {
    for (size_t e = 0; e < 2; ++e) {
      const double s = fr.pupil[e];
      if (s == 1 || !(s > 0)) continue;
      const Vec3& a = rigid_.eye_axis[e];
      const double limit = rigid_.iris_angle[e];
      for (const IrisVertex& iv : rigid_.iris[e]) {
        const double b = iv.angle;
        const double b2 = b * (s + (1 - s) * b / limit);
        const Vec3 x = rigid_.eye_centre[e] + static_cast<double>(iv.radius) *
                                                  (std::cos(b2) * a + std::sin(b2) * iv.tangent);
        const Vec3 r = head(fr, iv.vertex, eye(fr, e, x));
        for (size_t k = 0; k < 3; ++k) out[3 * iv.vertex + k] = static_cast<float>(r[k]);
      }
    }
  }

  ControlPointDesign design_;
  DeformSettings settings_;
  size_t nv_, nc_;
  std::vector<float> neutral_;
  std::vector<uint32_t> triangles_;
  std::vector<RegionPlan> plans_;
  std::vector<RegionCoefficients> coef_;
  std::vector<double> cp_neutral_;
  std::vector<Hybrid> hybrid_;
  std::vector<std::array<double, 2>> jaw_shift_share_;  // #C: rigid.h, jaw_shift_shares
  std::vector<uint32_t> active_, dependent_;
  RigidSetup rigid_;
  std::vector<double> disp_, ref_disp_, dffd_, thresholds_;
  std::vector<double> angle_;  // #C: lid rotation angle of each control point this frame
  std::vector<std::vector<double>> ref_vertex_, ref_out_;
  std::vector<uint32_t> fast_offsets_;
  std::vector<FastEntry> fast_entries_;
  std::vector<uint8_t> fast_class_;
  std::vector<int8_t> fast_lid_;  // #V: the eye whose lid the vertex is on, or -1
  NormalBuilder normal_builder_;
  std::vector<int8_t> fast_plan_;                 // #V: the plan whose DFFD moves the vertex, or -1
  std::vector<std::vector<uint32_t>> plan_cols_;  // per plan: the columns its vertex rows read
  std::vector<uint8_t> plan_moved_;               // per plan: a column moved this frame
  uint64_t frame_moved_ = 0;                      // this frame's moved sources (see kNeckBit)
  std::vector<uint64_t> normal_deps_;             // #V: what the vertex's normal depends on
  std::vector<V4f> neutral_normals4_;             // #V
  std::array<std::array<V4f, 4>, 4>
      class_cols_{};                       // this frame's transform per class: m's columns, t
  std::vector<V4f> neutral4_, pos4_;       // #V: neutral and this frame's positions, padded
  std::vector<V4f> d4_;                    // #C: (dx, dy, dz, lid angle) this frame
  std::vector<uint32_t> direct_vertices_;  // vertices whose row is one entry of weight 1
  FoldGuard guard_;
  struct LipCornerPair {
    uint32_t outer, inner;  // control points 8.3 / 2.4 or 8.4 / 2.5
    double side;            // +1 when outward is +x
    double gap;             // neutral sideways gap, model units (> 0)
  };
  std::vector<LipCornerPair> lip_corners_;  // keep_lip_corners_apart()
  Neck neck_;                               // this frame's
  std::vector<uint8_t> held_;               // #V: see hold()
  std::vector<V4f> local4_;                 // #V: this frame's positions before the rigid motion
  EyeClearance clearance_;                  // eye_clearance.h
  bool from_cache_ = false;
  int64_t recomputations_ = 0;
};

}  // namespace

std::string cache_dir_next_to(const face::FaceModel& face) {
  if (face.source.empty() || face.source == "-") return {};
  const std::filesystem::path parent = std::filesystem::path(face.source).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

Result<std::unique_ptr<Deformer>> Deformer::create(const face::FaceModel& face,
                                                   const ControlPointDesign& design,
                                                   const DeformSettings& settings) {
  if (Status s = check_face(face); !s) return s.error();
  if (!(settings.realtime_threshold >= 0) || !std::isfinite(settings.realtime_threshold)) {
    return make_error(ErrorKind::kUsage, "realtime_threshold must be a finite number >= 0");
  }
  auto impl = std::make_unique<DeformerImpl>(face, design, settings);
  if (Status s = impl->init(face); !s) return s.error();
  return std::unique_ptr<Deformer>(std::move(impl));
}

}  // namespace m4face::deform
