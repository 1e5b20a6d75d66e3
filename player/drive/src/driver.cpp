#include "m4face/drive/driver.h"

#include <utility>

namespace m4face::drive {

FeaturePointControl feature_point_controls(const deform::ControlPointDesign& design) {
  FeaturePointControl c{};
  for (int fp = 0; fp < fapu::kNumFeaturePoints; ++fp) c[fp] = design.find_active_feature_point(fp);
  return c;
}

Result<std::unique_ptr<Driver>> Driver::create(const face::FaceModel& face,
                                               const DriverSettings& settings) {
  Result<deform::ControlPointDesign> design = deform::design_control_points(face);
  if (!design) return design.error();
  Result<std::unique_ptr<deform::Deformer>> deformer =
      deform::Deformer::create(face, *design, settings.deform);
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
      displacements_(deformer_->control_point_count() * 3, 0.0) {}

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
  if (extra.size() == displacements_.size()) {
    for (size_t i = 0; i < extra.size(); ++i) displacements_[i] += extra[i];
  }
  rigid_.jaw_open += extra_jaw_open;
  deformer_->apply(displacements_, rigid_, positions_out, normals_out);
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
