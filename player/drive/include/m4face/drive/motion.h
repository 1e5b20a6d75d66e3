// Resolved FAP values -> control-point displacements and rigid motion, for one face
// (docs/method.md §6 step 3-4). The physical side of the routing table: FAPUs, the face's
// control points and parts.
#pragma once

#include <array>
#include <bitset>
#include <cstdint>
#include <span>
#include <string>

#include "m4face/deform/control_points.h"
#include "m4face/deform/deformer.h"
#include "m4face/drive/fap_values.h"
#include "m4face/drive/routing.h"
#include "m4face/face/face_model.h"

namespace m4face::drive {

// The active control point on each feature point (0..83), -1 where the design has none
// (the Driver fills it from ControlPointDesign::find_active_feature_point).
using FeaturePointControl = std::array<int32_t, fapu::kNumFeaturePoints>;

// Neutral pupil diameter as a fraction of IRISD0 (the iris diameter): a human pupil is
// about 4 mm in a 12 mm iris. FAPs 29/30 change the pupil diameter by value x IRISD, so
// pupil_scale = 1 + value x IRISD / (kPupilFraction x IRISD0), never below kMinPupilScale.
inline constexpr double kPupilFraction = 1.0 / 3.0;
inline constexpr double kMinPupilScale = 0.05;

class MotionMapper {
 public:
  // `face` and `routing` are copied from as needed and not referenced afterwards.
  // `controls` has #C = `control_point_count` entries in range, or -1.
  MotionMapper(const face::FaceModel& face, const FeaturePointControl& controls,
               size_t control_point_count, const RoutingTable& routing = standard_routing());

  // Why FAP `fap` (3..68) cannot move this face ("the face has no tongue part", "no active
  // control point on feature point 10.1", ...), or empty when it can.
  const std::string& unroutable_reason(int fap) const { return reasons_[fap - 1]; }
  bool routable(int fap) const { return reasons_[fap - 1].empty(); }

  // One frame: writes `displacements` (#C by 3, model units, zero except for the driven
  // active control points) and `rigid`. Unroutable FAPs are ignored; FAPs ignored with a
  // non-zero value and unidirectional FAPs clamped from a negative value are flagged in
  // ignored_seen() / clamped_seen(). Allocates nothing.
  void map(const FapValues& values, std::span<double> displacements, deform::RigidMotion& rigid);

  std::bitset<fapu::kNumFaps> ignored_seen() const { return ignored_; }
  std::bitset<fapu::kNumFaps> clamped_seen() const { return clamped_; }
  const RoutingTable& routing() const { return routing_; }
  const fapu::Fapus& fapus() const { return fapus_; }
  int32_t control_of(int feature_point) const { return controls_[feature_point]; }

 private:
  RoutingTable routing_;
  fapu::Fapus fapus_;
  FeaturePointControl controls_;
  size_t count_;
  std::array<std::string, fapu::kNumFaps> reasons_;
  std::array<std::array<double, 3>, fapu::kNumFeaturePoints> neutral_{};
  double pupil_diameter_ = 1;
  std::bitset<fapu::kNumFaps> ignored_, clamped_;
};

// Rotates `v` by `angle` radians about the unit `axis` (right-handed, Rodrigues).
std::array<double, 3> rotate(const std::array<double, 3>& v, const std::array<double, 3>& axis,
                             double angle);

}  // namespace m4face::drive
