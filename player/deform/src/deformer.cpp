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
// The reference path is in dffd_reference.cpp, the fast path in dffd_fast.cpp (the
// class: deformer_impl.h).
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
#include "deformer_impl.h"
#include "design_internal.h"
#include "m4face/deform/deformer.h"
#include "m4face/face/geometry.h"

namespace m4face::deform {
namespace detail {
namespace {

// The widest rotation of the jaw about its hinge, radians (about 23 degrees).
constexpr double kMaxJawAngle = 0.4;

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
}  // namespace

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

Status DeformerImpl::init(const face::FaceModel& f) {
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
  build_correctives(f);
  return {};
}

Status DeformerImpl::load_or_compute(const face::FaceModel& f) {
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
      e.message = "region " +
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

// The fold guard over the skin: movable are the DFFD skin vertices that no border
// control point sits on; each frame, hold() holds the active points that move.
void DeformerImpl::build_fold_guard(const face::FaceModel& f) {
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

void DeformerImpl::apply(std::span<const double> displacements, const RigidMotion& rigid,
                         std::span<const double> corrective_displacements,
                         const RigidMotion& corrective_rigid, std::span<float> positions_out,
                         std::span<float> normals_out) {
  if (displacements.size() != 3 * nc_ || positions_out.size() != 3 * nv_ ||
      corrective_displacements.size() != displacements.size() ||
      (!normals_out.empty() && normals_out.size() != 3 * nv_)) {
    return;
  }
  const FrameRigid fr = frame_rigid(rigid);
  control_displacements(displacements, fr);
  corrective_frame_ =
      settings_.fold_guard && correctives_.weigh(corrective_displacements, corrective_rigid);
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

FrameRigid DeformerImpl::frame_rigid(const RigidMotion& m) const {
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
    // Opening past neutral: lid_rotation_for_dy's rule (geometry.h).
    fr.lid_angle[2 * e] = lid_rotation_for_dy(c, rigid_.upper_lid[e], -m.upper_lid_close[e], +1.0);
    fr.lid_angle[2 * e + 1] =
        lid_rotation_for_dy(c, rigid_.lower_lid[e], m.lower_lid_close[e], -1.0);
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
Vec3 DeformerImpl::lower_lip_on_jaw(const FrameRigid& fr, const Vec3& p, const Vec3& d) const {
  const Vec3 base = p + Vec3{d[0], 0, d[2]};
  const Vec3 carried = jaw(fr, base);
  const double carry = base[1] - carried[1];
  const double shared = std::min(std::max(-d[1], 0.0), std::max(carry, 0.0));
  return carried + Vec3{0, d[1] + shared, 0};
}

void DeformerImpl::control_displacements(std::span<const double> in, const FrameRigid& fr) {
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
      for (size_t k = 0; k < 3; ++k) disp_[3 * c + k] += cp.bezier_weights[j] * disp_[3 * key + k];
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
void DeformerImpl::keep_lip_corners_apart() {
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

// The vertices of the active control points that move this frame (their FAPs' feature
// points), for the fold guard.
const uint8_t* DeformerImpl::hold() {
  for (uint32_t c : active_) {
    const int32_t v = design_.points[c].vertex;
    if (v < 0) continue;
    held_[static_cast<size_t>(v)] =
        disp_[3 * c] != 0 || disp_[3 * c + 1] != 0 || disp_[3 * c + 2] != 0 || angle_[c] != 0;
  }
  return held_.data();
}

// Pupil dilation: iris vertices move along the eyeball, away from (or towards) the gaze
// axis, by the scale at the pupil fading to none at the iris border.
void DeformerImpl::apply_iris(const FrameRigid& fr, std::span<float> out) const {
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

}  // namespace detail

std::string cache_dir_next_to(const face::FaceModel& face) {
  if (face.source.empty() || face.source == "-") return {};
  const std::filesystem::path parent = std::filesystem::path(face.source).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

Result<std::unique_ptr<Deformer>> Deformer::create(const face::FaceModel& face,
                                                   const ControlPointDesign& design,
                                                   const DeformSettings& settings) {
  if (Status s = detail::check_face(face); !s) return s.error();
  if (!(settings.realtime_threshold >= 0) || !std::isfinite(settings.realtime_threshold)) {
    return make_error(ErrorKind::kUsage, "realtime_threshold must be a finite number >= 0");
  }
  auto impl = std::make_unique<detail::DeformerImpl>(face, design, settings);
  if (Status s = impl->init(face); !s) return s.error();
  return std::unique_ptr<Deformer>(std::move(impl));
}

}  // namespace m4face::deform