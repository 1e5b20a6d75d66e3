// The muscle model and the muscle driver (muscles.h).
#include "m4face/drive/muscles.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>

#include "m4face/face/geometry.h"
#include "m4face/face/vec3.h"

namespace m4face::drive {
namespace {

using namespace face::vec3_ops;

constexpr double kHalfPi = std::numbers::pi / 2;

bool iequal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const auto ca = static_cast<unsigned char>(a[i]), cb = static_cast<unsigned char>(b[i]);
    if (std::tolower(ca) != std::tolower(cb)) return false;
  }
  return true;
}

bool finite3(const Vec3& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

// Waters' radial fall-off: 0 at O rising to 1 at Rs, falling to 0 at Rf.
double radial(double d, double rs, double rf) {
  if (d >= rf) return 0;
  if (d < rs) return std::cos((1 - d / rs) * kHalfPi);
  return std::cos((d - rs) / (rf - rs) * kHalfPi);
}

// The sphincter's ellipsoidal radius (1 on the zone's boundary).
double sphincter_r(const Muscle& m, const Vec3& d) {
  const double x = d[0] / m.semi_axes[0], y = d[1] / m.semi_axes[1], z = d[2] / m.semi_axes[2];
  return std::sqrt(x * x + y * y + z * z);
}

double sphincter_f(const Muscle& m, double r) {
  if (r >= 1) return 0;
  const double s = std::clamp(m.falloff_start / m.falloff_finish, 0.0, 0.999);
  if (r <= s) return 1;
  return std::cos((r - s) / (1 - s) * kHalfPi);
}

}  // namespace

std::string_view muscle_kind_name(MuscleKind k) {
  switch (k) {
    case MuscleKind::kLinear:
      return "linear";
    case MuscleKind::kSphincter:
      return "sphincter";
    case MuscleKind::kJaw:
      return "jaw";
  }
  return "?";
}

std::string_view muscle_lip_name(MuscleLip l) {
  switch (l) {
    case MuscleLip::kBoth:
      return "both";
    case MuscleLip::kUpper:
      return "upper";
    case MuscleLip::kLower:
      return "lower";
  }
  return "?";
}

Status validate_muscle(const Muscle& m) {
  const auto bad = [&](const std::string& what) -> Status {
    return make_error(ErrorKind::kOutOfRange, "muscle " + m.name + ": " + what,
                      Location{{}, -1, -1, -1, m.name});
  };
  if (m.name.empty()) return bad("the name is empty");
  if (!(std::isfinite(m.tension) && m.tension > 0)) return bad("tension must be a positive number");
  if (m.kind == MuscleKind::kJaw) return {};
  if (!finite3(m.attachment) || !finite3(m.insertion))
    return bad("attachment and insertion must be finite positions");
  if (m.kind == MuscleKind::kLinear) {
    const Vec3 d = m.insertion - m.attachment;
    if (!(dot(d, d) > 0)) return bad("the attachment equals the insertion");
  }
  if (!(std::isfinite(m.falloff_start) && std::isfinite(m.falloff_finish) && m.falloff_start > 0 &&
        m.falloff_start < m.falloff_finish))
    return bad("fall-off start must be positive and less than fall-off finish (Rs < Rf), got Rs " +
               std::to_string(m.falloff_start) + ", Rf " + std::to_string(m.falloff_finish));
  if (m.kind == MuscleKind::kLinear) {
    if (!(m.zone_angle_deg > 0 && m.zone_angle_deg < 180))
      return bad("zone angle must be in (0, 180) degrees, got " + std::to_string(m.zone_angle_deg));
  } else {
    for (double a : m.semi_axes)
      if (!(std::isfinite(a) && a > 0)) return bad("semi-axes must be positive");
    if (!std::isfinite(m.purse)) return bad("purse must be a finite number");
  }
  return {};
}

int MuscleSet::find(std::string_view name) const {
  for (size_t i = 0; i < muscles.size(); ++i)
    if (iequal(muscles[i].name, name)) return static_cast<int>(i);
  return -1;
}

int MuscleExpressions::find(std::string_view name) const {
  for (size_t i = 0; i < expressions.size(); ++i)
    if (iequal(expressions[i].name, name)) return static_cast<int>(i);
  return -1;
}

void MuscleExpressions::merge(const MuscleExpressions& other) {
  for (const MuscleExpression& e : other.expressions) {
    const int i = find(e.name);
    if (i >= 0)
      expressions[static_cast<size_t>(i)] = e;
    else
      expressions.push_back(e);
  }
}

Status add_muscle_expression(const MuscleSet& set, const MuscleExpression& e, double weight,
                             std::span<double> contractions) {
  for (const auto& [name, a] : e.activations) {
    const int i = set.find(name);
    if (i < 0 || static_cast<size_t>(i) >= contractions.size())
      return make_error(ErrorKind::kMissing,
                        "expression " + e.name + " uses muscle " + name + ", which the set lacks",
                        Location{{}, -1, -1, -1, name});
    contractions[static_cast<size_t>(i)] += weight * a;
  }
  return {};
}

bool in_muscle_zone(const Muscle& m, const Vec3& p) {
  const Vec3 d = p - m.attachment;
  switch (m.kind) {
    case MuscleKind::kJaw:
      return false;
    case MuscleKind::kSphincter:
      return sphincter_r(m, d) < 1;
    case MuscleKind::kLinear: {
      const double dist = norm(d);
      if (!(dist < m.falloff_finish) || dist == 0) return false;
      const Vec3 axis = m.insertion - m.attachment;
      const double cos_b = dot(d, axis) / (dist * norm(axis));
      return cos_b > std::cos(m.zone_angle_deg * std::numbers::pi / 180);
    }
  }
  return false;
}

Vec3 muscle_displacement(const Muscle& m, double c, const Vec3& p) {
  if (!(c > 0)) return {0, 0, 0};
  const Vec3 d = p - m.attachment;
  switch (m.kind) {
    case MuscleKind::kJaw:
      return {0, 0, 0};
    case MuscleKind::kSphincter: {
      const double f = sphincter_f(m, sphincter_r(m, d));
      if (f <= 0) return {0, 0, 0};
      const double e = std::min(kStrain * c * m.tension * f, kMaxStrain);
      return {-e * d[0], -e * d[1], c * m.tension * f * m.purse};
    }
    case MuscleKind::kLinear: {
      const double dist = norm(d);
      if (!(dist < m.falloff_finish) || dist == 0) return {0, 0, 0};
      const Vec3 axis = m.insertion - m.attachment;
      const double cos_b = dot(d, axis) / (dist * norm(axis));
      const double cos_a = std::cos(m.zone_angle_deg * std::numbers::pi / 180);
      if (cos_b <= cos_a) return {0, 0, 0};
      const double da = (cos_b - cos_a) / (1 - cos_a);
      const double df = radial(dist, m.falloff_start, m.falloff_finish);
      const double e = std::min(kStrain * c * m.tension * da * df, kMaxStrain);
      return {-e * d[0], -e * d[1], -e * d[2]};
    }
  }
  return {0, 0, 0};
}

Result<std::unique_ptr<MuscleDriver>> MuscleDriver::create(const face::FaceModel& face,
                                                           MuscleSet set,
                                                           const DriverSettings& settings,
                                                           MuscleMode mode) {
  for (const Muscle& m : set.muscles)
    if (Status st = validate_muscle(m); !st.ok()) return st.error();
  for (size_t i = 0; i < set.muscles.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (iequal(set.muscles[i].name, set.muscles[j].name))
        return make_error(ErrorKind::kInvalid, "two muscles are called " + set.muscles[i].name,
                          Location{{}, -1, -1, -1, set.muscles[i].name});
  auto driver = Driver::create(face, settings);
  if (!driver.ok()) return driver.error();
  std::unique_ptr<MuscleDriver> md(new MuscleDriver);
  md->face_ = &face;
  md->driver_ = std::move(*driver);
  md->set_ = std::move(set);
  md->mode_ = mode;
  const deform::ControlPointDesign& design = md->driver_->deformer().design();
  md->muscle_cp_.assign(design.points.size() * 3, 0.0);
  if (mode == MuscleMode::kControlPoints) {
    for (size_t c = 0; c < design.points.size(); ++c) {
      if (design.points[c].role != deform::CpRole::kActive) continue;
      md->points_.push_back(design.points[c].position);
      md->point_index_.push_back(static_cast<uint32_t>(c));
      md->point_region_.push_back(design.points[c].region);
    }
  } else {
    const size_t nv = face.vertex_count();
    for (size_t v = 0; v < nv; ++v) {
      const face::PartKind k = face.parts[face.vertex_part[v]].kind;
      if (k != face::PartKind::kSkin && k != face::PartKind::kOther) continue;
      md->points_.push_back(
          {face.positions[3 * v], face.positions[3 * v + 1], face.positions[3 * v + 2]});
      md->point_index_.push_back(static_cast<uint32_t>(v));
      md->point_region_.push_back(face.vertex_region[v]);
    }
    md->vertex_disp_.assign(nv * 3, 0.0);
  }
  md->zone_start_.push_back(0);
  for (const Muscle& m : md->set_.muscles) {
    // A muscle of one lip leaves the other lip's region alone (MuscleLip).
    const face::Region other_lip = m.lip == MuscleLip::kUpper   ? face::Region::kLowerMouth
                                   : m.lip == MuscleLip::kLower ? face::Region::kUpperMouth
                                                                : face::Region::kCount;
    for (size_t i = 0; i < md->points_.size(); ++i)
      if (md->point_region_[i] != other_lip && in_muscle_zone(m, md->points_[i]))
        md->zone_.push_back(static_cast<uint32_t>(i));
    md->zone_start_.push_back(static_cast<uint32_t>(md->zone_.size()));
  }
  return md;
}

std::span<const uint32_t> MuscleDriver::zone(size_t muscle) const {
  return {zone_.data() + zone_start_[muscle], zone_start_[muscle + 1] - zone_start_[muscle]};
}

void MuscleDriver::evaluate(std::span<const double> contractions) {
  const size_t nm = std::min(contractions.size(), set_.muscles.size());
  std::fill(muscle_cp_.begin(), muscle_cp_.end(), 0.0);
  jaw_open_ = 0;
  const bool classic = mode_ == MuscleMode::kClassicWaters;
  if (classic) std::fill(vertex_disp_.begin(), vertex_disp_.end(), 0.0);
  double* out = classic ? vertex_disp_.data() : muscle_cp_.data();
  for (size_t m = 0; m < nm; ++m) {
    double c = contractions[m];
    if (!(c > 0)) continue;  // also NaN
    c = std::min(c, kMaxContraction);
    const Muscle& mu = set_.muscles[m];
    if (mu.kind == MuscleKind::kJaw) {
      jaw_open_ += c * mu.tension;
      continue;
    }
    for (uint32_t k = zone_start_[m]; k < zone_start_[m + 1]; ++k) {
      const uint32_t i = zone_[k];
      const Vec3 d = muscle_displacement(mu, c, points_[i]);
      double* o = out + static_cast<size_t>(point_index_[i]) * 3;
      o[0] += d[0];
      o[1] += d[1];
      o[2] += d[2];
    }
  }
}

void MuscleDriver::apply(std::span<const double> contractions, const FapValues& faps,
                         std::span<float> positions_out, std::span<float> normals_out) {
  evaluate(contractions);
  const bool classic = mode_ == MuscleMode::kClassicWaters;
  if (!classic) {
    driver_->apply(faps, muscle_cp_, jaw_open_, positions_out, normals_out);
    return;
  }
  driver_->apply(faps, {}, jaw_open_, positions_out, {});
  if (positions_out.size() != vertex_disp_.size()) return;
  for (size_t i = 0; i < point_index_.size(); ++i) {
    const size_t v = point_index_[i];
    for (size_t k = 0; k < 3; ++k)
      positions_out[3 * v + k] += static_cast<float>(vertex_disp_[3 * v + k]);
  }
  if (normals_out.size() == positions_out.size()) {
    recompute_normals(*face_, positions_out, normals_out);
  }
}

void MuscleDriver::fit_faps(FapValues& out) const {
  out = FapValues{};
  const RoutingTable& routing = standard_routing();
  const MotionMapper& mapper = driver_->mapper();
  const fapu::Fapus& fapus = mapper.fapus();
  const bool classic = mode_ == MuscleMode::kClassicWaters;
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    const Route& r = routing[static_cast<size_t>(f - 1)];
    const double unit = fapus.get(r.unit);
    if (!(unit > 0)) continue;
    if (r.target == Target::kJawOpen) {
      // open_jaw: the chin's descent along -y (the route's axis).
      out.at(f) = jaw_open_ * -r.axis[1] / unit;
      continue;
    }
    // Points and the eyelids (whose FAPs move the lid's feature point along y by a
    // rotation about the eyeball centre): the projection of the point's motion.
    const bool lid = r.target == Target::kUpperLid || r.target == Target::kLowerLid;
    if ((r.target != Target::kPoint && !lid) || r.feature_point < 0) continue;
    const double* d = nullptr;
    if (classic) {
      const int32_t v = face_->feature_points[static_cast<size_t>(r.feature_point)].vertex;
      if (v < 0 || static_cast<size_t>(v) * 3 >= vertex_disp_.size()) continue;
      d = &vertex_disp_[static_cast<size_t>(v) * 3];
    } else {
      const int32_t c = mapper.control_of(r.feature_point);
      if (c < 0) continue;
      d = &muscle_cp_[static_cast<size_t>(c) * 3];
    }
    const double along = d[0] * r.axis[0] + d[1] * r.axis[1] + d[2] * r.axis[2];
    out.at(f) = along / unit;
  }
}

void recompute_normals(const face::FaceModel& face, std::span<const float> positions,
                       std::span<float> normals) {
  face::smooth_normals(positions, face.triangles, normals);
}

}  // namespace m4face::drive
