// The FAP driver (docs/method.md §6): created once per face, then one call per frame turns a
// FAP frame into vertex positions (and normals) through the deformation engine.
#pragma once

#include <bitset>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "m4face/base/log.h"
#include "m4face/codec/fap_frame.h"
#include "m4face/deform/deformer.h"
#include "m4face/drive/fap_values.h"
#include "m4face/drive/motion.h"
#include "m4face/drive/resolver.h"
#include "m4face/drive/routing.h"
#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"

namespace m4face::drive {

struct DriverSettings {
  ResolveSettings resolve;        // untransmitted FAPs (hold by default), viseme table
  deform::DeformSettings deform;  // real-time mode, coefficient cache
  // The FAP -> motion routing. Keep the standard one; a custom table is for experiments
  // and for the tests that check the conformance probe catches a broken driver.
  RoutingTable routing = standard_routing();
  // Corrective shapes (deform::CorrectiveChannel) for every FAP that moves skin through a
  // control point, the jaw or a lid, at the standard's range (corrective_channels), when
  // `deform.correctives` is empty and the fold guard is on. On by default (docs/method.md
  // §4): they cut fap.continuity failures of `m4face check --face` on the default head
  // from 87 to 34 (11 with the untangler's continuation) and cost 1.14-1.20x on the xface
  // and VREng streams (bench_drive
  // `.../correctives` against `.../no_correctives`); the glTF rig carries them as targets
  // of their own (interop gltf_rig.h, add_corrective_targets). Off only to measure what
  // the guard alone does. Weighed by the FAPs' motion alone (apply() with `extra`).
  bool correctives = true;
  // Receives each kind of tolerated problem once ("FAP 44 raise_tongue_tip ignored: the
  // face has no tongue part"). May be empty.
  WarnFn warn;  // m4face/base/log.h
};

class Driver {
 public:
  // Designs the face's control points and builds its Deformer (the slow part: Sibson
  // coefficients, or the cache). `face` is referenced, not copied: it must outlive the
  // driver. Errors come from the control-point design and the deformer.
  static Result<std::unique_ptr<Driver>> create(const face::FaceModel& face,
                                                const DriverSettings& settings = {});

  // One stream frame, in stream order (the resolver holds untransmitted FAPs across
  // calls). `positions_out`: #V by 3 model units; `normals_out`: #V by 3 or empty.
  // Allocates nothing (apart from the first warning of each kind).
  void apply(const codec::FapFrame& frame, std::span<float> positions_out,
             std::span<float> normals_out);
  // Already-resolved values (e.g. from a FapSampler). Does not touch the resolver.
  void apply(const FapValues& values, std::span<float> positions_out, std::span<float> normals_out);
  // The same plus motion from the muscle driver (muscles.h): `extra` (#C by 3, model
  // units) is added to the FAPs' active control-point displacements and `extra_jaw_open`
  // (model units of chin descent) to their jaw opening, before the deformer runs. The
  // corrective shapes (DriverSettings::correctives) are weighed by the FAPs' motion alone.
  void apply(const FapValues& values, std::span<const double> extra, double extra_jaw_open,
             std::span<float> positions_out, std::span<float> normals_out);
  // Forgets held FAP values (after a seek).
  void reset() { resolver_.reset(); }
  // Replaces the routing table (load-time call: rebuilds the mapper, forgets warnings).
  void set_routing(const RoutingTable& routing);

  const face::FaceModel& face() const { return face_; }
  const deform::Deformer& deformer() const { return *deformer_; }
  const MotionMapper& mapper() const { return mapper_; }
  // The motion of the last apply(): #C by 3 control-point displacements and the rigid part.
  std::span<const double> displacements() const { return displacements_; }
  const deform::RigidMotion& rigid() const { return rigid_; }
  // The values of the last apply(const FapFrame&).
  const FapValues& resolved() const { return values_; }

 private:
  Driver(const face::FaceModel& face, std::unique_ptr<deform::Deformer> deformer,
         const DriverSettings& settings);
  void report();

  const face::FaceModel& face_;
  std::unique_ptr<deform::Deformer> deformer_;
  WarnFn warn_;
  FapResolver resolver_;
  MotionMapper mapper_;
  std::vector<double> displacements_;
  std::vector<double> fap_displacements_;  // apply() with `extra`: the FAPs' part alone
  deform::RigidMotion rigid_;
  FapValues values_;
  std::bitset<fapu::kNumFaps> warned_ignored_, warned_clamped_;
  bool warned_high_level_ = false;
};

// The corrective channels of the FAPs `mapper` routes to a control point, the jaw or a
// lid, each at the input's values for the FAP at +-standard_range (one channel per input:
// FAPs that share one take the widest limits). The unidirectional FAPs have no negative.
std::vector<deform::CorrectiveChannel> corrective_channels(const MotionMapper& mapper,
                                                           size_t control_point_count);

// The active control point on each feature point of `design`.
FeaturePointControl feature_point_controls(const deform::ControlPointDesign& design);

}  // namespace m4face::drive
