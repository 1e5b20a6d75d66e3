#include "m4face/drive/driver.h"

#include <algorithm>
#include <utility>

namespace m4face::drive {

FeaturePointControl feature_point_controls(const deform::ControlPointDesign& design) {
  FeaturePointControl c{};
  for (int fp = 0; fp < fapu::kNumFeaturePoints; ++fp) c[fp] = design.find_active_feature_point(fp);
  return c;
}

std::vector<deform::CorrectiveChannel> corrective_channels(const MotionMapper& mapper,
                                                           size_t control_point_count) {
  using Input = deform::CorrectiveChannel::Input;
  std::vector<deform::CorrectiveChannel> out;
  MotionMapper m = mapper;  // map() keeps what it saw
  std::vector<double> d(3 * control_point_count);
  deform::RigidMotion rigid;
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    if (!m.routable(f)) continue;
    const Route& r = m.routing()[f - 1];
    deform::CorrectiveChannel c;
    switch (r.target) {
      case Target::kPoint:
        c.input = Input::kPoint;
        break;
      case Target::kJawOpen:
        c.input = Input::kJawOpen;
        break;
      case Target::kJawThrust:
        c.input = Input::kJawThrust;
        break;
      case Target::kJawShift:
        c.input = Input::kJawShift;
        break;
      case Target::kUpperLid:
        c.input = Input::kUpperLidClose;
        break;
      case Target::kLowerLid:
        c.input = Input::kLowerLidClose;
        break;
      default:
        continue;  // eyeballs, pupils, the head, the tongue: no skin DFFD of their own
    }
    c.side = static_cast<uint8_t>(r.side == 1 ? 1 : 0);
    if (c.input == Input::kPoint) {
      const int32_t cp = m.control_of(r.feature_point);
      int axis = -1;
      for (int k = 0; k < 3; ++k)
        if (r.axis[k] != 0) axis = axis < 0 ? k : 3;
      if (cp < 0 || axis < 0 || axis > 2) continue;  // not along one axis
      c.control_point = static_cast<uint32_t>(cp);
      c.axis = static_cast<uint8_t>(axis);
    }
    double limit[2] = {0, 0};
    for (int i = 0; i < 2; ++i) {
      FapValues values;
      values.at(f) = (i == 0 ? 1 : -1) * standard_range(f);
      m.map(values, d, rigid);
      limit[i] = deform::corrective_input(c, d, rigid);
    }
    // Whichever way the FAP's positive value moves the input, the channel's limits are
    // the input's.
    c.positive = std::max({limit[0], limit[1], 0.0});
    c.negative = std::min({limit[0], limit[1], 0.0});
    if (c.positive == 0 && c.negative == 0) continue;
    auto same = [&](const deform::CorrectiveChannel& o) {
      return o.input == c.input && o.control_point == c.control_point && o.axis == c.axis &&
             o.side == c.side;
    };
    auto it = std::find_if(out.begin(), out.end(), same);
    if (it == out.end()) {
      out.push_back(c);
    } else {
      it->positive = std::max(it->positive, c.positive);
      it->negative = std::min(it->negative, c.negative);
    }
  }
  return out;
}

Result<std::unique_ptr<Driver>> Driver::create(const face::FaceModel& face,
                                               const DriverSettings& settings) {
  Result<deform::ControlPointDesign> design = deform::design_control_points(face);
  if (!design) return design.error();
  deform::DeformSettings ds = settings.deform;
  if (settings.correctives && ds.fold_guard && ds.correctives.empty()) {
    const MotionMapper mapper(face, feature_point_controls(*design), design->points.size(),
                              settings.routing);
    ds.correctives = corrective_channels(mapper, design->points.size());
  }
  Result<std::unique_ptr<deform::Deformer>> deformer = deform::Deformer::create(face, *design, ds);
  if (!deformer) return deformer.error();
  return std::unique_ptr<Driver>(new Driver(face, std::move(*deformer), settings));
}

Driver::Driver(const face::FaceModel& face, std::unique_ptr<deform::Deformer> deformer,
               const DriverSettings& settings)
    : face_(face),
      deformer_(std::move(deformer)),
      warn_(settings.warn),
      resolver_(settings.resolve),
      mapper_(face, feature_point_controls(deformer_->design()), deformer_->control_point_count(),
              settings.routing),
      displacements_(deformer_->control_point_count() * 3, 0.0),
      fap_displacements_(displacements_.size(), 0.0) {}

void Driver::set_routing(const RoutingTable& routing) {
  mapper_ = MotionMapper(face_, feature_point_controls(deformer_->design()),
                         deformer_->control_point_count(), routing);
  warned_ignored_.reset();
  warned_clamped_.reset();
}

void Driver::apply(const codec::FapFrame& frame, std::span<float> positions_out,
                   std::span<float> normals_out) {
  resolver_.resolve(frame, values_);
  apply(values_, positions_out, normals_out);
}

void Driver::apply(const FapValues& values, std::span<float> positions_out,
                   std::span<float> normals_out) {
  mapper_.map(values, displacements_, rigid_);
  deformer_->apply(displacements_, rigid_, positions_out, normals_out);
  report();
}

void Driver::apply(const FapValues& values, std::span<const double> extra, double extra_jaw_open,
                   std::span<float> positions_out, std::span<float> normals_out) {
  mapper_.map(values, displacements_, rigid_);
  // The corrective shapes stand for the FAPs' own motion (deform::Deformer::apply): they
  // are weighed by it alone, not by the extra motion on top.
  std::copy(displacements_.begin(), displacements_.end(), fap_displacements_.begin());
  const deform::RigidMotion fap_rigid = rigid_;
  if (extra.size() == displacements_.size()) {
    for (size_t i = 0; i < extra.size(); ++i) displacements_[i] += extra[i];
  }
  rigid_.jaw_open += extra_jaw_open;
  deformer_->apply(displacements_, rigid_, fap_displacements_, fap_rigid, positions_out,
                   normals_out);
  report();
}

void Driver::report() {
  std::bitset<fapu::kNumFaps> ignored = mapper_.ignored_seen() & ~warned_ignored_;
  std::bitset<fapu::kNumFaps> clamped = mapper_.clamped_seen() & ~warned_clamped_;
  const bool high_level = resolver_.clamped_high_level() && !warned_high_level_;
  if (ignored.none() && clamped.none() && !high_level) return;
  warned_ignored_ |= ignored;
  warned_clamped_ |= clamped;
  warned_high_level_ = warned_high_level_ || high_level;
  if (!warn_) return;
  for (int f = 3; f <= fapu::kNumFaps; ++f) {
    const std::string name = "FAP " + std::to_string(f) + " " + std::string(fapu::fap(f).name);
    if (ignored.test(f - 1)) warn_(name + " ignored: " + mapper_.unroutable_reason(f));
    if (clamped.test(f - 1))
      warn_(name + " is unidirectional: negative values are treated as 0 (neutral)");
  }
  if (high_level)
    warn_("viseme/expression select or blend out of range: clamped (select -> neutral)");
}

}  // namespace m4face::drive
