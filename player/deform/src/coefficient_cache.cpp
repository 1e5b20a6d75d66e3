#include "coefficient_cache.h"

#include <unistd.h>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace m4face::deform {
namespace {

constexpr char kMagic[8] = {'M', '4', 'F', 'D', 'F', 'F', 'D', '1'};
// The coefficient computation's version, part of every cache key: bump it whenever the
// coefficients a face and design give change (a cache written before holds the old ones
// under the same key otherwise). 2: the regions' Sibson rows in the order of the sites
// (3cda999); before it, CGAL's neighbour order, whose sums differ in the last bits. 3: the
// Sibson volumes summed in an order of the geometry's own (sibson_cgal.cpp), the same bits
// in every run.
constexpr uint64_t kComputationVersion = 3;

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof v);
  }
  template <class T>
  void put_array(const std::vector<T>& v) {
    if (v.empty()) return;
    const auto* p = reinterpret_cast<const uint8_t*>(v.data());
    bytes.insert(bytes.end(), p, p + v.size() * sizeof(T));
  }
  std::vector<uint8_t> bytes;
};

class Reader {
 public:
  explicit Reader(std::span<const uint8_t> b) : b_(b) {}
  template <class T>
  bool get(T& v) {
    if (b_.size() - pos_ < sizeof v) return false;
    std::memcpy(&v, b_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return true;
  }
  template <class T>
  bool get_array(std::vector<T>& v, size_t n) {
    if ((b_.size() - pos_) / sizeof(T) < n) return false;
    v.resize(n);
    if (n > 0) std::memcpy(v.data(), b_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return true;
  }
  size_t pos() const { return pos_; }

 private:
  std::span<const uint8_t> b_;
  size_t pos_ = 0;
};

void put_rows(Writer& w, const SparseRows& r) {
  w.put(static_cast<uint32_t>(r.rows()));
  w.put(static_cast<uint32_t>(r.indices.size()));
  w.put_array(r.offsets);
  w.put_array(r.indices);
  w.put_array(r.weights);
}

Error bad(const std::string& what, size_t byte) {
  Location where;
  where.bit = static_cast<int64_t>(byte) * 8;
  return make_error(ErrorKind::kInvalid, "coefficient cache: " + what, std::move(where));
}

// Reads one row block and checks it: `rows` rows, columns among `allowed` (moving sites).
Status get_rows(Reader& r, uint32_t rows, const std::vector<uint8_t>& allowed, SparseRows& out) {
  uint32_t nrows = 0, nnz = 0;
  const size_t at = r.pos();
  if (!r.get(nrows) || !r.get(nnz)) return bad("truncated row header", at);
  if (nrows != rows) return bad("row count does not match the face", at);
  if (!r.get_array(out.offsets, size_t{nrows} + 1) || !r.get_array(out.indices, nnz) ||
      !r.get_array(out.weights, nnz)) {
    return bad("truncated rows", r.pos());
  }
  if (out.offsets[0] != 0 || out.offsets[nrows] != nnz) return bad("bad row offsets", at);
  for (uint32_t i = 0; i < nrows; ++i) {
    if (out.offsets[i] > out.offsets[i + 1]) return bad("row offsets decrease", at);
  }
  for (uint32_t e = 0; e < nnz; ++e) {
    if (out.indices[e] >= allowed.size() || !allowed[out.indices[e]])
      return bad("bad column index", at);
    if (!std::isfinite(out.weights[e])) return bad("weight is not finite", at);
  }
  return {};
}

}  // namespace

uint64_t coefficient_key(const face::FaceModel& face, const ControlPointDesign& design,
                         bool global) {
  uint64_t h = kFnvOffset;
  fnv(h, kMagic, sizeof kMagic);
  fnv_value(h, kComputationVersion);
  fnv_value(h, static_cast<uint8_t>(global));
  fnv_value(h, static_cast<uint64_t>(face.positions.size()));
  fnv(h, face.positions.data(), face.positions.size() * sizeof(float));
  fnv_value(h, static_cast<uint64_t>(face.triangles.size()));
  fnv(h, face.triangles.data(), face.triangles.size() * sizeof(uint32_t));
  fnv(h, face.vertex_region.data(), face.vertex_region.size() * sizeof(face::Region));
  fnv_value(h, static_cast<uint64_t>(design.points.size()));
  for (const ControlPoint& cp : design.points) {
    fnv_value(h, static_cast<uint64_t>(cp.name.size()));
    fnv(h, cp.name.data(), cp.name.size());
    fnv_value(h, cp.region);
    fnv_value(h, cp.role);
    fnv_value(h, cp.driver);
    fnv_value(h, cp.vertex);
    fnv(h, cp.position.data(), sizeof cp.position);
    fnv_value(h, cp.weight);
  }
  return h;
}

std::string cache_path(const std::string& dir, uint64_t key) {
  char name[64];
  std::snprintf(name, sizeof name, "m4face-deform-%016llx.bin",
                static_cast<unsigned long long>(key));
  return (std::filesystem::path(dir) / name).string();
}

Status write_atomically(const std::string& path, std::span<const uint8_t> bytes,
                        const std::string& what) {
  // The folder may not exist yet (a fresh user cache); a unique temporary name per
  // process and call, so that concurrent runs never write one file together.
  std::error_code dir_ec;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, dir_ec);
  static std::atomic<unsigned> counter{0};
  char suffix[48];
  std::snprintf(suffix, sizeof suffix, ".tmp-%ld-%u", static_cast<long>(getpid()), ++counter);
  const std::string tmp = path + suffix;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    if (!out.good()) {
      out.close();
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      Location where;
      where.file = path;
      return make_error(ErrorKind::kIo, "cannot write " + what, std::move(where));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    Location where;
    where.file = path;
    return make_error(ErrorKind::kIo, "cannot rename " + what + " into place", std::move(where));
  }
  return {};
}

Status save_coefficients(const std::string& path, uint64_t key, std::span<const RegionPlan> plans,
                         std::span<const RegionCoefficients> coefficients) {
  Writer w;
  w.bytes.insert(w.bytes.end(), kMagic, kMagic + sizeof kMagic);
  w.put(key);
  w.put(static_cast<uint32_t>(plans.size()));
  for (size_t i = 0; i < plans.size(); ++i) {
    w.put(static_cast<uint32_t>(plans[i].region));
    put_rows(w, coefficients[i].vertex_rows);
    put_rows(w, coefficients[i].passive_rows);
  }
  uint64_t h = kFnvOffset;
  fnv(h, w.bytes.data(), w.bytes.size());
  w.put(h);

  return write_atomically(path, w.bytes, "the coefficient cache");
}

Result<std::vector<RegionCoefficients>> parse_coefficients(std::span<const uint8_t> bytes,
                                                           uint64_t key,
                                                           std::span<const RegionPlan> plans,
                                                           const ControlPointDesign& design) {
  if (bytes.size() < sizeof kMagic + 8 + 4 + 8) return bad("file too short", bytes.size());
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) return bad("bad magic", 0);
  uint64_t stored = 0, h = kFnvOffset;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  fnv(h, bytes.data(), bytes.size() - 8);
  if (h != stored) return bad("checksum mismatch", bytes.size() - 8);
  Reader r(bytes.first(bytes.size() - 8));
  char magic[8];
  uint64_t file_key = 0;
  uint32_t nregions = 0;
  if (!r.get(magic) || !r.get(file_key) || !r.get(nregions)) return bad("truncated header", 0);
  if (file_key != key) return bad("key does not match the face and design", 8);
  if (nregions != plans.size()) return bad("region count does not match", 16);
  std::vector<RegionCoefficients> out(plans.size());
  std::vector<uint8_t> allowed(design.points.size(), 0);
  for (size_t i = 0; i < plans.size(); ++i) {
    uint32_t region = 0;
    if (!r.get(region)) return bad("truncated region", r.pos());
    if (region != static_cast<uint32_t>(plans[i].region))
      return bad("region does not match", r.pos() - 4);
    std::fill(allowed.begin(), allowed.end(), 0);
    for (uint32_t c : plans[i].sites) allowed[c] = design.points[c].role != CpRole::kBorder;
    if (Status s = get_rows(r, static_cast<uint32_t>(plans[i].vertices.size()), allowed,
                            out[i].vertex_rows);
        !s) {
      return s.error();
    }
    if (Status s = get_rows(r, static_cast<uint32_t>(plans[i].outgoing.size()), allowed,
                            out[i].passive_rows);
        !s) {
      return s.error();
    }
  }
  if (r.pos() != bytes.size() - 8) return bad("trailing bytes", r.pos());
  return out;
}

Result<std::vector<uint8_t>> read_cache_file(const std::string& path, uint64_t max_bytes) {
  namespace fs = std::filesystem;
  Location where;
  where.file = path;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found)
    return make_error(ErrorKind::kIo, "no cache file", std::move(where));
  if (ec || st.type() != fs::file_type::regular)
    return make_error(ErrorKind::kIo, "the cache file is not a regular file", std::move(where));
  const uint64_t size = fs::file_size(path, ec);
  if (ec) return make_error(ErrorKind::kIo, "cannot read the cache file", std::move(where));
  if (size > max_bytes)
    return make_error(ErrorKind::kLimitExceeded,
                      std::to_string(size) + " bytes, more than the cache file limit of " +
                          std::to_string(max_bytes) + " bytes",
                      std::move(where));
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorKind::kIo, "cannot open the cache file", std::move(where));
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  // A file that shrank since it was measured is short: its checksum fails in the parser.
  bytes.resize(static_cast<size_t>(in.gcount()));
  return bytes;
}

Result<std::vector<RegionCoefficients>> load_coefficients(const std::string& path, uint64_t key,
                                                          std::span<const RegionPlan> plans,
                                                          const ControlPointDesign& design) {
  auto bytes = read_cache_file(path);
  if (!bytes.ok()) return bytes.error();
  auto result = parse_coefficients(bytes.value(), key, plans, design);
  if (!result.ok()) {
    Error e = result.error();
    e.where.file = path;
    return e;
  }
  return result;
}

}  // namespace m4face::deform
