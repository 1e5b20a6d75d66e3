// Which control points and vertices take part in each region's weighted DFFD, in which
// order the regions are evaluated, and their Sibson-based coefficients. Load-time code.
#pragma once

#include <span>
#include <vector>

#include "geometry.h"
#include "m4face/deform/control_points.h"
#include "sibson.h"

namespace m4face::deform {

// Box corner weight w in the weighted DFFD (the 8 fixed box points).
inline constexpr double kBoxWeight = 1.0;

struct RegionPlan {
  face::Region region = face::Region::kCount;  // kCount: the global DFFD
  std::vector<uint32_t> vertices;              // global vertex indices, ascending
  std::vector<uint32_t> sites;                 // design indices of the points controlling it
  std::vector<uint32_t> outgoing;              // design indices of the passive points it drives
  Vec3 box_lo{}, box_hi{};                     // the 8 fixed box points (enclosing, enlarged)
  double size = 0;                             // diagonal of the region's vertex bounding box
};

// Regions with something to move, drivers before the regions they drive (a fixed order
// computed once; ties in enum order). Checks the design against the face. Errors
// (kInvalid, item = the point's name): a point outside a deformable region, a bad vertex,
// weight or position, a passive point without a driver, a dependent point whose keys are
// not active, or passive points driving regions in a cycle.
Result<std::vector<RegionPlan>> plan_regions(const face::FaceModel& face,
                                             const ControlPointDesign& design, bool global);

// Grows [lo, hi] to contain `points` (#P by 3).
void enclose(std::span<const double> points, Vec3& lo, Vec3& hi);
// Enlarges [lo, hi] by 10% of its diagonal (plus a relative epsilon) on every side.
void enlarge_box(Vec3& lo, Vec3& hi);

// The Sibson sites of a region: its sites at `cp_positions` (#C by 3, design-indexed),
// then the 8 corners of the box [lo, hi], each pushed outwards by its own small amount.
std::vector<double> sibson_sites(const RegionPlan& plan, std::span<const double> cp_positions,
                                 const Vec3& lo, const Vec3& hi);

// Weighted DFFD coefficients of `queries` (#Q by 3): row q holds
// c_k = w_k u_k / sum_j w_j u_j over the region's sites and box corners (Sibson u_k), with
// columns the design indices; box and border columns (never moving) are dropped.
Status region_coefficients(const RegionPlan& plan, const ControlPointDesign& design,
                           std::span<const double> cp_positions, std::span<const double> queries,
                           const Vec3& lo, const Vec3& hi, SparseRows& out);

}  // namespace m4face::deform
