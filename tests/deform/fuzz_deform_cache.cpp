// Fuzz target: the coefficient cache reader on a tiny face (8 vertices of a skewed cube,
// one region, one active and one border point). The harness writes the right key and
// checksum into the input so that mutations reach the row checks. Must never crash.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "coefficient_cache.h"

namespace {

struct Setup {
  m4face::face::FaceModel face;
  m4face::deform::ControlPointDesign design;
  std::vector<m4face::deform::RegionPlan> plans;
  uint64_t key = 0;
};

Setup make_setup() {
  using namespace m4face;
  Setup s;
  for (int c = 0; c < 8; ++c) {
    s.face.positions.insert(s.face.positions.end(),
                            {c & 1 ? 1.0f : 0.0f, c & 2 ? 1.2f : 0.1f, c & 4 ? 0.9f : 0.0f});
    s.face.vertex_region.push_back(face::Region::kNose);
  }
  s.face.triangles = {0, 1, 2, 1, 3, 2, 4, 6, 5, 5, 6, 7};
  const std::string names[2] = {"tiny.active", "tiny.border"};
  for (int v : {0, 7}) {
    deform::ControlPoint cp;
    cp.name = names[v == 0 ? 0 : 1];
    cp.region = face::Region::kNose;
    cp.role = v == 0 ? deform::CpRole::kActive : deform::CpRole::kBorder;
    cp.vertex = v;
    cp.position = {s.face.positions[3 * v], s.face.positions[3 * v + 1],
                   s.face.positions[3 * v + 2]};
    s.design.points.push_back(cp);
  }
  auto plans = deform::plan_regions(s.face, s.design, false);
  if (plans.ok()) s.plans = plans.value();
  s.key = deform::coefficient_key(s.face, s.design, false);
  return s;
}

uint64_t fnv1a(const uint8_t* p, size_t n) {
  uint64_t h = 14695981039346656037ull;
  for (size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const Setup s = make_setup();
  std::vector<uint8_t> bytes(data, data + size);
  (void)m4face::deform::parse_coefficients(bytes, s.key, s.plans, s.design);
  if (bytes.size() >= 24) {
    std::memcpy(bytes.data() + 8, &s.key, 8);
    const uint64_t h = fnv1a(bytes.data(), bytes.size() - 8);
    std::memcpy(bytes.data() + bytes.size() - 8, &h, 8);
    (void)m4face::deform::parse_coefficients(bytes, s.key, s.plans, s.design);
  }
  return 0;
}
