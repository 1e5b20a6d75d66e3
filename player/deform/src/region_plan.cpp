#include "region_plan.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "design_internal.h"

namespace m4face::deform {
namespace {

Error point_error(const ControlPoint& cp, const std::string& message) {
  Location where;
  where.item = cp.name;
  return make_error(ErrorKind::kInvalid, "control point " + cp.name + ": " + message,
                    std::move(where));
}

bool finite_position(const ControlPoint& cp) {
  return std::isfinite(cp.position[0]) && std::isfinite(cp.position[1]) &&
         std::isfinite(cp.position[2]);
}

Status check_design(const face::FaceModel& face, const ControlPointDesign& design) {
  const size_t nc = design.points.size();
  for (const ControlPoint& cp : design.points) {
    if (!is_dffd_region(cp.region)) return point_error(cp, "its region is not deformable");
    if (cp.vertex < -1 ||
        (cp.vertex >= 0 && static_cast<size_t>(cp.vertex) >= face.vertex_count())) {
      return point_error(cp, "vertex " + std::to_string(cp.vertex) + " is not in the face");
    }
    if (!finite_position(cp)) return point_error(cp, "its position is not finite");
    if (!(cp.weight > 0) || !std::isfinite(cp.weight))
      return point_error(cp, "its weight must be > 0");
    if (cp.role == CpRole::kPassive && (!is_dffd_region(cp.driver) || cp.driver == cp.region)) {
      return point_error(cp, "a passive point needs a deformable driver region other than its own");
    }
    if (cp.role == CpRole::kDependent) {
      double sum = 0;
      int keys = 0;
      for (size_t j = 0; j < 4; ++j) {
        const int32_t k = cp.bezier_keys[j];
        if (k < 0) continue;
        if (static_cast<size_t>(k) >= nc ||
            design.points[static_cast<size_t>(k)].role != CpRole::kActive) {
          return point_error(cp, "its Bezier keys must be active points");
        }
        if (!std::isfinite(cp.bezier_weights[j]))
          return point_error(cp, "its Bezier weights are not finite");
        sum += cp.bezier_weights[j];
        ++keys;
      }
      if (keys == 0 || std::fabs(sum - 1) > 1e-9) {
        return point_error(cp, "its Bezier weights must sum to 1 over at least one key");
      }
    }
  }
  return {};
}

}  // namespace

void enclose(std::span<const double> points, Vec3& lo, Vec3& hi) {
  for (size_t i = 0; i + 2 < points.size(); i += 3) {
    for (size_t k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], points[i + k]);
      hi[k] = std::max(hi[k], points[i + k]);
    }
  }
}

void enlarge_box(Vec3& lo, Vec3& hi) {
  const double d = norm(hi - lo);
  const double scale = std::max({std::fabs(lo[0]), std::fabs(lo[1]), std::fabs(lo[2]),
                                 std::fabs(hi[0]), std::fabs(hi[1]), std::fabs(hi[2]), 1e-3});
  const double margin = 0.1 * d + 1e-3 * scale;
  for (size_t k = 0; k < 3; ++k) {
    lo[k] -= margin;
    hi[k] += margin;
  }
}

Result<std::vector<RegionPlan>> plan_regions(const face::FaceModel& face,
                                             const ControlPointDesign& design, bool global) {
  if (Status s = check_design(face, design); !s) return s.error();
  const size_t nc = design.points.size();
  std::vector<RegionPlan> all(global ? 1 : static_cast<size_t>(face::kNumRegions));
  for (size_t r = 0; r < all.size(); ++r) {
    all[r].region = global ? face::Region::kCount : static_cast<face::Region>(r);
  }
  auto slot = [&](face::Region r) -> RegionPlan& {
    return global ? all[0] : all[static_cast<size_t>(r)];
  };
  for (size_t v = 0; v < face.vertex_count(); ++v) {
    if (is_dffd_region(face.vertex_region[v])) {
      slot(face.vertex_region[v]).vertices.push_back(static_cast<uint32_t>(v));
    }
  }
  for (size_t c = 0; c < nc; ++c) {
    const ControlPoint& cp = design.points[c];
    if (global && cp.role == CpRole::kPassive) continue;
    slot(cp.region).sites.push_back(static_cast<uint32_t>(c));
    if (!global && cp.role == CpRole::kPassive)
      slot(cp.driver).outgoing.push_back(static_cast<uint32_t>(c));
  }

  // Kahn's algorithm on driver -> driven edges; the lowest-numbered ready region first.
  const size_t nr = all.size();
  std::vector<int> indegree(nr, 0);
  for (size_t c = 0; c < nc && !global; ++c) {
    if (design.points[c].role == CpRole::kPassive)
      ++indegree[static_cast<size_t>(design.points[c].region)];
  }
  std::vector<uint8_t> done(nr, 0);
  std::vector<RegionPlan> order;
  for (size_t step = 0; step < nr; ++step) {
    size_t r = 0;
    while (r < nr && (done[r] || indegree[r] > 0)) ++r;
    if (r == nr) {
      for (const ControlPoint& cp : design.points) {
        if (cp.role == CpRole::kPassive && !done[static_cast<size_t>(cp.region)]) {
          return point_error(cp, "passive points drive regions in a cycle");
        }
      }
      return make_error(ErrorKind::kInvalid, "passive points drive regions in a cycle");
    }
    done[r] = 1;
    for (uint32_t c : all[r].outgoing) --indegree[static_cast<size_t>(design.points[c].region)];
    RegionPlan& plan = all[r];
    const bool moves = std::any_of(plan.sites.begin(), plan.sites.end(), [&](uint32_t c) {
      return design.points[c].role != CpRole::kBorder;
    });
    if (!moves || (plan.vertices.empty() && plan.outgoing.empty())) continue;
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (uint32_t v : plan.vertices) {
      const Vec3 p{face.positions[3 * v], face.positions[3 * v + 1], face.positions[3 * v + 2]};
      enclose(p, lo, hi);
    }
    if (!plan.vertices.empty()) plan.size = norm(hi - lo);
    for (uint32_t c : plan.sites) enclose(design.points[c].position, lo, hi);
    for (uint32_t c : plan.outgoing) enclose(design.points[c].position, lo, hi);
    if (plan.vertices.empty()) plan.size = norm(hi - lo);
    enlarge_box(lo, hi);
    plan.box_lo = lo;
    plan.box_hi = hi;
    order.push_back(std::move(plan));
  }
  return order;
}

std::vector<double> sibson_sites(const RegionPlan& plan, std::span<const double> cp_positions,
                                 const Vec3& lo, const Vec3& hi) {
  std::vector<double> sites;
  sites.reserve(3 * (plan.sites.size() + 8));
  for (uint32_t c : plan.sites)
    sites.insert(sites.end(), &cp_positions[3 * c], &cp_positions[3 * c] + 3);
  // Each corner is pushed outwards by its own small amount (up to 2% of the diagonal): a
  // perfect box's 8 cospherical corners, together with a symmetric face, make degenerate
  // Voronoi diagrams on which the inexact Sibson volumes lose precision.
  const double d = norm(hi - lo);
  for (int corner = 0; corner < 8; ++corner) {
    for (int k = 0; k < 3; ++k) {
      const bool high = (corner >> k) & 1;
      const double jitter = 0.02 * d * static_cast<double>((corner * 5 + k * 3) % 7 + 1) / 7;
      sites.push_back(high ? hi[static_cast<size_t>(k)] + jitter
                           : lo[static_cast<size_t>(k)] - jitter);
    }
  }
  return sites;
}

Status region_coefficients(const RegionPlan& plan, const ControlPointDesign& design,
                           std::span<const double> cp_positions, std::span<const double> queries,
                           const Vec3& lo, const Vec3& hi, SparseRows& out) {
  const std::vector<double> sites = sibson_sites(plan, cp_positions, lo, hi);
  SparseRows u;
  if (Status s = sibson_coordinates(sites, queries, u); !s) return s;
  const size_t ns = plan.sites.size();
  out.clear();
  out.offsets.reserve(u.offsets.size());
  for (size_t q = 0; q < u.rows(); ++q) {
    double denom = 0;
    for (uint32_t e = u.offsets[q]; e < u.offsets[q + 1]; ++e) {
      const uint32_t s = u.indices[e];
      denom += (s < ns ? design.points[plan.sites[s]].weight : kBoxWeight) * u.weights[e];
    }
    for (uint32_t e = u.offsets[q]; e < u.offsets[q + 1]; ++e) {
      const uint32_t s = u.indices[e];
      if (s >= ns) continue;
      const ControlPoint& cp = design.points[plan.sites[s]];
      if (cp.role == CpRole::kBorder) continue;
      out.indices.push_back(plan.sites[s]);
      out.weights.push_back(cp.weight * u.weights[e] / denom);
    }
    out.offsets.push_back(static_cast<uint32_t>(out.indices.size()));
  }
  return {};
}

}  // namespace m4face::deform
