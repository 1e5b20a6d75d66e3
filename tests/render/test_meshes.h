// Small procedural FaceModels for the renderer's tests and benchmark, built from the
// struct's fields only.
#pragma once

#include <cmath>
#include <cstdint>

#include "m4face/face/face_model.h"

namespace m4face::render::testing {

// A UV sphere of radius 0.1 centred at the origin, rings x segments quads, with vertex
// colours that vary with the position (red to the +x side, green up, blue to the front).
// (rings + 1) * (segments + 1) vertices.
inline face::FaceModel make_sphere(int rings, int segments, bool colored = true) {
  face::FaceModel f;
  f.name = "sphere";
  const float kPi = 3.14159265f;
  for (int r = 0; r <= rings; ++r) {
    const float theta = kPi * float(r) / float(rings);
    for (int s = 0; s <= segments; ++s) {
      // The last column repeats the first exactly (a split seam, as mesh files have).
      const float phi = s == segments ? 0.0f : 2 * kPi * float(s) / float(segments);
      // Exact poles, so that their split vertices coincide.
      const float st = (r == 0 || r == rings) ? 0.0f : std::sin(theta);
      const float ct = r == 0 ? 1.0f : (r == rings ? -1.0f : std::cos(theta));
      const float n[3] = {st * std::sin(phi), ct, st * std::cos(phi)};
      for (float c : n) {
        f.positions.push_back(0.1f * c);
        f.normals.push_back(c);
      }
      if (colored) {
        f.colors.insert(f.colors.end(),
                        {0.55f + 0.45f * n[0], 0.55f + 0.45f * n[1], 0.55f + 0.45f * n[2], 1.0f});
      } else {
        f.colors.insert(f.colors.end(), {1, 1, 1, 1});
      }
      f.uvs.insert(f.uvs.end(), {float(s) / float(segments), 1.0f - float(r) / float(rings)});
    }
  }
  const uint32_t row = uint32_t(segments) + 1;
  for (uint32_t r = 0; r < uint32_t(rings); ++r) {
    for (uint32_t s = 0; s < uint32_t(segments); ++s) {
      const uint32_t a = r * row + s, b = a + row, c = b + 1, d = a + 1;
      // Counter-clockwise seen from outside.
      f.triangles.insert(f.triangles.end(), {a, b, c, a, c, d});
    }
  }
  const uint32_t nv = uint32_t(f.positions.size() / 3);
  face::Part skin;
  skin.name = "skin";
  skin.vertex_count = nv;
  skin.triangle_count = uint32_t(f.triangles.size() / 3);
  skin.color = {0.9f, 0.8f, 0.75f, 1.0f};
  f.parts.push_back(skin);
  f.vertex_part.assign(nv, 0);
  f.vertex_region.assign(nv, face::Region::kRemainder);
  return f;
}

// A square of side 0.2 facing +z at z = 0, with a 4x4 checkerboard texture (red/white
// cells, a blue cell at the texture's top left, v = 1), made of two parts: the left half
// textured, the right half untextured and green.
inline face::FaceModel make_textured_quad() {
  face::FaceModel f;
  f.name = "quad";
  // Two quads side by side: x in [-0.1, 0] and [0, 0.1].
  const float xs[2][2] = {{-0.1f, 0.0f}, {0.0f, 0.1f}};
  for (int q = 0; q < 2; ++q) {
    const float x0 = xs[q][0], x1 = xs[q][1];
    const float u0 = q == 0 ? 0.0f : 0.5f, u1 = u0 + 0.5f;
    f.positions.insert(f.positions.end(), {x0, -0.1f, 0, x1, -0.1f, 0, x1, 0.1f, 0, x0, 0.1f, 0});
    f.uvs.insert(f.uvs.end(), {u0, 0, u1, 0, u1, 1, u0, 1});
    const uint32_t b = uint32_t(q) * 4;
    f.triangles.insert(f.triangles.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  }
  f.colors.assign(8 * 4, 1.0f);
  face::Texture t;
  t.width = 64;
  t.height = 64;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      const bool dark = ((x / 16) + (y / 16)) % 2 == 0;
      const bool corner = x < 16 && y < 16;
      const uint8_t r = corner ? 30 : (dark ? 200 : 245);
      const uint8_t g = corner ? 60 : (dark ? 30 : 245);
      const uint8_t b = corner ? 220 : (dark ? 30 : 245);
      t.rgba.insert(t.rgba.end(), {r, g, b, 255});
    }
  }
  f.textures.push_back(t);
  face::Part left;
  left.name = "left";
  left.vertex_count = 4;
  left.triangle_count = 2;
  left.texture = 0;
  face::Part right;
  right.name = "right";
  right.first_vertex = 4;
  right.vertex_count = 4;
  right.first_triangle = 2;
  right.triangle_count = 2;
  right.color = {0.3f, 0.8f, 0.35f, 1.0f};
  f.parts = {left, right};
  f.vertex_part = {0, 0, 0, 0, 1, 1, 1, 1};
  f.vertex_region.assign(8, face::Region::kRemainder);
  return f;
}

}  // namespace m4face::render::testing
