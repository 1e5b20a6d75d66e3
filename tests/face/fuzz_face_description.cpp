// Fuzz target: the JSON face description parser, and the assembly of a parsed description
// with in-memory meshes (the procedural head's parts), so that feature-point indices,
// region overrides and frame conversion see arbitrary values too.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "m4face/face/face_description.h"
#include "m4face/face/procedural_head.h"

namespace {

std::vector<m4face::face::MeshData> procedural_parts() {
  const m4face::face::FaceModel h = m4face::face::make_procedural_head();
  std::vector<m4face::face::MeshData> out;
  for (const auto& p : h.parts) {
    m4face::face::MeshData m;
    m.positions.assign(h.positions.begin() + 3 * p.first_vertex,
                       h.positions.begin() + 3 * (p.first_vertex + p.vertex_count));
    for (uint32_t t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t)
      for (int k = 0; k < 3; ++k) m.triangles.push_back(h.triangles[3 * t + k] - p.first_vertex);
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<m4face::face::MeshData> parts = procedural_parts();
  m4face::face::DescriptionLimits limits;
  limits.max_bytes = 1 << 16;
  limits.max_parts = 16;
  limits.max_override_vertices = 1 << 14;
  auto d = m4face::face::parse_face_description(
      std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.json", limits);
  if (!d.ok()) return 0;
  std::vector<m4face::face::MeshData> meshes;
  for (size_t i = 0; i < d->parts.size(); ++i) meshes.push_back(parts[i % parts.size()]);
  m4face::face::AssembleOptions o;
  o.require_feature_points = (size & 1) != 0;
  o.warn = [](const std::string&) {};
  auto f = m4face::face::assemble_face(d.value(), std::move(meshes), "fuzz.json", o);
  (void)f;
  return 0;
}
