// The per-FAP glTF rig (`export --gltf-targets`, gltf_export.h): its morph targets, each
// with the function of one frame's FAP values that is its weight. The exporter writes the
// targets, the weights of every frame (the animation's weights channel) and, per target,
// a description of its weight function in mesh.extras.targetWeights, so that a program
// driving the rig by FAP values computes the same weights (README "glTF export").
//
// A rig is a list of targets that builders append to, in order:
// - add_fap_targets: one linear target per FAP the face responds to (the displacement per
//   FAP unit, probed at a moderate value), weight = the FAP's value;
// - add_lip_corner_correctives: the lip-corner rule (deformer.cpp keep_lip_corners_apart),
//   two correctives per mouth corner;
// - add_jaw_lip_correctives: the player's jaw and lower-lip rule (deformer.cpp
//   lower_lip_on_jaw), which no linear target holds, as one corrective per lower-lip point.
// - add_corrective_targets: the player's corrective shapes (DriverSettings::correctives),
//   one target each, their weights the player's own per frame (not a function of FAP
//   values alone).
// A new corrective kind is one more builder: a shape (per unit of weight, in the head's
// frame, as the player's positions before the head rotation) and a weight function with
// its description ({"kind", "faps", its parameters, "formula"}).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "m4face/drive/driver.h"

namespace m4face::interop::rig {

struct Target {
  std::string name;               // mesh.extras.targetNames
  int fap = 0;                    // add_fap_targets' FAP, else 0
  Eigen::VectorXf shape, nshape;  // 3 x morph vertices: displacement, normal change per unit
  nlohmann::json doc;             // mesh.extras.targetWeights: kind, faps, parameters, formula
  std::function<double(const drive::FapValues&)> weight;
  // add_corrective_targets: the index of the player's corrective shape
  // (deform::Deformer::corrective_shape) whose weight in each frame is this target's;
  // `weight` is then empty. -1 for the others.
  int corrective = -1;
};

// What the builders measure with: the driver (probed with single FAPs and combinations),
// the morph vertices (global indices, in target order) and the probe values.
class Context {
 public:
  Context(drive::Driver& driver, const std::vector<uint32_t>& morph_vertices, double probe_units,
          double probe_au, double still);
  drive::Driver& driver() { return driver_; }
  // The morph index of global vertex v, or -1.
  int64_t morph_index(int64_t v) const {
    return v >= 0 && static_cast<size_t>(v) < index_.size() ? index_[static_cast<size_t>(v)] : -1;
  }
  // The probe value of FAP f: probe_au for angles, probe_units for the rest.
  double probe(int fap) const;
  // The displacement and normal change of the morph vertices from the neutral face at
  // `values`, divided by `per`, less what the player's corrective shapes added in that
  // frame (their weights times their shapes below: they are targets of their own, so a
  // linear target probed where a shape already acts must not carry it too).
  void response(const drive::FapValues& values, double per, Eigen::VectorXf& shape,
                Eigen::VectorXf& nshape);
  // The player's corrective shape i on the morph vertices (3 x morph vertices, per unit
  // of its weight), and the normal change it makes from the neutral face.
  const Eigen::VectorXf& corrective_shape(size_t i) const { return corr_shape_[i]; }
  const Eigen::VectorXf& corrective_nshape(size_t i) const { return corr_nshape_[i]; }
  // A shape whose largest coordinate times `scale` is at most this moves nothing.
  double still() const { return still_; }

 private:
  drive::Driver& driver_;
  const std::vector<uint32_t>& morph_;
  std::vector<int64_t> index_;
  double probe_units_, probe_au_, still_;
  std::vector<float> pos_, nrm_, base_p_, base_n_;
  std::vector<Eigen::VectorXf> corr_shape_, corr_nshape_;
};

// The target of FAP `fap` made by add_fap_targets, or nullptr.
const Target* fap_target(const std::vector<Target>& targets, int fap);

// One target per low-level FAP the face responds to, the head rotations (48-50) excepted
// (the head is a node): the displacement per FAP unit at the probe value. Weight: the
// FAP's value; for a unidirectional FAP (3 open_jaw, 14, 41, 42, 47) max(value, 0), as the
// player treats a negative value as 0.
void add_fap_targets(Context& ctx, std::vector<Target>& targets);

// The jaw and lower-lip rule (docs/method.md §4, deformer.cpp lower_lip_on_jaw): an active
// control point p of the lower mouth rides the jaw, which lowers it by `carry`; the lip
// FAPs' drop (drop = max(-dy, 0), dy their displacement of p along y) shares min(drop,
// carry) with it, so p ends max(drop, carry) below neutral, not drop + carry. The linear
// targets give the sum; the corrective adds the shared part back: its shape is p's lift by
// one unit (the lip FAP's own target per FAP unit: the deformation is linear in p's
// displacement), its weight
//     min(max(-(sum_i c_i fap_i), 0), k max(open_jaw, 0))
// in units of the first lip FAP: c_i = dy per unit of fap_i / |dy per unit of fap_0|
// (1 for a raise FAP alone), k = the open_jaw target's descent of p per unit / the same.
// This is exact for the rig's own jaw (the open_jaw target, linear): the rig's p ends
// max(drop, k open_jaw) below neutral as the player's ends max(drop, carry); what is left
// is the jaw's arc against its linear target, as without the rule.
void add_jaw_lip_correctives(Context& ctx, std::vector<Target>& targets);

// The lip-corner rule (deformer.cpp keep_lip_corners_apart): an outer lip corner (8.3 /
// 8.4) and its inner one (2.4 / 2.5) that would pass each other sideways are kept apart,
// the one not driven into the other giving way by a smooth ramp; stretching both corners
// (stretch_*_cornerlip with stretch_*_cornerlip_o, as the streams that fill the inner
// FAPs from the outer ones do) gives way only once, not once per FAP as a sum of targets
// would. Per pair, two correctives: the outer corner's push outward and the inner one's
// inward, each the corner's own response to one unit of its displacement, weighted by the
// rule itself in the corners' outward displacements O and I (sums of their x FAPs; units
// of the first outer FAP's displacement) and the neutral gap g:
//     d = I - O - g/2, h = g/4, push = 0 (d <= -h), d (d >= h), (d + h)^2 / 4h between,
//     outer: push max(I, 0) / (max(-O, 0) + max(I, 0)), inner: push max(-O, 0) / (...).
// The stretch FAPs' own targets, whose probes the rule pushed, lose that push (they become
// the deformation's linear response), so that the rig holds the rule exactly.
void add_lip_corner_correctives(Context& ctx, std::vector<Target>& targets);

// The player's corrective shapes (drive::DriverSettings::correctives, docs/method.md §4
// "Corrective shapes"; none when the driver has them off): one target per shape, the fold
// guard's correction of one input alone at one of its limits, named
// `corrective:<FAP name>:+` or `:-` after the first FAP that moves the input and the sign
// of that FAP's value that reaches the limit (`corrective:open_jaw:+`). Its weight in a
// frame is the one the player gave the shape there (deform::Deformer::corrective_weights,
// the frame rule of player/deform/src/correctives.h: the input over its limit, gated by how
// far the frame squeezes the shape's triangles, shared among the shapes on the same
// regions, to the shape's power, faded out below 1/1000). That rule reads the frame's
// pose, not only its FAP values, so the exporter records it as it drives (Target::
// corrective) and the description says so: a program driving the rig by FAP values alone
// has no formula for it. What the rig cannot hold of the player's use of them: the cap
// where shapes meet and the feature points a frame holds (linear targets add all of each).
void add_corrective_targets(Context& ctx, std::vector<Target>& targets);

}  // namespace m4face::interop::rig
