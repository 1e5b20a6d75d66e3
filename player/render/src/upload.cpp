// The face into GL: its checks, the draw order of its triangles (per part, front faces
// first, blended parts last), the parts' textures and materials, the vertex buffers and
// the neutral normals (Renderer::set_face).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "m4face/face/topology.h"
#include "mipmap.h"
#include "renderer_impl.h"

namespace m4face::render {

bool part_is_outward_shell(std::span<const float> positions, std::span<const uint32_t> triangles,
                           uint32_t first, uint32_t count) {
  const size_t nv = positions.size() / 3;
  if (count == 0 || (size_t{first} + count) * 3 > triangles.size()) {
    return false;
  }
  const std::span<const uint32_t> tris = triangles.subspan(size_t{first} * 3, size_t{count} * 3);
  // Consistent winding: every directed edge at most once (face::Topology's directions).
  if (std::any_of(tris.begin(), tris.end(), [nv](uint32_t v) { return v >= nv; })) {
    return false;
  }
  const face::Topology topo = face::build_topology(tris, nv);
  bool closed = true;  // every edge also used the other way
  for (size_t e = 0; e < topo.edge_count(); ++e) {
    if (!topo.is_wound_once(e)) {
      return false;
    }
    closed = closed && topo.edge_uses[e] == 2;
  }
  // Closed with a positive signed volume: a solid wound outward, whose back faces any
  // camera outside it sees only behind its front faces, whatever its shape (the teeth's
  // arches, whose inner sides face the centroid).
  if (closed) {
    double volume6 = 0;  // six times the signed volume
    for (size_t t = 0; t < tris.size(); t += 3) {
      const float* a = &positions[3 * size_t{tris[t]}];
      const float* b = &positions[3 * size_t{tris[t + 1]}];
      const float* c = &positions[3 * size_t{tris[t + 2]}];
      volume6 += double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) -
                 double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
                 double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0]);
    }
    if (volume6 > 0) {
      return true;
    }
  }
  // Outward: normals (twice the area) against the direction from the centroid.
  double centroid[3] = {0, 0, 0};
  for (uint32_t v : tris) {
    for (int k = 0; k < 3; ++k) {
      centroid[k] += positions[3 * size_t{v} + k];
    }
  }
  for (double& c : centroid) {
    c /= static_cast<double>(tris.size());
  }
  double outward = 0, inward = 0;
  for (size_t t = 0; t < tris.size(); t += 3) {
    const float* a = &positions[3 * size_t{tris[t]}];
    const float* b = &positions[3 * size_t{tris[t + 1]}];
    const float* c = &positions[3 * size_t{tris[t + 2]}];
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    const double area = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(area > 0)) {
      continue;
    }
    double d[3], dl = 0;
    for (int k = 0; k < 3; ++k) {
      d[k] = (a[k] + b[k] + c[k]) / 3.0 - centroid[k];
      dl += d[k] * d[k];
    }
    dl = std::sqrt(dl);
    const double cosine = dl > 0 ? (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / (area * dl) : 0;
    // A triangle nearly edge-on to the centroid direction (a flat sheet) counts for neither.
    if (cosine > 0.1) {
      outward += area;
    } else if (cosine < -0.1) {
      inward += area;
    } else {
      inward += 0.5 * area;
      outward += 0.5 * area;
    }
  }
  return outward > 0 && outward >= 0.75 * (outward + inward);
}

namespace {

constexpr size_t kMaxVertices = size_t{1} << 24;
constexpr size_t kMaxTriangles = size_t{1} << 25;
// order_for_vertex_reuse's cache: vertices shaded once serve the triangles drawn within
// about this many new vertices of each other.
constexpr uint32_t kVertexReuseCache = 32;

// Reorders triangles [first, first + count) of `order` (#T by 3 vertex indices) so that
// those facing +z (counter-clockwise seen from the front camera, in `positions`, #V by 3)
// come first, each group keeping its order. Returns how many face +z.
uint32_t order_front_facing_first(const std::vector<float>& positions, uint32_t first,
                                  uint32_t count, std::vector<uint32_t>& order) {
  using Triangle = std::array<uint32_t, 3>;
  std::vector<Triangle> tris(count);
  std::memcpy(tris.data(), order.data() + size_t{first} * 3, sizeof(Triangle) * count);
  const auto mid = std::stable_partition(tris.begin(), tris.end(), [&](const Triangle& t) {
    const float* a = &positions[3 * size_t{t[0]}];
    const float* b = &positions[3 * size_t{t[1]}];
    const float* c = &positions[3 * size_t{t[2]}];
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0;
  });
  std::memcpy(order.data() + size_t{first} * 3, tris.data(), sizeof(Triangle) * count);
  return static_cast<uint32_t>(mid - tris.begin());
}

}  // namespace

void order_for_vertex_reuse(std::span<uint32_t> triangles, size_t vertex_count, uint32_t cache) {
  const size_t nt = triangles.size() / 3;
  if (nt < 2 || cache == 0) {
    return;
  }
  // The part's vertices, numbered from 0 in order of first use.
  constexpr uint32_t kNone = UINT32_MAX;
  std::vector<uint32_t> local(vertex_count, kNone);
  std::vector<uint32_t> corner(3 * nt);  // local vertex of each corner
  uint32_t n = 0;
  for (size_t i = 0; i < 3 * nt; ++i) {
    uint32_t& l = local[triangles[i]];
    if (l == kNone) l = n++;
    corner[i] = l;
  }
  // The triangles around each vertex (CSR), and how many of them are still to be emitted.
  std::vector<uint32_t> live(n, 0), offset(size_t{n} + 1, 0), around(3 * nt);
  for (uint32_t v : corner) ++live[v];
  for (uint32_t v = 0; v < n; ++v) offset[v + 1] = offset[v] + live[v];
  {
    std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
    for (size_t i = 0; i < 3 * nt; ++i) around[fill[corner[i]]++] = static_cast<uint32_t>(i / 3);
  }
  std::vector<uint32_t> stamp(n, 0);  // when each vertex last entered the cache
  std::vector<uint8_t> emitted(nt, 0);
  std::vector<uint32_t> dead_ends, candidates, out;
  dead_ends.reserve(3 * nt);
  out.reserve(3 * nt);
  uint32_t time = cache + 1, cursor = 0;
  int64_t fan = 0;  // the vertex whose remaining triangles are emitted next
  while (fan >= 0) {
    const auto f = static_cast<uint32_t>(fan);
    candidates.clear();
    for (uint32_t j = offset[f]; j < offset[f + 1]; ++j) {
      const uint32_t t = around[j];
      if (emitted[t]) continue;
      emitted[t] = 1;
      for (int c = 0; c < 3; ++c) {
        const uint32_t v = corner[3 * size_t{t} + c];
        out.push_back(triangles[3 * size_t{t} + c]);
        dead_ends.push_back(v);
        candidates.push_back(v);
        --live[v];
        if (time - stamp[v] > cache) stamp[v] = time++;
      }
    }
    // Next: the candidate longest in the cache that will still be in it after its fan
    // (at most 2 new vertices per remaining triangle), else any with triangles left.
    int64_t best = -1, best_priority = -1;
    for (uint32_t v : candidates) {
      if (live[v] == 0) continue;
      int64_t priority = 0;
      if (time - stamp[v] + 2 * live[v] <= cache) priority = time - stamp[v];
      if (priority > best_priority) {
        best_priority = priority;
        best = v;
      }
    }
    if (best < 0) {
      while (!dead_ends.empty() && best < 0) {
        const uint32_t d = dead_ends.back();
        dead_ends.pop_back();
        if (live[d] > 0) best = d;
      }
    }
    if (best < 0) {
      while (cursor < n && live[cursor] == 0) ++cursor;
      best = cursor < n ? int64_t{cursor} : -1;
    }
    fan = best;
  }
  std::copy(out.begin(), out.end(), triangles.begin());
}

namespace {

// The shading of each kind of part (kMeshFs's u_material): skin wraps the light and
// catches a rim, eyes have the cornea's sharp highlight, teeth and tongue are wet.
std::array<float, 4> part_material(face::PartKind kind) {
  switch (kind) {
    case face::PartKind::kSkin:
      return {0.10f, 0.0f, 0.30f, 0.30f};
    case face::PartKind::kEyeLeft:
    case face::PartKind::kEyeRight:
      return {1.0f, 1.0f, 0.0f, 0.0f};
    case face::PartKind::kTeethUpper:
    case face::PartKind::kTeethLower:
      return {0.25f, 0.5f, 0.15f, 0.0f};
    case face::PartKind::kTongue:
      return {0.35f, 0.3f, 0.30f, 0.0f};
    case face::PartKind::kOther:
      return {0.04f, 0.0f, 0.25f, 0.20f};
  }
  return {0.10f, 0.0f, 0.30f, 0.30f};
}

Location in_file(const std::string& file, std::string item = {}) {
  Location where;
  where.file = file;
  where.item = std::move(item);
  return where;
}

Error invalid_face(const face::FaceModel& face, std::string message, std::string item = {}) {
  return make_error(ErrorKind::kInvalid, std::move(message), in_file(face.source, std::move(item)));
}

}  // namespace

Status Renderer::Impl::set_face(const face::FaceModel& face) {
  has_face = false;
  if (face.positions.empty() || face.positions.size() % 3 != 0) {
    return invalid_face(face, "positions must be #V by 3 with #V > 0, got " +
                                  std::to_string(face.positions.size()) + " floats");
  }
  const size_t nv = face.positions.size() / 3;
  if (nv > kMaxVertices) {
    return make_error(
        ErrorKind::kLimitExceeded,
        std::to_string(nv) + " vertices, at most " + std::to_string(kMaxVertices) + " supported",
        in_file(face.source));
  }
  for (float p : face.positions) {
    if (!std::isfinite(p)) {
      return invalid_face(face, "a vertex position is not finite");
    }
  }
  if (!face.colors.empty() && face.colors.size() != 4 * nv) {
    return invalid_face(face, "colors must be empty or #V by 4 (" + std::to_string(4 * nv) +
                                  " floats), got " + std::to_string(face.colors.size()));
  }
  if (!face.uvs.empty() && face.uvs.size() != 2 * nv) {
    return invalid_face(face, "uvs must be empty or #V by 2 (" + std::to_string(2 * nv) +
                                  " floats), got " + std::to_string(face.uvs.size()));
  }
  if (face.triangles.empty() || face.triangles.size() % 3 != 0) {
    return invalid_face(face, "triangles must be #T by 3 with #T > 0, got " +
                                  std::to_string(face.triangles.size()) + " indices");
  }
  const size_t nt = face.triangles.size() / 3;
  if (nt > kMaxTriangles) {
    return make_error(
        ErrorKind::kLimitExceeded,
        std::to_string(nt) + " triangles, at most " + std::to_string(kMaxTriangles) + " supported",
        in_file(face.source));
  }
  for (size_t i = 0; i < face.triangles.size(); ++i) {
    if (face.triangles[i] >= nv) {
      return invalid_face(face, "triangle " + std::to_string(i / 3) + " uses vertex " +
                                    std::to_string(face.triangles[i]) + ", but there are " +
                                    std::to_string(nv) + " vertices");
    }
  }
  GLint max_texture = 0;
  gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_texture);
  for (size_t i = 0; i < face.textures.size(); ++i) {
    const face::Texture& t = face.textures[i];
    if (t.width <= 0 || t.height <= 0 || t.width > max_texture || t.height > max_texture ||
        t.rgba.size() != size_t(t.width) * size_t(t.height) * 4) {
      return invalid_face(face, "texture " + std::to_string(i) + " is " + std::to_string(t.width) +
                                    "x" + std::to_string(t.height) + " with " +
                                    std::to_string(t.rgba.size()) +
                                    " bytes; expected sides of 1 to " +
                                    std::to_string(max_texture) + " and width*height*4 bytes");
    }
  }
  for (const face::Part& p : face.parts) {
    if (uint64_t{p.first_vertex} + p.vertex_count > nv ||
        uint64_t{p.first_triangle} + p.triangle_count > nt) {
      return invalid_face(face,
                          "part range (vertices " + std::to_string(p.first_vertex) + "+" +
                              std::to_string(p.vertex_count) + ", triangles " +
                              std::to_string(p.first_triangle) + "+" +
                              std::to_string(p.triangle_count) + ") is outside the mesh",
                          p.name);
    }
    if (p.texture < -1 || p.texture >= static_cast<int>(face.textures.size())) {
      return invalid_face(face,
                          "texture index " + std::to_string(p.texture) + " but there are " +
                              std::to_string(face.textures.size()) + " textures",
                          p.name);
    }
  }

  if (!face_textures.empty()) {
    gl.DeleteTextures(static_cast<GLsizei>(face_textures.size()), face_textures.data());
    face_textures.clear();
  }
  for (const face::Texture& t : face.textures) {
    face_textures.push_back(make_texture(t.width, t.height, t.rgba.data(), true));
  }
  parts.clear();
  // The order the triangles are drawn in (see below); within a part, its clear triangles
  // (all three corners' colour alpha below one half: an eye's cornea over the iris) last.
  std::vector<uint32_t> draw_order = face.triangles;
  const bool has_alpha = face.colors.size() == 4 * nv;
  const auto clear_corner = [&](uint32_t v) { return face.colors[4 * size_t{v} + 3] < 0.5f; };
  for (const face::Part& p : face.parts) {
    PartDraw d;
    d.first_triangle = p.first_triangle;
    d.triangle_count = p.triangle_count;
    d.texture = p.texture >= 0 ? face_textures[p.texture] : white_texture;
    if (p.texture >= 0) {
      const std::vector<uint8_t>& rgba = face.textures[size_t(p.texture)].rgba;
      for (size_t i = 3; i < rgba.size() && !d.blend; i += 4) d.blend = rgba[i] < 255;
    }
    if (d.blend) {
      // A strand texture ends at its strip's edges: repeating it would bleed the roots'
      // dark row into the tips once it is minified to a few texels.
      gl.BindTexture(GL_TEXTURE_2D, d.texture);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    d.color = p.color;
    d.material = part_material(p.kind);
    // Clear triangles are drawn blended after the opaque parts: a cornea that only carries
    // its highlight, over an iris at the iris's depth (painted on the cornea, the pupil
    // slid across the iris seen from the side: parallax).
    uint32_t clear = 0;
    if (has_alpha && !d.blend) {
      using Triangle = std::array<uint32_t, 3>;
      std::vector<Triangle> tris(p.triangle_count);
      std::memcpy(tris.data(), draw_order.data() + size_t{p.first_triangle} * 3,
                  sizeof(Triangle) * tris.size());
      const auto mid = std::stable_partition(tris.begin(), tris.end(), [&](const Triangle& t) {
        return !(clear_corner(t[0]) && clear_corner(t[1]) && clear_corner(t[2]));
      });
      clear = static_cast<uint32_t>(tris.end() - mid);
      std::memcpy(draw_order.data() + size_t{p.first_triangle} * 3, tris.data(),
                  sizeof(Triangle) * tris.size());
    }
    if (clear > 0 && clear == d.triangle_count) {
      d.blend = true;
    } else if (clear > 0) {
      d.triangle_count -= clear;
      PartDraw c = d;
      c.first_triangle = d.first_triangle + d.triangle_count;
      c.triangle_count = clear;
      c.blend = true;
      parts.push_back(d);
      d = c;
    }
    parts.push_back(d);
  }
  if (parts.empty()) {
    parts.push_back(PartDraw{0, static_cast<uint32_t>(nt), false, white_texture, {1, 1, 1, 1}});
  }
  // Blended parts are drawn after all the opaque ones.
  std::stable_partition(parts.begin(), parts.end(), [](const PartDraw& d) { return !d.blend; });
  for (PartDraw& d : parts) {
    d.cull = cull_back_faces &&
             part_is_outward_shell(face.positions, draw_order, d.first_triangle, d.triangle_count);
  }

  vertex_count = nv;
  neutral_positions = face.positions;
  triangles = face.triangles;
  weld = weld_coincident_vertices(neutral_positions, face.vertex_part);
  neutral_normals.assign(3 * nv, 0.0f);
  compute_smooth_normals(neutral_positions, triangles, neutral_normals, weld);
  normals_scratch.assign(3 * nv, 0.0f);
  frame_info = face_frame(face);
  box.min = {face.positions[0], face.positions[1], face.positions[2]};
  box.max = box.min;
  for (size_t v = 0; v < nv; ++v) {
    for (int k = 0; k < 3; ++k) {
      box.min[k] = std::min(box.min[k], face.positions[3 * v + k]);
      box.max[k] = std::max(box.max[k], face.positions[3 * v + k]);
    }
  }

  const auto bytes = [](const auto& v) { return static_cast<GLsizeiptr>(v.size() * sizeof(v[0])); };
  gl.BindVertexArray(0);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_position);
  gl.BufferData(GL_ARRAY_BUFFER, bytes(neutral_positions), neutral_positions.data(),
                GL_DYNAMIC_DRAW);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_normal);
  gl.BufferData(GL_ARRAY_BUFFER, bytes(neutral_normals), neutral_normals.data(), GL_DYNAMIC_DRAW);
  const std::vector<float> colors =
      face.colors.empty() ? std::vector<float>(4 * nv, 1.0f) : face.colors;
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_color);
  gl.BufferData(GL_ARRAY_BUFFER, bytes(colors), colors.data(), GL_STATIC_DRAW);
  const std::vector<float> uvs = face.uvs.empty() ? std::vector<float>(2 * nv, 0.0f) : face.uvs;
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_uv);
  gl.BufferData(GL_ARRAY_BUFFER, bytes(uvs), uvs.data(), GL_STATIC_DRAW);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_override);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(4 * nv), nullptr, GL_DYNAMIC_DRAW);
  gl.BindVertexArray(mesh_vao);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
  // The order the triangles are drawn in: within each part, first those facing the front
  // camera in the neutral pose (unchanged order otherwise), so that most of the ones
  // behind them fail the depth test before they are shaded. The normals are computed in
  // the face's own order.
  // Then, within each of those groups, triangles that share vertices are drawn one after
  // another (order_for_vertex_reuse), so that llvmpipe shades fewer vertices twice.
  for (const PartDraw& p : parts) {
    // A blended part keeps the face's order: blending is not order independent.
    if (p.blend) continue;
    const uint32_t front = front_faces_first
                               ? order_front_facing_first(neutral_positions, p.first_triangle,
                                                          p.triangle_count, draw_order)
                               : p.triangle_count;
    if (vertex_reuse_order) {
      const std::span<uint32_t> part(draw_order.data() + size_t{p.first_triangle} * 3,
                                     size_t{p.triangle_count} * 3);
      order_for_vertex_reuse(part.first(size_t{front} * 3), nv, kVertexReuseCache);
      order_for_vertex_reuse(part.subspan(size_t{front} * 3), nv, kVertexReuseCache);
    }
  }
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, bytes(draw_order), draw_order.data(), GL_STATIC_DRAW);
  gl.BindVertexArray(0);
  if (GLenum e = gl.GetError(); e != GL_NO_ERROR) {
    return gl_failure("uploading the face", e);
  }
  has_face = true;
  return {};
}

GLuint Renderer::Impl::make_texture(int w, int h, const uint8_t* rgba, bool mipmaps) {
  GLuint t = 0;
  gl.GenTextures(1, &t);
  gl.BindTexture(GL_TEXTURE_2D, t);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
  if (mipmaps) {
    // Made here rather than by glGenerateMipmap, which on llvmpipe first compiles a blit
    // shader: about 70 ms of every `m4face render` start.
    std::vector<uint8_t> level(rgba, rgba + size_t(w) * size_t(h) * 4);
    std::vector<uint8_t> next;
    for (int k = 1; w > 1 || h > 1; ++k) {
      detail::halve_rgba8(level, w, h, next);
      w = std::max(w / 2, 1);
      h = std::max(h / 2, 1);
      level.swap(next);
      gl.TexImage2D(GL_TEXTURE_2D, k, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, level.data());
    }
  }
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER,
                   mipmaps ? GL_LINEAR_MIPMAP_LINEAR : GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, mipmaps ? GL_LINEAR : GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  return t;
}

}  // namespace m4face::render
