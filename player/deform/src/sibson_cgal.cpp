// The project's only CGAL translation unit (it costs ~12 s and ~0.8 GiB to compile).
// CGAL 5.5 builds the Delaunay triangulation of the sites and finds each query's conflict
// cavity; the Sibson volumes are summed here (sibson_volumes: CGAL's own
// sibson_natural_neighbor_coordinates_3, in the header but not in its manual, sums them in
// the order of its cells' addresses, which changes from run to run). Exact predicates with
// inexact constructions: the exact kernel is ~500 times slower.
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <array>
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

bool lexicographically_less(const K::Point_3& a, const K::Point_3& b) {
  return a.x() < b.x() || (a.x() == b.x() && (a.y() < b.y() || (a.y() == b.y() && a.z() < b.z())));
}

// The circumcentre of four points taken in lexicographic order: CGAL's construction works
// relative to its first argument, so the order they come in changes its last bits.
K::Point_3 circumcenter_of(std::array<K::Point_3, 4> p) {
  std::sort(p.begin(), p.end(), lexicographically_less);
  return CGAL::circumcenter(p[0], p[1], p[2], p[3]);
}

K::Point_3 cell_circumcenter(const Delaunay::Cell_handle& c) {
  return circumcenter_of(
      {c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point(), c->vertex(3)->point()});
}

// The circumcentre of facet (c, i)'s three points and q.
K::Point_3 facet_circumcenter(const Delaunay::Cell_handle& c, int i, const K::Point_3& q) {
  return circumcenter_of({c->vertex((i + 1) & 3)->point(), c->vertex((i + 2) & 3)->point(),
                          c->vertex((i + 3) & 3)->point(), q});
}

// A cell's vertices' ranks (the infinite vertex -1), sorted: the same cell has the same key
// in every run, wherever CGAL put it in memory.
std::array<int, 4> cell_key(const Delaunay& dt, const Delaunay::Cell_handle& c) {
  std::array<int, 4> key;
  for (int k = 0; k < 4; ++k) key[k] = dt.is_infinite(c->vertex(k)) ? -1 : c->vertex(k)->info();
  std::sort(key.begin(), key.end());
  return key;
}

// Work space of sibson_volumes, reused from query to query.
struct Scratch {
  std::vector<Delaunay::Cell_handle> found;
  std::vector<std::pair<std::array<int, 4>, Delaunay::Cell_handle>> cells;  // canonical order
  std::vector<Delaunay::Cell_handle> member;  // by address: only looked up, never walked
};

// Q's natural neighbours (vertex rank, unnormalised Sibson volume), in rank order, as CGAL
// 5.5's sibson_natural_neighbor_coordinates_3 (natural_neighbor_coordinates_3.h) computes
// them, with the same decomposition of the stolen Voronoi volumes, but summed in an order
// that depends on the geometry alone. CGAL walks its conflict cells in a std::set ordered by
// their addresses and sums per vertex in that order, so its volumes changed in the last
// bits from run to run (and the coefficient files with them). Here the cells are walked
// in the order of their vertices' ranks, each cell's facets in the order of the rank of the
// vertex they face, and every circumcentre is built from its points in lexicographic
// order. False when Q lies outside the convex hull.
bool sibson_volumes(const Delaunay& dt, const K::Point_3& q, Delaunay::Cell_handle& start,
                    Scratch& scratch, std::vector<std::pair<int, double>>& out) {
  out.clear();
  Delaunay::Locate_type lt;
  int li = 0, lj = 0;
  const Delaunay::Cell_handle c = dt.locate(q, lt, li, lj, start);
  start = c;
  if (lt == Delaunay::VERTEX) {
    out.emplace_back(c->vertex(li)->info(), 1.0);
    return true;
  }
  if (dt.is_infinite(c)) return false;
  scratch.found.clear();
  dt.find_conflicts(q, c, CGAL::Emptyset_iterator(), std::back_inserter(scratch.found));
  scratch.cells.clear();
  scratch.member.clear();
  for (const Delaunay::Cell_handle& cell : scratch.found) {
    if (dt.is_infinite(cell)) return false;
    scratch.cells.emplace_back(cell_key(dt, cell), cell);
    scratch.member.push_back(cell);
  }
  std::sort(scratch.cells.begin(), scratch.cells.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::sort(scratch.member.begin(), scratch.member.end());
  const auto in_conflict = [&](const Delaunay::Cell_handle& cell) {
    return std::binary_search(scratch.member.begin(), scratch.member.end(), cell);
  };
  const auto add = [&](int rank, double volume) {
    for (auto& entry : out) {
      if (entry.first == rank) {
        entry.second += volume;
        return;
      }
    }
    out.emplace_back(rank, volume);
  };
  const K::Compute_volume_3 vol = dt.geom_traits().compute_volume_3_object();
  for (const auto& [key, cc1] : scratch.cells) {
    const K::Point_3 c1 = cell_circumcenter(cc1);
    int facets[4] = {0, 1, 2, 3};
    std::sort(facets, facets + 4,
              [&](int a, int b) { return cc1->vertex(a)->info() < cc1->vertex(b)->info(); });
    for (const int i : facets) {
      const Delaunay::Cell_handle cc2 = cc1->neighbor(i);
      if (!in_conflict(cc2)) {
        // A facet of the cavity's boundary.
        const K::Point_3 c_1 = facet_circumcenter(cc1, i, q);
        for (int j = 1; j < 4; ++j) {
          const Delaunay::Vertex_handle vp = cc1->vertex((i + j) & 3);
          const Delaunay::Vertex_handle vr =
              cc1->vertex(Delaunay::next_around_edge(i, (i + j) & 3));
          // Turn around the oriented edge vr vp to the last cell in conflict.
          Delaunay::Cell_handle cc3 = cc1;
          int num_next = Delaunay::next_around_edge((i + j) & 3, i);
          Delaunay::Cell_handle next = cc3->neighbor(num_next);
          while (in_conflict(next)) {
            cc3 = next;
            num_next = Delaunay::next_around_edge(cc3->index(vr), cc3->index(vp));
            next = cc3->neighbor(num_next);
          }
          if (dt.is_infinite(cc3)) return false;
          const K::Point_3 c3 = cell_circumcenter(cc3);
          const K::Point_3 c_3 = facet_circumcenter(cc3, num_next, q);
          const K::Point_3 mid_pq = CGAL::midpoint(vp->point(), q);
          const K::Point_3 mid_pr = CGAL::midpoint(vp->point(), vr->point());
          double volume = vol(c_1, c1, mid_pr, mid_pq);
          volume -= vol(c_1, c_3, mid_pr, mid_pq);
          volume += vol(c3, c_3, mid_pr, mid_pq);
          add(vp->info(), volume);
        }
      } else {
        // A facet inside the cavity.
        const K::Point_3 c2 = cell_circumcenter(cc2);
        for (int j = 1; j < 4; ++j) {
          const Delaunay::Vertex_handle vp = cc1->vertex((i + j) & 3);
          const Delaunay::Vertex_handle vr =
              cc1->vertex(Delaunay::next_around_edge(i, (i + j) & 3));
          const K::Point_3 mid_pq = CGAL::midpoint(vp->point(), q);
          const K::Point_3 mid_pr = CGAL::midpoint(vp->point(), vr->point());
          add(vp->info(), vol(c2, c1, mid_pr, mid_pq));
        }
      }
    }
  }
  std::sort(out.begin(), out.end());
  return true;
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
  // Each Delaunay vertex stands for a group of coincident sites.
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
  // Then a vertex's info is its rank in the lexicographic order of the points: every sum
  // below runs in rank order, so the result depends on the sites' positions alone, not on
  // their order or on where CGAL keeps its vertices.
  std::vector<Delaunay::Vertex_handle> vertices;
  vertices.reserve(groups.size());
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v)
    vertices.push_back(v);
  std::sort(vertices.begin(), vertices.end(), [](const auto& a, const auto& b) {
    return lexicographically_less(a->point(), b->point());
  });
  std::vector<std::vector<uint32_t>> members(vertices.size());
  std::vector<K::Point_3> points(vertices.size());
  for (size_t r = 0; r < vertices.size(); ++r) {
    members[r] = std::move(groups[static_cast<size_t>(vertices[r]->info())]);
    points[r] = vertices[r]->point();
  }
  for (size_t r = 0; r < vertices.size(); ++r) vertices[r]->info() = static_cast<int>(r);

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
  std::vector<std::pair<int, double>> coords, best;
  std::vector<std::pair<uint32_t, double>> row;
  Scratch scratch;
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
      if (!sibson_volumes(dt, point, start, scratch, coords)) continue;
      double norm = 0;
      for (const auto& entry : coords) norm += entry.second;
      if (!(norm > 0)) continue;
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
        const K::Point_3& s = points[static_cast<size_t>(entry.first)];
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
    // The row in the order of the sites.
    row.clear();
    for (const auto& [rank, weight] : best) {
      const auto& group = members[static_cast<size_t>(rank)];
      const double share = weight / static_cast<double>(group.size());
      for (uint32_t s : group) row.emplace_back(s, share);
    }
    std::sort(row.begin(), row.end());
    for (const auto& [s, w] : row) {
      out.indices.push_back(s);
      out.weights.push_back(w);
    }
    out.offsets.push_back(static_cast<uint32_t>(out.indices.size()));
  }
  return {};
}

}  // namespace m4face::deform
