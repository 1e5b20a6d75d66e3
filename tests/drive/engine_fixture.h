// Shared by the engine tests: one Driver per face for the whole test binary (building a
// Deformer computes Sibson coefficients, the slow part).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "m4face/drive/driver.h"
#include "m4face/face/procedural_head.h"

namespace m4face::drive::testing {

struct SharedFace {
  face::FaceModel face;
  std::unique_ptr<Driver> driver;
  std::vector<std::string> warnings;
};

// The procedural head and its driver (standard settings, warnings collected).
inline SharedFace& procedural() {
  static SharedFace* s = [] {
    auto* f = new SharedFace;
    f->face = face::make_procedural_head();
    DriverSettings settings;
    settings.warn = [f](const std::string& w) { f->warnings.push_back(w); };
    auto d = Driver::create(f->face, settings);
    if (d.ok()) f->driver = std::move(*d);
    return f;
  }();
  return *s;
}

}  // namespace m4face::drive::testing
