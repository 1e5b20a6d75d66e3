// Shared helpers for the deformation tests: the procedural head and its deformer, built
// once per process.
#pragma once

#include <memory>
#include <random>
#include <vector>

#include "m4face/deform/control_points.h"
#include "m4face/deform/deformer.h"
#include "m4face/face/face_model.h"

namespace m4face::deform::test {

const face::FaceModel& procedural_head();
const ControlPointDesign& procedural_design();

std::unique_ptr<Deformer> make_deformer(const face::FaceModel& f, const ControlPointDesign& d,
                                        const DeformSettings& s = {});

// Settings with `edit` applied to the defaults.
template <class F>
DeformSettings settings(F edit) {
  DeformSettings s;
  edit(s);
  return s;
}

// Size of the head (bounding-box diagonal), model units.
double head_size(const face::FaceModel& f);

// Random displacements of the active points within +-amplitude per axis (others 0).
std::vector<double> random_displacements(const ControlPointDesign& d, double amplitude,
                                         std::mt19937& rng);

}  // namespace m4face::deform::test
