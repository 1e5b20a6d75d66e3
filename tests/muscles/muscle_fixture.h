// Shared by the muscle tests: the default head (skipped when it is not built) and the
// procedural head, each with its default muscle set and one MuscleDriver per mode, built
// once per test process (CTest runs each test in its own), their deformers' coefficients
// and corrective shapes kept in the binary's shared cache folder (tests/shared_cache_dir.h:
// computed by the first test, read back by the others and by the second driver).
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "../shared_cache_dir.h"
#include "m4face/drive/muscles.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"

namespace m4face::drive::testing {

struct MuscleFace {
  face::FaceModel face;
  MuscleSet set;
  std::unique_ptr<MuscleDriver> cp, classic;
  std::string error;

  std::vector<float> pose(MuscleDriver& d, const std::vector<double>& c) const {
    std::vector<float> pos(face.positions.size());
    d.apply(c, FapValues{}, pos, {});
    return pos;
  }
  std::vector<double> zero() const { return std::vector<double>(set.size(), 0.0); }
  std::vector<double> one(const std::string& muscle, double c) const {
    std::vector<double> v = zero();
    const int i = set.find(muscle);
    if (i >= 0) v[static_cast<size_t>(i)] = c;
    return v;
  }
  // Displacement of feature point `fp` ("8.3") in `pos`.
  std::array<double, 3> moved(const std::vector<float>& pos, const char* fp) const {
    const face::FeaturePoint* p = face.feature_point(fp);
    if (!p || p->vertex < 0) return {NAN, NAN, NAN};
    const size_t v = static_cast<size_t>(p->vertex);
    return {pos[3 * v] - face.positions[3 * v], pos[3 * v + 1] - face.positions[3 * v + 1],
            pos[3 * v + 2] - face.positions[3 * v + 2]};
  }
};

inline MuscleFace* build(face::FaceModel f) {
  auto* s = new MuscleFace;
  s->face = std::move(f);
  auto set = default_muscle_set(s->face);
  if (!set.ok()) {
    s->error = set.error().to_string();
    return s;
  }
  s->set = *set;
  DriverSettings ds;
  ds.deform.cache_dir = shared_test_cache_dir();
  auto cp = MuscleDriver::create(s->face, s->set, ds, MuscleMode::kControlPoints);
  auto cl = MuscleDriver::create(s->face, s->set, ds, MuscleMode::kClassicWaters);
  if (!cp.ok()) s->error = cp.error().to_string();
  if (!cl.ok()) s->error = cl.error().to_string();
  if (cp.ok()) s->cp = std::move(*cp);
  if (cl.ok()) s->classic = std::move(*cl);
  return s;
}

// nullptr when the default head is not built.
inline MuscleFace* default_head() {
  static MuscleFace* s = []() -> MuscleFace* {
    auto f = face::load_default_face();
    if (!f.ok()) return nullptr;
    return build(std::move(*f));
  }();
  return s;
}

inline MuscleFace& procedural() {
  static MuscleFace* s = build(face::make_procedural_head());
  return *s;
}

#define M4FACE_NEED_DEFAULT_HEAD(var)                                                   \
  ::m4face::drive::testing::MuscleFace* var = ::m4face::drive::testing::default_head(); \
  if (!var) GTEST_SKIP() << "the default head is not built";                            \
  ASSERT_TRUE(var->error.empty()) << var->error

}  // namespace m4face::drive::testing
