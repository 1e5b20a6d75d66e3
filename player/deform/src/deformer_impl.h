// Internals of the deformer shared by its three files (not a public header):
//  - deformer.cpp: construction (the region plans, the coefficients or their cache,
//    the rigid setup, the fold guard) and the frame: control-point displacements,
//    then the reference or the fast path, pupil dilation, normals;
//  - dffd_reference.cpp: the scalar reference in double, the specification the fast
//    path is tested against (docs/method.md §3-§4);
//  - dffd_fast.cpp: the fast path in float, one fused pass per frame, and its normals.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "coefficient_cache.h"
#include "correctives.h"
#include "eye_clearance.h"
#include "fold_guard.h"
#include "m4face/deform/deformer.h"
#include "normals.h"
#include "region_plan.h"
#include "rigid.h"
#include "simd.h"

namespace m4face::deform::detail {

using face::Region;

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
  // raised past the top of the eyeball's circle, and the rest of an opening past neutral,
  // lid_rotation_for_dy in geometry.h): a translation of the lid's points.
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

// One entry of the fast path's vertex-ordered coefficient table.
struct FastEntry {
  uint32_t col;  // control point
  float w;
};

// Splits the rows of region_coefficients (the region's vertices first, then its
// outgoing passive points) into a RegionCoefficients.
void split_rows(const SparseRows& all, size_t first_rows, RegionCoefficients& out);

class DeformerImpl final : public Deformer {
 public:
  DeformerImpl(const face::FaceModel& f, ControlPointDesign d, const DeformSettings& s)
      : design_(std::move(d)),
        settings_(s),
        nv_(f.vertex_count()),
        nc_(design_.points.size()),
        neutral_(f.positions),
        triangles_(f.triangles) {}

  Status init(const face::FaceModel& f);

  const ControlPointDesign& design() const override { return design_; }
  bool loaded_from_cache() const override { return from_cache_; }
  int64_t recomputations() const override { return recomputations_; }
  // The corrective shapes made (or read) at load, for the tests.
  const Correctives& correctives() const { return correctives_; }
  std::span<const CorrectiveChannel> corrective_channels() const override {
    return correctives_.channels();
  }
  size_t corrective_shape_count() const override { return correctives_.shape_count(); }
  CorrectiveShape corrective_shape(size_t i) const override { return correctives_.shape(i); }
  std::span<const double> corrective_weights() const override { return correctives_.weights(); }

  using Deformer::apply;
  void apply(std::span<const double> displacements, const RigidMotion& rigid,
             std::span<const double> corrective_displacements, const RigidMotion& corrective_rigid,
             std::span<float> positions_out, std::span<float> normals_out) override;

 private:
  // deformer.cpp: construction and the frame's orchestration.
  Status load_or_compute(const face::FaceModel& f);
  void build_fold_guard(const face::FaceModel& f);
  // correctives.cpp: the corrective shapes of settings_.correctives (correctives.h).
  void build_correctives(const face::FaceModel& f);
  FrameRigid frame_rigid(const RigidMotion& m) const;
  Vec3 lower_lip_on_jaw(const FrameRigid& fr, const Vec3& p, const Vec3& d) const;
  void control_displacements(std::span<const double> in, const FrameRigid& fr);
  void keep_lip_corners_apart();
  const uint8_t* hold();
  void apply_iris(const FrameRigid& fr, std::span<float> out) const;
  Vec3 jaw(const FrameRigid& fr, const Vec3& x) const {
    return rigid_.hinge + mul(fr.jaw, x - rigid_.hinge) + fr.jaw_offset;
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

  // dffd_reference.cpp: the scalar reference.
  void dffd_row(const SparseRows& rows, size_t r, const double* base, double* out) const;
  double angle_row(const SparseRows& rows, size_t r) const;
  void rotate_lid(size_t eye, double angle, double* x) const;
  void maybe_recompute(size_t i);
  void passives(size_t i);
  void apply_reference(const FrameRigid& fr, std::span<float> out);
  // The regions' DFFD and lid rotation into dffd_ (the real-time mode's recomputations
  // when `realtime`); returns the plans that moved (bit i: plan i).
  uint64_t reference_dffd(bool realtime);
  Vec3 rigid_vertex(const FrameRigid& fr, uint32_t v, Vec3 x) const;

  // dffd_fast.cpp: the fast path.
  void build_fast_layout();
  void apply_fast(const FrameRigid& fr, std::span<float> out);
  // Skin vertices the guard or the eye clearance changed before the rigid motion: the
  // head's transform, faded on the neck.
  void place_skin(std::span<const uint32_t> changed, const V4f* local, bool moves,
                  std::span<float> out);
  void plan_fast_normals(const face::FaceModel& f);
  void fast_normals(std::span<const float> positions, std::span<float> normals);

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
  Correctives correctives_;                 // correctives.h
  bool corrective_frame_ = false;           // this frame weighs a corrective shape
  bool from_cache_ = false;
  int64_t recomputations_ = 0;
};

}  // namespace m4face::deform::detail
