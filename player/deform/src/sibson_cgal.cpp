// The project's only CGAL translation unit (it costs ~12 s and ~0.8 GiB to compile).
// CGAL 5.5's 3D natural-neighbour coordinates are in the header but not in its manual:
// sibson_natural_neighbor_coordinates_3 writes unnormalised (vertex, weight) pairs and
// returns false when the query lies outside the convex hull. Exact predicates with
// inexact constructions: the exact kernel is ~500 times slower.
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/natural_neighbor_coordinates_3.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "sibson.h"

namespace m4face::deform {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<int, K>;
using Cb = CGAL::Delaunay_triangulation_cell_base_3<K>;  // needed for circumcenter()
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, Tds>;

bool finite3(const double* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

}  // namespace

Status sibson_coordinates(std::span<const double> sites, std::span<const double> queries,
                          SparseRows& out) {
  out.clear();
  const size_t ns = sites.size() / 3;
  if (ns < 4) {
    return make_error(ErrorKind::kInvalid,
                      "Sibson coordinates need at least 4 sites, got " + std::to_string(ns));
  }
  // Each Delaunay vertex gets the number of its group of coincident sites.
  Delaunay dt;
  std::vector<std::vector<uint32_t>> groups;
  Delaunay::Cell_handle hint;
  for (size_t s = 0; s < ns; ++s) {
    const double* p = &sites[3 * s];
    if (!finite3(p)) {
      return make_error(ErrorKind::kInvalid, "site " + std::to_string(s) + " is not finite");
    }
    const size_t before = dt.number_of_vertices();
    Delaunay::Vertex_handle v = dt.insert(K::Point_3(p[0], p[1], p[2]), hint);
    hint = v->cell();
    if (dt.number_of_vertices() > before) {
      v->info() = static_cast<int>(groups.size());
      groups.emplace_back();
    }
    groups[static_cast<size_t>(v->info())].push_back(static_cast<uint32_t>(s));
  }
  if (dt.dimension() != 3) {
    return make_error(ErrorKind::kInvalid, "the sites are coplanar, collinear or coincident");
  }

  // Degenerate configurations (the query on a Voronoi face of cospherical sites, common
  // on symmetric meshes) can make the inexact Voronoi volumes wrong; such a result fails
  // the linear precision check, and the query is retried nudged by a tiny amount.
  double scale = 0;
  for (double x : sites) scale = std::max(scale, std::fabs(x));
  const double tolerance = 1e-12 * std::max(scale, 1e-300);
  const size_t nq = queries.size() / 3;
  out.offsets.reserve(nq + 1);
  out.indices.reserve(nq * 12);
  out.weights.reserve(nq * 12);
  std::vector<std::pair<Delaunay::Vertex_handle, K::FT>> coords, best;
  Delaunay::Cell_handle start;
  for (size_t q = 0; q < nq; ++q) {
    const double* p = &queries[3 * q];
    if (!finite3(p)) {
      return make_error(ErrorKind::kInvalid, "query " + std::to_string(q) + " is not finite");
    }
    double best_error = std::numeric_limits<double>::infinity();
    for (int attempt = 0; attempt < 4 && best_error > tolerance; ++attempt) {
      // Nudges of 0, 1e-13, 1e-12, 1e-11 of the sites' extent, in a fixed odd direction.
      const double nudge = attempt == 0 ? 0 : scale * std::pow(10.0, attempt - 14);
      const K::Point_3 point(p[0] + 0.57 * nudge, p[1] + 0.71 * nudge, p[2] + 0.41 * nudge);
      start = dt.locate(point, start);
      coords.clear();
      K::FT norm = 0;
      const auto result = CGAL::sibson_natural_neighbor_coordinates_3(
          dt, point, std::back_inserter(coords), norm, start);
      if (!result.third || !(norm > 0)) continue;
      // CGAL lists the neighbours in an order that follows the addresses of its vertices
      // (which differ from process to process and thread to thread): in the order of the
      // sites instead, so that the sums below, the retries they decide and the rows'
      // order are the same in every run.
      std::sort(coords.begin(), coords.end(),
                [](const auto& a, const auto& b) { return a.first->info() < b.first->info(); });
      // Inexact constructions can leave weights of about -1e-17 on neighbours whose cell
      // barely touches the query's: clamp them and renormalise.
      double sum = 0;
      for (auto& entry : coords) {
        entry.second = std::max(0.0, entry.second / norm);
        sum += entry.second;
      }
      if (!(sum > 0)) continue;
      double r[3] = {0, 0, 0};
      for (auto& entry : coords) {
        entry.second /= sum;
        const K::Point_3& s = entry.first->point();
        r[0] += entry.second * s.x();
        r[1] += entry.second * s.y();
        r[2] += entry.second * s.z();
      }
      const double error = std::hypot(r[0] - p[0], r[1] - p[1], r[2] - p[2]);
      if (error < best_error) {
        best_error = error;
        best.swap(coords);
      }
    }
    if (!std::isfinite(best_error)) {
      return make_error(ErrorKind::kInvalid, "query " + std::to_string(q) +
                                                 " lies outside the convex hull of the sites");
    }
    for (const auto& [vertex, weight] : best) {
      const auto& members = groups[static_cast<size_t>(vertex->info())];
      const double share = weight / static_cast<double>(members.size());
      for (uint32_t s : members) {
        out.indices.push_back(s);
        out.weights.push_back(share);
      }
    }
    out.offsets.push_back(static_cast<uint32_t>(out.indices.size()));
  }
  return {};
}

}  // namespace m4face::deform
