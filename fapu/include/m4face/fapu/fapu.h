// The six Facial Animation Parameter Units (ISO/IEC 14496-2, spec §2), computed from the
// neutral face's feature points.
#pragma once

#include <array>
#include <span>

#include "m4face/fapu/result.h"
#include "m4face/fapu/tables.h"

namespace m4face::fapu {

// The five distance FAPUs in model units per FAPU (already divided by 1024) and the angle
// unit in radians (1e-5). A FAP value v of unit U moves its point by v * units.get(U).
struct Fapus {
  double irisd = 0;  // IRISD0 / 1024
  double es = 0;     // ES0 / 1024
  double ens = 0;    // ENS0 / 1024
  double mns = 0;    // MNS0 / 1024
  double mw = 0;     // MW0 / 1024
  double au = 1e-5;  // radians per AU

  double get(Unit u) const;  // 0 for kNone
};

// A feature-point position in model units, or nothing when the face lacks it.
struct Point3 {
  double x = 0, y = 0, z = 0;
};
using FeaturePointSet = std::array<std::optional<Point3>, kNumFeaturePoints>;

// Computes the FAPUs from the neutral face's feature points, by the standard's
// definitions (coordinate differences along the face's axes, MPEG-4 frame: y up, +x the
// face's left):
//   IRISD0 = 3.1.y - 3.3.y (mean with 3.2.y - 3.4.y when both eyes are present)
//   ES0    = 3.5.x - 3.6.x   ENS0 = 3.5.y - 9.15.y (mean of both eyes)
//   MNS0   = 9.15.y - 2.2.y  MW0  = 8.3.x - 8.4.x
// Errors (kMissing) name the missing feature point and the FAPU that needs it; a
// non-positive distance is kInvalid (usually a wrong axis convention).
Result<Fapus> compute_fapus(const FeaturePointSet& points);

}  // namespace m4face::fapu
