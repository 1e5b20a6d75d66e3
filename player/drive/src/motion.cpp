#include "m4face/drive/motion.h"

#include <algorithm>
#include <cmath>

#include "m4face/face/vec3.h"

namespace m4face::drive {
namespace {

using namespace face::vec3_ops;

std::string fp_name(int fp) {
  return std::string(fapu::feature_points()[fp].name);
}

bool has_part(const face::FaceModel& face, face::PartKind kind) {
  for (const face::Part& p : face.parts)
    if (p.kind == kind) return true;
  return false;
}

}  // namespace

std::array<double, 3> rotate(const std::array<double, 3>& v, const std::array<double, 3>& axis,
                             double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  const Vec3 kxv = cross(axis, v);
  const double k = dot(axis, v) * (1 - c);
  return {v[0] * c + kxv[0] * s + axis[0] * k, v[1] * c + kxv[1] * s + axis[1] * k,
          v[2] * c + kxv[2] * s + axis[2] * k};
}

MotionMapper::MotionMapper(const face::FaceModel& face, const FeaturePointControl& controls,
                           size_t control_point_count, const RoutingTable& routing)
    : routing_(routing), fapus_(face.fapus), controls_(controls), count_(control_point_count) {
  for (int fp = 0; fp < fapu::kNumFeaturePoints; ++fp) {
    const fapu::Point3& p = face.feature_points[fp].position;
    neutral_[fp] = {p.x, p.y, p.z};
    if (controls_[fp] >= static_cast<int32_t>(count_)) controls_[fp] = -1;
  }
  pupil_diameter_ = std::max(kPupilFraction * face.fapus.irisd * 1024, 1e-12);

  const bool has_tongue = has_part(face, face::PartKind::kTongue);
  const bool has_eye[2] = {has_part(face, face::PartKind::kEyeLeft),
                           has_part(face, face::PartKind::kEyeRight)};
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    const Route& r = routing_[f - 1];
    std::string& why = reasons_[f - 1];
    const int fp = r.feature_point;
    if (fp < 0 || fp >= fapu::kNumFeaturePoints) {
      why = "the routing table gives it no feature point";
      continue;
    }
    if (!(fapus_.get(r.unit) > 0)) {
      why = std::string("the face's ") + std::string(fapu::unit_name(r.unit)) +
            " FAPU is not positive";
      continue;
    }
    const bool tongue_fap = fapu::fap(f).group == 6;
    if (tongue_fap && !has_tongue) {
      why = "the face has no tongue part";
      continue;
    }
    switch (r.target) {
      case Target::kPoint:
        if (controls_[fp] < 0) why = "no active control point on feature point " + fp_name(fp);
        break;
      case Target::kTongueRoll: {
        int other = fapu::feature_point_index("6.4").value_or(-1);
        if (controls_[fp] < 0 || other < 0 || controls_[other] < 0)
          why = "no active control points on feature points 6.3 and 6.4";
        break;
      }
      case Target::kEyeYaw:
      case Target::kEyePitch:
      case Target::kEyeThrust:
      case Target::kPupil:
        if (!has_eye[r.side])
          why = r.side == 0 ? "the face has no left eyeball part"
                            : "the face has no right eyeball part";
        break;
      case Target::kJawOpen:
      case Target::kJawThrust:
      case Target::kJawShift:
      case Target::kUpperLid:
      case Target::kLowerLid:
        if (!face.feature_points[fp].present) why = "the face lacks feature point " + fp_name(fp);
        break;
      case Target::kHeadPitch:
      case Target::kHeadYaw:
      case Target::kHeadRoll:
        break;
    }
  }
}

void MotionMapper::map(const FapValues& values, std::span<double> displacements,
                       deform::RigidMotion& rigid) {
  std::fill(displacements.begin(), displacements.end(), 0.0);
  rigid = deform::RigidMotion{};
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    const double v = values.value[f - 1];
    if (v == 0) continue;
    if (!reasons_[f - 1].empty()) {
      ignored_.set(f - 1);
      continue;
    }
    const Route& r = routing_[f - 1];
    if (r.unidirectional && v < 0) clamped_.set(f - 1);
    const double amount = physical_amount(r, v, fapus_);
    // Rigid fields: the FAP's motion projected on (or its rotation about) the field's axis.
    const double along = amount * dot(r.axis, target_field_axis(r.target));
    const size_t s = r.side < 0 ? 0 : static_cast<size_t>(r.side);
    switch (r.target) {
      case Target::kPoint: {
        double* d = &displacements[static_cast<size_t>(controls_[r.feature_point]) * 3];
        for (int k = 0; k < 3; ++k) d[k] += amount * r.axis[k];
        break;
      }
      case Target::kTongueRoll: {
        const int fp_r = r.feature_point + 1;  // 6.4 follows 6.3 in the standard's order
        std::array<double, 3> c;
        for (int k = 0; k < 3; ++k) c[k] = 0.5 * (neutral_[r.feature_point][k] + neutral_[fp_r][k]);
        const int fps[2] = {r.feature_point, fp_r};
        for (int i = 0; i < 2; ++i) {
          std::array<double, 3> rel;
          for (int k = 0; k < 3; ++k) rel[k] = neutral_[fps[i]][k] - c[k];
          std::array<double, 3> moved = rotate(rel, r.axis, i == 0 ? amount : -amount);
          double* d = &displacements[static_cast<size_t>(controls_[fps[i]]) * 3];
          for (int k = 0; k < 3; ++k) d[k] += moved[k] - rel[k];
        }
        break;
      }
      case Target::kJawOpen:
        rigid.jaw_open += along;
        break;
      case Target::kJawThrust:
        rigid.jaw_thrust += along;
        break;
      case Target::kJawShift:
        rigid.jaw_shift += along;
        break;
      case Target::kUpperLid:
        rigid.upper_lid_close[s] += along;
        break;
      case Target::kLowerLid:
        rigid.lower_lid_close[s] += along;
        break;
      case Target::kEyeYaw:
        rigid.eye_yaw[s] += along;
        break;
      case Target::kEyePitch:
        rigid.eye_pitch[s] += along;
        break;
      case Target::kEyeThrust:
        rigid.eye_thrust[s] += along;
        break;
      case Target::kPupil:
        rigid.pupil_scale[s] = std::max(kMinPupilScale, 1 + amount / pupil_diameter_);
        break;
      case Target::kHeadPitch:
        rigid.head_pitch += along;
        break;
      case Target::kHeadYaw:
        rigid.head_yaw += along;
        break;
      case Target::kHeadRoll:
        rigid.head_roll += along;
        break;
    }
  }
}

}  // namespace m4face::drive
