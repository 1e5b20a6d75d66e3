#include "test_helpers.h"

#include <gtest/gtest.h>

#include <cmath>

#include "m4face/face/procedural_head.h"

namespace m4face::deform::test {

const face::FaceModel& procedural_head() {
  static const face::FaceModel head = face::make_procedural_head();
  return head;
}

const ControlPointDesign& procedural_design() {
  static const ControlPointDesign design = [] {
    auto d = design_control_points(procedural_head());
    EXPECT_TRUE(d.ok()) << d.error().to_string();
    return d.ok() ? d.value() : ControlPointDesign{};
  }();
  return design;
}

std::unique_ptr<Deformer> make_deformer(const face::FaceModel& f, const ControlPointDesign& d,
                                        const DeformSettings& s) {
  auto r = Deformer::create(f, d, s);
  EXPECT_TRUE(r.ok()) << r.error().to_string();
  return r.ok() ? std::move(r.value()) : nullptr;
}

double head_size(const face::FaceModel& f) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < f.positions.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], static_cast<double>(f.positions[i]));
    hi[i % 3] = std::max(hi[i % 3], static_cast<double>(f.positions[i]));
  }
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                   (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

std::vector<double> random_displacements(const ControlPointDesign& d, double amplitude,
                                         std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  std::vector<double> disp(3 * d.points.size(), 0.0);
  for (size_t c = 0; c < d.points.size(); ++c) {
    if (d.points[c].role != CpRole::kActive) continue;
    for (size_t k = 0; k < 3; ++k) disp[3 * c + k] = u(rng);
  }
  return disp;
}

}  // namespace m4face::deform::test
