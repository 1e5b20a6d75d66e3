// The coefficient cache: every region's DFFD coefficients in one binary file, keyed by a
// hash of the face geometry, its regions and the control-point design, so that a large
// face opens fast the second time.
//
// File layout (host byte order; the key covers the layout version): "M4FDFFD1", u64 key,
// u32 region count, then per region: u32 region, and for the vertex rows and the passive
// rows: u32 rows, u32 entries, u32 offsets[rows + 1], u32 indices[entries], f64
// weights[entries]; finally u64 FNV-1a of every byte before it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "m4face/deform/control_points.h"
#include "region_plan.h"

namespace m4face::deform {

// FNV-1a 64, the hash of every cache key and file checksum here and in correctives.cpp:
// start from kFnvOffset, then fnv() over bytes and fnv_value() over plain values.
inline constexpr uint64_t kFnvOffset = 14695981039346656037ull;
inline constexpr uint64_t kFnvPrime = 1099511628211ull;
inline void fnv(uint64_t& h, const void* data, size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= kFnvPrime;
  }
}
template <class T>
void fnv_value(uint64_t& h, const T& v) {
  fnv(h, &v, sizeof v);
}

struct RegionCoefficients {
  SparseRows vertex_rows;   // one row per RegionPlan::vertices entry
  SparseRows passive_rows;  // one row per RegionPlan::outgoing entry
};

// FNV-1a 64 over the positions, triangles, regions, the design and `global`.
uint64_t coefficient_key(const face::FaceModel& face, const ControlPointDesign& design,
                         bool global);

// "<dir>/m4face-deform-<key as 16 hex digits>.bin".
std::string cache_path(const std::string& dir, uint64_t key);

// Writes `bytes` to `path` atomically (a temporary file in the same folder, then rename),
// creating the folder; kIo on failure ("cannot write <what>").
Status write_atomically(const std::string& path, std::span<const uint8_t> bytes,
                        const std::string& what);

// Writes atomically (temporary file in the same folder, then rename). kIo on failure.
Status save_coefficients(const std::string& path, uint64_t key, std::span<const RegionPlan> plans,
                         std::span<const RegionCoefficients> coefficients);

// The largest cache file read (coefficients or corrective shapes): the default head's
// coefficient file is ~0.4 MB and a 100k-vertex face's some tens of MB.
inline constexpr uint64_t kMaxCacheFileBytes = uint64_t{1} << 30;

// The bytes of a cache file: kIo when `path` is missing, is not a regular file (a FIFO or
// a device put in the cache folder is refused before it is opened, so it cannot block or
// stream without end) or cannot be read; kLimitExceeded when it is larger than max_bytes,
// before a byte is read. Callers treat every error as "recompute".
Result<std::vector<uint8_t>> read_cache_file(const std::string& path,
                                             uint64_t max_bytes = kMaxCacheFileBytes);

// Reads and verifies a cache file against the plans: magic, key, checksum, row counts,
// monotonic offsets, column indices within the region's moving sites, finite weights.
// Safe on untrusted bytes; any mismatch is an error (the caller recomputes).
Result<std::vector<RegionCoefficients>> load_coefficients(const std::string& path, uint64_t key,
                                                          std::span<const RegionPlan> plans,
                                                          const ControlPointDesign& design);
// The same check on bytes in memory (the fuzz target's entry point).
Result<std::vector<RegionCoefficients>> parse_coefficients(std::span<const uint8_t> bytes,
                                                           uint64_t key,
                                                           std::span<const RegionPlan> plans,
                                                           const ControlPointDesign& design);

}  // namespace m4face::deform
