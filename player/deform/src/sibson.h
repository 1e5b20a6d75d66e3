// Sibson (natural-neighbour) coordinates of query points with respect to a set of sites,
// computed with CGAL (the only place CGAL is included: sibson_cgal.cpp). Load-time code:
// it allocates, and its callers store the result as compressed sparse rows.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "m4face/fapu/result.h"

namespace m4face::deform {

// Compressed sparse rows: row r holds the entries [offsets[r], offsets[r + 1]) of
// `indices` (column numbers) and `weights`. offsets has #rows + 1 entries.
struct SparseRows {
  std::vector<uint32_t> offsets{0};
  std::vector<uint32_t> indices;
  std::vector<double> weights;

  size_t rows() const { return offsets.size() - 1; }
  void clear() {
    offsets.assign(1, 0);
    indices.clear();
    weights.clear();
  }
};

// Row q of `out` holds the normalised Sibson coordinates u_k >= 0 (sum 1) of query q
// with respect to the sites, with columns the site indices. `sites` is #S by 3 and
// `queries` #Q by 3, in model units. Coincident sites share their coordinate equally.
// Errors (kInvalid): fewer than 4 sites or all sites coplanar; a query outside the
// convex hull of the sites (the caller encloses its queries in a box of sites) or not
// finite. Deterministic: the same sites (in any order) and queries give the same weights bit
// for bit, in every run and on every thread.
Status sibson_coordinates(std::span<const double> sites, std::span<const double> queries,
                          SparseRows& out);

}  // namespace m4face::deform
