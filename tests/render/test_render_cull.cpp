// RendererSettings::cull_back_faces: which parts count as outward shells
// (part_is_outward_shell), and that culling their back faces leaves the picture as it was:
// bit for bit for closed meshes, two-sided parts untouched. The default head's frames
// before and after: tests/cli_player/test_cli_render_batch.cpp RenderCullsWithinTolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "m4face/face/vec3.h"
#include "m4face/render/image.h"
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "test_meshes.h"

namespace m4face::render {
namespace {

constexpr int kWidth = 320;
constexpr int kHeight = 240;

uint32_t triangle_count(const face::FaceModel& f) {
  return static_cast<uint32_t>(f.triangles.size() / 3);
}

// A closed torus about the y axis (ring radius 0.1, tube 0.025), without seams, wound
// outward: its inner half faces the centroid, in the hole.
face::FaceModel make_torus(int ring, int tube) {
  face::FaceModel f = testing::make_sphere(2, 3);  // for the fields; geometry replaced
  f.name = "torus";
  f.positions.clear();
  f.normals.clear();
  f.colors.clear();
  f.uvs.clear();
  f.triangles.clear();
  const float kPi = 3.14159265f;
  for (int i = 0; i < ring; ++i) {
    const float u = 2 * kPi * float(i) / float(ring);
    for (int j = 0; j < tube; ++j) {
      const float v = 2 * kPi * float(j) / float(tube);
      const float n[3] = {std::cos(v) * std::sin(u), std::sin(v), std::cos(v) * std::cos(u)};
      f.positions.insert(f.positions.end(),
                         {(0.1f + 0.025f * std::cos(v)) * std::sin(u), 0.025f * std::sin(v),
                          (0.1f + 0.025f * std::cos(v)) * std::cos(u)});
      f.normals.insert(f.normals.end(), {n[0], n[1], n[2]});
      f.colors.insert(f.colors.end(),
                      {0.55f + 0.45f * n[0], 0.55f + 0.45f * n[1], 0.55f + 0.45f * n[2], 1.0f});
      f.uvs.insert(f.uvs.end(), {float(i) / float(ring), float(j) / float(tube)});
    }
  }
  const auto at = [&](int i, int j) { return uint32_t((i % ring) * tube + j % tube); };
  for (int i = 0; i < ring; ++i) {
    for (int j = 0; j < tube; ++j) {
      const uint32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      f.triangles.insert(f.triangles.end(), {a, b, c, a, c, d});
    }
  }
  f.parts.clear();
  f.vertex_part.assign(f.positions.size() / 3, 0);
  f.vertex_region.assign(f.positions.size() / 3, face::Region::kRemainder);
  face::Part p;
  p.name = "torus";
  p.vertex_count = static_cast<uint32_t>(f.positions.size() / 3);
  p.triangle_count = static_cast<uint32_t>(f.triangles.size() / 3);
  p.color = {0.9f, 0.8f, 0.75f, 1.0f};
  f.parts.push_back(p);
  return f;
}

// The torus's winding: outward when the cross product of its edges points away from the
// tube's centre line.
bool torus_winds_outward(const face::FaceModel& f) {
  using face::operator-;
  const face::Vec3f a = face::vertex<float>(f.positions, f.triangles[0]);
  const face::Vec3f n = face::cross(face::vertex<float>(f.positions, f.triangles[1]) - a,
                                    face::vertex<float>(f.positions, f.triangles[2]) - a);
  return face::dot(n, face::vertex<float>(f.normals, f.triangles[0])) > 0;
}

face::FaceModel reversed(face::FaceModel f) {
  for (size_t t = 0; t < f.triangles.size(); t += 3)
    std::swap(f.triangles[t + 1], f.triangles[t + 2]);
  return f;
}

TEST(PartIsOutwardShell, ClosedSolidWhateverItsShape) {
  face::FaceModel torus = make_torus(32, 16);
  if (!torus_winds_outward(torus)) torus = reversed(torus);
  ASSERT_TRUE(torus_winds_outward(torus));
  // The inner half of the tube faces the centroid: the centroid rule finds 64% of the area
  // outward (under its 75%), but this is a closed solid wound outward.
  EXPECT_TRUE(part_is_outward_shell(torus.positions, torus.triangles, 0, triangle_count(torus)));
  EXPECT_FALSE(
      part_is_outward_shell(torus.positions, reversed(torus).triangles, 0, triangle_count(torus)));
  // Open (a ring of the tube missing): the centroid rule again, which a torus fails.
  face::FaceModel open = torus;
  open.triangles.resize(open.triangles.size() - 6 * 16);
  EXPECT_FALSE(part_is_outward_shell(open.positions, open.triangles, 0, triangle_count(open)));
}

TEST(PartIsOutwardShell, ClosedOutwardMeshOnly) {
  const face::FaceModel sphere = testing::make_sphere(12, 24);
  EXPECT_TRUE(part_is_outward_shell(sphere.positions, sphere.triangles, 0, triangle_count(sphere)));

  // Inside out: every triangle reversed.
  face::FaceModel inside_out = sphere;
  for (size_t t = 0; t < inside_out.triangles.size(); t += 3)
    std::swap(inside_out.triangles[t + 1], inside_out.triangles[t + 2]);
  EXPECT_FALSE(part_is_outward_shell(inside_out.positions, inside_out.triangles, 0,
                                     triangle_count(inside_out)));

  // One triangle wound against its neighbours.
  face::FaceModel mixed = sphere;
  std::swap(mixed.triangles[31], mixed.triangles[32]);
  EXPECT_FALSE(part_is_outward_shell(mixed.positions, mixed.triangles, 0, triangle_count(mixed)));

  // A flat sheet has no outside.
  const face::FaceModel quad = testing::make_textured_quad();
  EXPECT_FALSE(part_is_outward_shell(quad.positions, quad.triangles, 0, triangle_count(quad)));

  // Half a sphere (an open bowl, as a head's skin is open at the neck) is still outward.
  face::FaceModel bowl = sphere;
  bowl.triangles.resize(bowl.triangles.size() / 2);
  EXPECT_TRUE(part_is_outward_shell(bowl.positions, bowl.triangles, 0, triangle_count(bowl)));

  // A fin on one edge of the sphere (an edge of three triangles, one direction twice): no.
  face::FaceModel fin = sphere;
  const uint32_t a = fin.triangles[0], b = fin.triangles[1];
  fin.positions.insert(fin.positions.end(), {0.0f, 0.0f, 0.0f});
  fin.triangles.insert(fin.triangles.end(),
                       {a, b, static_cast<uint32_t>(fin.positions.size() / 3 - 1)});
  EXPECT_FALSE(part_is_outward_shell(fin.positions, fin.triangles, 0, triangle_count(fin)));

  // A vertex index past the positions: no.
  face::FaceModel past = sphere;
  past.triangles[0] = static_cast<uint32_t>(past.positions.size() / 3);
  EXPECT_FALSE(part_is_outward_shell(past.positions, past.triangles, 0, triangle_count(past)));

  // Out of range or empty: no.
  EXPECT_FALSE(part_is_outward_shell(sphere.positions, sphere.triangles, 0, 0));
  EXPECT_FALSE(
      part_is_outward_shell(sphere.positions, sphere.triangles, 1, triangle_count(sphere)));
}

Image draw(OffscreenContext& ctx, const face::FaceModel& f, bool cull, float yaw, int samples) {
  RendererSettings rs;
  rs.samples = samples;
  rs.cull_back_faces = cull;
  auto r = Renderer::create(ctx.get_proc_address(), rs);
  EXPECT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(r->set_face(f).ok());
  DrawOptions o;
  o.camera.yaw_deg = yaw;
  EXPECT_TRUE(r->draw({}, {}, o, ctx.target()).ok());
  auto im = ctx.read_image();
  EXPECT_TRUE(im.ok());
  return std::move(*im);
}

// A closed sphere from several sides, an inside-out sphere (seen from outside: its back
// faces are what shows, so it must not be culled), a sheet seen from behind and a back
// face in front of a front face: the same picture with and without culling, bit for bit
// without multisampling (with 4x, up to 3 outline pixels).
TEST(CullBackFaces, SamePictureBitForBit) {
  auto ctx = OffscreenContext::create(kWidth, kHeight, OffscreenBackend::kOsMesa);
  ASSERT_TRUE(ctx.ok()) << ctx.error().to_string();
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  face::FaceModel inside_out = sphere;
  for (size_t t = 0; t < inside_out.triangles.size(); t += 3)
    std::swap(inside_out.triangles[t + 1], inside_out.triangles[t + 2]);
  const face::FaceModel quad = testing::make_textured_quad();
  face::FaceModel torus = make_torus(48, 24);
  if (!torus_winds_outward(torus)) torus = reversed(torus);
  face::FaceModel mixed = testing::make_textured_quad();
  for (int v = 0; v < 4; ++v) {
    mixed.positions[3 * v + 0] += 0.05f;
    mixed.positions[3 * v + 2] = 0.05f;
  }
  mixed.triangles = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7};
  struct Case {
    const face::FaceModel* face;
    float yaw;
  };
  const Case cases[] = {{&sphere, 0}, {&sphere, 70}, {&sphere, 200}, {&inside_out, 0},
                        {&quad, 180}, {&quad, 30},   {&mixed, 0},    {&mixed, 25},
                        {&torus, 0},  {&torus, 60},  {&torus, 90}};
  for (int samples : {1, 4}) {
    for (size_t i = 0; i < std::size(cases); ++i) {
      const Image a = draw(*ctx, *cases[i].face, false, cases[i].yaw, samples);
      const Image b = draw(*ctx, *cases[i].face, true, cases[i].yaw, samples);
      if (samples == 1) {
        const ImageDiff d = compare_images(a, b, 0);
        EXPECT_EQ(d.pixels_over, 0) << "case " << i << ": max diff " << d.max_abs_diff;
      } else {
        // Multisampled, a back face at the silhouette covers some samples of an edge pixel:
        // a pixel or two of the outline change (the golden-image tolerance); the torus has
        // two outlines, its rim and its hole's.
        const ImageDiff d = compare_images(a, b, 12);
        EXPECT_LE(d.pixels_over, cases[i].face == &torus ? 6 : 3)
            << "case " << i << ", 4 samples: max diff " << d.max_abs_diff;
      }
      // Not an empty picture: the mesh is there.
      int lit = 0;
      for (size_t p = 0; p < b.rgba.size(); p += 4) lit += b.rgba[p] > 90;
      EXPECT_GT(lit, 200) << "case " << i;
    }
  }
}

}  // namespace
}  // namespace m4face::render
