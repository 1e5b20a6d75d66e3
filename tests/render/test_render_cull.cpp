// RendererSettings::cull_back_faces: which parts count as outward shells
// (part_is_outward_shell), and that culling their back faces leaves the picture as it was:
// bit for bit for closed meshes, two-sided parts untouched. The default head's frames
// before and after: tests/cli_player/test_cli_render_batch.cpp RenderCullsWithinTolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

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
                        {&quad, 180}, {&quad, 30},   {&mixed, 0},    {&mixed, 25}};
  for (int samples : {1, 4}) {
    for (size_t i = 0; i < std::size(cases); ++i) {
      const Image a = draw(*ctx, *cases[i].face, false, cases[i].yaw, samples);
      const Image b = draw(*ctx, *cases[i].face, true, cases[i].yaw, samples);
      if (samples == 1) {
        const ImageDiff d = compare_images(a, b, 0);
        EXPECT_EQ(d.pixels_over, 0) << "case " << i << ": max diff " << d.max_abs_diff;
      } else {
        // Multisampled, a back face at the silhouette covers some samples of an edge pixel:
        // a pixel or two of the outline change (the golden-image tolerance).
        const ImageDiff d = compare_images(a, b, 12);
        EXPECT_LE(d.pixels_over, 3) << "case " << i << ", 4 samples: max diff " << d.max_abs_diff;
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
