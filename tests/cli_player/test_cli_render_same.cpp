// The output of `m4face render` before and after its speed-ups: frames of the default
// head rendered by the command (back faces of the outward shells culled) against the same
// frames drawn through the library the way the command drew them before (every back face
// drawn, RendererSettings::cull_back_faces off), within the golden-image tolerance of
// tests/render (no channel off by more than 12 in more than 0.5% of the pixels).
#include "cli_player_util.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/render/image.h"
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"

namespace m4face::cli_player_test {
namespace {

constexpr int kTolerance = 12;                    // tests/render/test_render_offscreen.cpp
constexpr double kMaxPixelsOverFraction = 0.005;  // idem

class CliRenderSame : public CliPlayerTest {};

TEST_F(CliRenderSame, FramesWithinTheGoldenTolerance) {
  auto face = face::load_default_face();
  if (!face.ok()) GTEST_SKIP() << "default head not built: " << face.error().to_string();
  // The speed-up applies: the skin (most of the triangles) counts as an outward shell.
  std::string shells;
  for (const face::Part& p : face->parts)
    if (render::part_is_outward_shell(face->positions, face->triangles, p.first_triangle,
                                      p.triangle_count))
      shells += p.name + " ";
  EXPECT_NE(shells.find("skin "), std::string::npos) << shells;
  // The teeth too (closed solids; their arches face the centroid on the inside).
  EXPECT_NE(shells.find("teeth_upper "), std::string::npos) << shells;
  EXPECT_NE(shells.find("teeth_lower "), std::string::npos) << shells;
  RecordProperty("outward_shells", shells);
  constexpr int kW = 320, kH = 240, kFrames = 20;
  write_synthetic_fap(path("talk.fap"), kFrames);  // jaw, lip corners and a head turn
  Ran r = run("render " + quote(path("talk.fap")) + " --size 320x240 --quiet --png-dir " +
              quote(path("png")));
  ASSERT_EQ(r.code, 0) << r.err;

  auto ctx = render::OffscreenContext::create(kW, kH);
  ASSERT_TRUE(ctx.ok()) << ctx.error().to_string();
  render::RendererSettings rs;
  rs.samples = 1;
  rs.cull_back_faces = false;  // before
  auto renderer = render::Renderer::create(ctx->get_proc_address(), rs);
  ASSERT_TRUE(renderer.ok()) << renderer.error().to_string();
  ASSERT_TRUE(renderer->set_face(*face).ok());
  auto stream = codec::open_fap_stream(path("talk.fap"));
  ASSERT_TRUE(stream.ok());
  drive::DriverSettings ds;
  ds.deform.cache_dir = deform::cache_dir_next_to(*face);
  auto driver = drive::Driver::create(*face, ds);
  ASSERT_TRUE(driver.ok()) << driver.error().to_string();
  drive::FapSampler sampler(**stream);
  drive::FapValues values;
  std::vector<float> pos(face->positions.size());
  int differing_frames = 0;
  for (int k = 0; k < kFrames; ++k) {
    auto more = sampler.sample(k / 25.0, values);
    ASSERT_TRUE(more.ok());
    (*driver)->apply(values, pos, {});
    if (k % 4 != 1) continue;  // frames 1, 5, 9, 13, 17: the head turned both ways
    ASSERT_TRUE(renderer->draw(pos, {}, {}, ctx->target()).ok());
    auto before = ctx->read_image();
    ASSERT_TRUE(before.ok());
    char name[64];
    std::snprintf(name, sizeof name, "png/frame_%06d.png", k);
    auto after = render::read_png(path(name));
    ASSERT_TRUE(after.ok()) << after.error().to_string();
    // The PNG frames are RGB: compare colour only.
    for (size_t i = 3; i < before->rgba.size(); i += 4) before->rgba[i] = after->rgba[i];
    const render::ImageDiff d = render::compare_images(*after, *before, kTolerance);
    ASSERT_TRUE(d.same_size);
    EXPECT_LE(double(d.pixels_over), kMaxPixelsOverFraction * kW * kH)
        << name << ": " << d.pixels_over << " pixels differ by more than " << kTolerance << " (max "
        << d.max_abs_diff << ")";
    differing_frames += render::compare_images(*after, *before, 0).pixels_over > 0;
    if (HasFailure()) (void)render::write_png(path("before.png"), *before);  // to look at
  }
  // Informative: how many of the 5 frames differ at all (a few silhouette pixels).
  RecordProperty("frames_not_bit_identical", differing_frames);
}

}  // namespace
}  // namespace m4face::cli_player_test
