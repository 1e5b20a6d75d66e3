// Resolved low-level FAP values of one frame: what the driver turns into motion.
#pragma once

#include <array>

#include "m4face/fapu/tables.h"

namespace m4face::drive {

// value[fap - 1] in FAP units (multiplied by the FAP's FAPU at routing) for FAPs 3-68;
// entries 0 and 1 (FAPs 1 and 2) are always 0: high-level FAPs are expanded into the
// low-level values before they get here. Fractional values arise from blending and
// interpolation. Fixed size: copying one allocates nothing.
struct FapValues {
  std::array<double, fapu::kNumFaps> value{};
  double get(int fap) const { return value[fap - 1]; }
  double& at(int fap) { return value[fap - 1]; }
  friend bool operator==(const FapValues&, const FapValues&) = default;
};

}  // namespace m4face::drive
