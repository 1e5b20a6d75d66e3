// build_topology: one-rings, corners, edges and vertex flags of a triangle list
// (topology.h has the layout).
#include "m4face/face/topology.h"

#include <algorithm>
#include <numeric>

namespace m4face::face {
namespace {

// Union-find over a vertex's ring (local indices), for counting its fans.
uint32_t find_root(std::vector<uint32_t>& parent, uint32_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

uint64_t hash_triangles(std::span<const uint32_t> triangles, size_t vertex_count) {
  uint64_t h = 1469598103934665603ull;
  const auto mix = [&h](uint64_t x) {
    for (int i = 0; i < 8; ++i) {
      h ^= (x >> (8 * i)) & 0xff;
      h *= 1099511628211ull;
    }
  };
  mix(vertex_count);
  mix(triangles.size());
  // Each index mixed as 8 bytes, the high 4 of them zero: FNV-1a's step for a zero byte
  // is a multiply by the prime alone, so those four are one multiply by its 4th power
  // (mod 2^64: the same hash, 5 multiplies an index instead of 8).
  constexpr uint64_t prime4 =
      1099511628211ull * 1099511628211ull * 1099511628211ull * 1099511628211ull;
  for (uint32_t i : triangles) {
    for (int k = 0; k < 4; ++k) {
      h ^= (i >> (8 * k)) & 0xff;
      h *= 1099511628211ull;
    }
    h *= prime4;
  }
  return h;
}

bool Topology::describes(std::span<const uint32_t> triangles, size_t nv) const {
  return nv == vertex_count && triangles.size() == 3 * size_t{triangle_count} &&
         ring_offsets.size() == nv + 1 && hash_triangles(triangles, nv) == triangles_hash;
}

Topology build_topology(std::span<const uint32_t> triangles, size_t vertex_count) {
  Topology t;
  const size_t nv = vertex_count, nc = triangles.size() - triangles.size() % 3;
  t.vertex_count = static_cast<uint32_t>(nv);
  t.triangle_count = static_cast<uint32_t>(nc / 3);
  t.triangles_hash = hash_triangles(triangles.first(nc), nv);

  // A triangle with an index out of range is left out (see topology.h).
  std::vector<uint8_t> bad;
  for (size_t c = 0; c < nc; ++c) {
    if (triangles[c] < nv) continue;
    if (bad.empty()) bad.assign(nc / 3, 0);
    bad[c / 3] = 1;
  }
  const auto skip = [&bad](size_t c) { return !bad.empty() && bad[c / 3]; };

  // Corners, by a counting sort on the vertex (stable: ascending corner numbers).
  t.corner_offsets.assign(nv + 1, 0);
  for (size_t c = 0; c < nc; ++c)
    if (!skip(c)) ++t.corner_offsets[triangles[c] + 1];
  for (size_t v = 0; v < nv; ++v) t.corner_offsets[v + 1] += t.corner_offsets[v];
  t.corners.resize(t.corner_offsets[nv]);
  {
    std::vector<uint32_t> fill(t.corner_offsets.begin(), t.corner_offsets.end() - 1);
    for (size_t c = 0; c < nc; ++c)
      if (!skip(c)) t.corners[fill[triangles[c]]++] = static_cast<uint32_t>(c);
  }

  // Edges: every triangle side between two different vertices, bucketed by its lower
  // vertex (a counting sort) as (high << 1 | runs low -> high); each bucket, a few entries,
  // sorted. Equal highs in a bucket are sides on one edge, and the edges come out in
  // (low, high) order: what sorting all the keys (low << 32 | high) would give, without
  // the sort of 3 #T keys, which was a third of a default head's load.
  std::vector<uint32_t> side_offsets(nv + 1, 0);
  for (size_t c = 0; c < nc; ++c) {
    const uint32_t a = triangles[c], b = triangles[c - c % 3 + (c + 1) % 3];
    if (a == b || skip(c)) continue;
    ++side_offsets[std::min(a, b) + 1];
  }
  for (size_t v = 0; v < nv; ++v) side_offsets[v + 1] += side_offsets[v];
  std::vector<uint64_t> sides(side_offsets[nv]);
  {
    std::vector<uint32_t> fill(side_offsets.begin(), side_offsets.end() - 1);
    for (size_t c = 0; c < nc; ++c) {
      const uint32_t a = triangles[c], b = triangles[c - c % 3 + (c + 1) % 3];
      if (a == b || skip(c)) continue;
      sides[fill[std::min(a, b)]++] = uint64_t{std::max(a, b)} << 1 | (a < b ? 1u : 0u);
    }
  }
  t.edges.reserve(sides.size());
  t.edge_uses.reserve(sides.size() / 2 + 1);
  t.edge_forward.reserve(sides.size() / 2 + 1);
  for (size_t lo = 0; lo < nv; ++lo) {
    const auto first = sides.begin() + side_offsets[lo],
               last = sides.begin() + side_offsets[lo + 1];
    // A bucket holds the sides from one vertex to higher ones: about 6, where an insertion
    // sort is quickest; a fan's centre can have many (std::sort, not quadratic).
    if (last - first > 32) {
      std::sort(first, last);
    } else {
      for (auto i = first; i != last; ++i)
        for (auto j = i; j != first && *(j - 1) > *j; --j) std::iter_swap(j - 1, j);
    }
    for (auto i = first; i != last;) {
      const uint64_t high = *i >> 1;
      uint32_t uses = 0, forward = 0;
      for (; i != last && (*i >> 1) == high; ++i) {
        ++uses;
        forward += static_cast<uint32_t>(*i & 1);
      }
      t.edges.push_back(static_cast<uint32_t>(lo));
      t.edges.push_back(static_cast<uint32_t>(high));
      t.edge_uses.push_back(uses);
      t.edge_forward.push_back(forward);
    }
  }

  // One-rings from the edges. In edge order, a vertex v first meets the edges (x, v) with
  // x < v ascending, then (v, x) with x > v ascending: each row fills in ascending order.
  t.ring_offsets.assign(nv + 1, 0);
  for (size_t e = 0; e < t.edge_uses.size(); ++e) {
    ++t.ring_offsets[t.edges[2 * e] + 1];
    ++t.ring_offsets[t.edges[2 * e + 1] + 1];
  }
  for (size_t v = 0; v < nv; ++v) t.ring_offsets[v + 1] += t.ring_offsets[v];
  t.ring.resize(t.ring_offsets[nv]);
  {
    std::vector<uint32_t> fill(t.ring_offsets.begin(), t.ring_offsets.end() - 1);
    for (size_t e = 0; e < t.edge_uses.size(); ++e) {
      const uint32_t a = t.edges[2 * e], b = t.edges[2 * e + 1];
      t.ring[fill[a]++] = b;
      t.ring[fill[b]++] = a;
    }
  }

  // Flags: isolated, boundary and non-manifold edges, then the fans around each vertex
  // (the sides opposite it, joined over its ring: one component for a manifold vertex).
  t.vertex_flags.assign(nv, 0);
  for (size_t v = 0; v < nv; ++v)
    if (t.corner_offsets[v] == t.corner_offsets[v + 1]) t.vertex_flags[v] |= Topology::kIsolated;
  for (size_t e = 0; e < t.edge_uses.size(); ++e) {
    const uint8_t flag = t.edge_uses[e] == 1  ? Topology::kBoundary
                         : t.edge_uses[e] > 2 ? Topology::kNonManifold
                                              : 0;
    t.vertex_flags[t.edges[2 * e]] |= flag;
    t.vertex_flags[t.edges[2 * e + 1]] |= flag;
  }
  std::vector<uint32_t> parent;
  for (uint32_t v = 0; v < nv; ++v) {
    const std::span<const uint32_t> ring = t.one_ring(v);
    if (ring.empty()) continue;
    parent.resize(ring.size());
    std::iota(parent.begin(), parent.end(), 0u);
    const auto local = [&](uint32_t w) {
      return static_cast<uint32_t>(std::lower_bound(ring.begin(), ring.end(), w) - ring.begin());
    };
    size_t fans = ring.size();
    for (uint32_t c : t.vertex_corners(v)) {
      const size_t base = c - c % 3;
      const uint32_t b = triangles[base + (c + 1) % 3], d = triangles[base + (c + 2) % 3];
      if (b == v || d == v || b == d) continue;  // degenerate: no side opposite v
      const uint32_t rb = find_root(parent, local(b)), rd = find_root(parent, local(d));
      if (rb != rd) {
        parent[rb] = rd;
        --fans;
      }
    }
    if (fans > 1) t.vertex_flags[v] |= Topology::kNonManifold;
  }
  return t;
}

}  // namespace m4face::face
