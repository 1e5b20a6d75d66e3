// The renderer through the headless context: golden images of procedural meshes (compared
// with a per-pixel tolerance), orientation, markers and labels, colour override,
// determinism, the EGL backend, and bad input.
//
// To re-record the golden images after an intended change, run the test binary with
// M4FACE_UPDATE_GOLDEN=1, LOOK at tests/render/golden/*.png, and commit them.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.h"
#include "camera_math.h"
#include "m4face/render/image.h"
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "test_meshes.h"

namespace m4face::render {
namespace {

constexpr int kWidth = 320;
constexpr int kHeight = 240;
// llvmpipe is bit-exact run to run; the tolerance absorbs a different LLVM or Mesa build.
constexpr int kTolerance = 12;
constexpr double kMaxPixelsOverFraction = 0.005;

std::string golden_path(const std::string& name) {
  return std::string(M4FACE_RENDER_GOLDEN_DIR) + "/" + name + ".png";
}

// Compares with the committed golden image (or records it with M4FACE_UPDATE_GOLDEN=1).
// On a mismatch the actual picture is written to the build tree for a look.
void expect_golden(const Image& actual, const std::string& name) {
  const std::string path = golden_path(name);
  if (std::getenv("M4FACE_UPDATE_GOLDEN") != nullptr) {
    ASSERT_TRUE(write_png(path, actual).ok());
    return;
  }
  auto golden = read_png(path);
  ASSERT_TRUE(golden.ok()) << golden.error().to_string();
  const ImageDiff d = compare_images(actual, *golden, kTolerance);
  const bool ok =
      d.same_size && double(d.pixels_over) <= kMaxPixelsOverFraction * actual.width * actual.height;
  if (!ok) {
    const std::string out = std::string(M4FACE_BINARY_DIR) + "/render-actual-" + name + ".png";
    (void)write_png(out, actual);
    ADD_FAILURE() << name << ": " << d.pixels_over << " pixels differ by more than " << kTolerance
                  << " (max " << d.max_abs_diff << "); actual picture written to " << out;
  }
}

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto ctx = OffscreenContext::create(kWidth, kHeight, OffscreenBackend::kOsMesa);
    ASSERT_TRUE(ctx.ok()) << ctx.error().to_string();
    context_.emplace(std::move(ctx.value()));
    auto r = Renderer::create(context_->get_proc_address());
    ASSERT_TRUE(r.ok()) << r.error().to_string();
    renderer_.emplace(std::move(r.value()));
  }

  Image render(const face::FaceModel& face, const DrawOptions& options,
               std::span<const float> positions = {}) {
    EXPECT_TRUE(renderer_->set_face(face).ok());
    Status s = renderer_->draw(positions, {}, options, context_->target());
    EXPECT_TRUE(s.ok()) << s.error().to_string();
    auto image = context_->read_image();
    EXPECT_TRUE(image.ok());
    return image.ok() ? std::move(image.value()) : Image();
  }

  // The mean position of the pixels that are not the background, or (-1, -1).
  static std::array<double, 2> foreground_centroid(const Image& im, const uint8_t* bg) {
    double sx = 0, sy = 0, n = 0;
    for (int y = 0; y < im.height; ++y) {
      for (int x = 0; x < im.width; ++x) {
        const uint8_t* p = im.pixel(x, y);
        if (std::abs(p[0] - bg[0]) + std::abs(p[1] - bg[1]) + std::abs(p[2] - bg[2]) > 30) {
          sx += x;
          sy += y;
          n += 1;
        }
      }
    }
    return n > 0 ? std::array<double, 2>{sx / n, sy / n} : std::array<double, 2>{-1, -1};
  }

  std::optional<OffscreenContext> context_;
  std::optional<Renderer> renderer_;
};

TEST_F(RenderTest, ContextReportsGl) {
  EXPECT_STREQ(context_->backend_name(), "osmesa");
  EXPECT_NE(context_->gl_description().find("Core Profile"), std::string::npos)
      << context_->gl_description();
  EXPECT_EQ(context_->target().width, kWidth);
  EXPECT_TRUE(context_->target().top_row_first);
}

TEST_F(RenderTest, SphereFrontGolden) {
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  const Image im = render(sphere, DrawOptions{});
  expect_golden(im, "sphere_front");
  // The background fills the corners; the sphere is centred.
  const uint8_t* corner = im.pixel(0, 0);
  EXPECT_NEAR(corner[0], 0.20 * 255, 1.5);
  EXPECT_NEAR(corner[1], 0.21 * 255, 1.5);
  EXPECT_EQ(corner[3], 255);
  const auto c = foreground_centroid(im, corner);
  EXPECT_NEAR(c[0], kWidth / 2.0, 3);
  EXPECT_NEAR(c[1], kHeight / 2.0, 3);
  // Lit by the key light from the upper left: the upper-left of the sphere is brighter.
  const uint8_t* ul = im.pixel(kWidth / 2 - 40, kHeight / 2 - 40);
  const uint8_t* lr = im.pixel(kWidth / 2 + 40, kHeight / 2 + 40);
  EXPECT_GT(ul[0] + ul[1] + ul[2], lr[0] + lr[1] + lr[2] + 60);
}

TEST_F(RenderTest, SphereSideAndOrbitGolden) {
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  DrawOptions side;
  side.camera.view = View::kSide;
  const Image side_im = render(sphere, side);
  expect_golden(side_im, "sphere_side");
  // From the +x side the red-tinted half faces the camera.
  const uint8_t* centre = side_im.pixel(kWidth / 2, kHeight / 2);
  EXPECT_GT(centre[0], centre[2] + 20);

  DrawOptions orbit;
  orbit.camera.view = View::kThreeQuarter;
  orbit.camera.yaw_deg = -20;
  orbit.camera.pitch_deg = 30;
  orbit.camera.zoom = 1.6f;
  orbit.background = {0.9f, 0.9f, 0.95f, 1.0f};
  expect_golden(render(sphere, orbit), "sphere_orbit_zoom");
}

TEST_F(RenderTest, TexturedQuadGoldenAndOrientation) {
  const face::FaceModel quad = testing::make_textured_quad();
  const Image im = render(quad, DrawOptions{});
  expect_golden(im, "textured_quad");
  // The texture's top-left cell is blue, and v = 1 is the top of the quad: so the blue cell
  // must be at the top left of the picture (rows are top to bottom, UV (0,0) bottom-left).
  int blue_x = -1, blue_y = -1;
  for (int y = 0; y < im.height && blue_x < 0; ++y) {
    for (int x = 0; x < im.width; ++x) {
      const uint8_t* p = im.pixel(x, y);
      if (p[2] > 150 && p[0] < 80) {
        blue_x = x;
        blue_y = y;
        break;
      }
    }
  }
  ASSERT_GE(blue_x, 0);
  EXPECT_LT(blue_x, kWidth / 2);
  EXPECT_LT(blue_y, kHeight / 2);
  // The right half is the untextured green part.
  const uint8_t* right = im.pixel(kWidth / 2 + 30, kHeight / 2);
  EXPECT_GT(right[1], right[0] + 40);
}

TEST_F(RenderTest, CameraFramesTheBoxWithAMargin) {
  // The quad is square and flat, so its height limits the fit: it spans 1 / 1.1 of the
  // picture's height, centred; zoom 0.5 doubles the distance and halves it.
  const face::FaceModel quad = testing::make_textured_quad();
  auto rows_covered = [&](const Image& im) {
    int first = -1, last = -1;
    for (int y = 0; y < im.height; ++y) {
      const uint8_t* p = im.pixel(kWidth / 2 - 20, y);
      if (p[0] > 120 || p[1] > 120) {
        first = first < 0 ? y : first;
        last = y;
      }
    }
    return std::pair{first, last};
  };
  const auto [first, last] = rows_covered(render(quad, DrawOptions{}));
  const double expected = kHeight / 1.1;
  EXPECT_NEAR(last - first + 1, expected, 2.0);
  EXPECT_NEAR((first + last) / 2.0, kHeight / 2.0, 1.0);
  DrawOptions zoomed;
  zoomed.camera.zoom = 0.5f;
  const auto [zf, zl] = rows_covered(render(quad, zoomed));
  EXPECT_NEAR(zl - zf + 1, expected / 2, 2.0);
}

// A face with a chin, pupils and hairline (feature points) is framed as a talking head:
// chin to hairline 3/4 of the height, the eyes 44% from the top, at any picture size;
// a bust shows chin to hairline at half the height.
TEST(CameraFraming, TalkingHeadFromFeaturePoints) {
  face::FaceModel f = testing::make_sphere(20, 40);
  for (float& p : f.positions) {
    p *= 8;  // radius 0.8, wider than the 0.6 a head of this chin-to-eyes size is allowed
  }
  const auto set = [&](const char* name, float x, float y, float z) {
    const size_t i = *fapu::feature_point_index(name);
    f.feature_points[i].present = true;
    f.feature_points[i].position = {x, y, z};
  };
  set("2.1", 0.0f, -0.7f, 0.7f);
  set("3.5", 0.3f, 0.1f, 0.9f);
  set("3.6", -0.3f, 0.1f, 0.9f);
  set("11.1", 0.0f, 0.75f, 0.6f);
  const auto frame = face_frame(f);
  ASSERT_TRUE(frame.has_value());
  Box box;
  box.min = {-1, -1, -1};
  box.max = {1, 1, 1};
  for (const auto& [w, h] : {std::pair{640, 480}, std::pair{320, 240}, std::pair{1280, 720}}) {
    Camera cam;
    const detail::CameraMatrices m = detail::camera_matrices(cam, box, w, h, true, &*frame);
    const auto y_of = [&](float x, float y, float z) {
      return detail::project(m, {x, y, z}, 0, w, h).y / float(h);
    };
    // The eyes land 44% from the top; chin and hairline about 3/4 apart (they lie a little
    // in front of and behind the eyes, hence the tolerance).
    EXPECT_NEAR(y_of(0.0f, 0.1f, 0.9f), 0.44, 0.005) << w << "x" << h;
    EXPECT_NEAR(y_of(0.0f, -0.7f, 0.9f) - y_of(0.0f, 0.75f, 0.9f), 0.75, 0.005) << w << "x" << h;
    cam.view = View::kBust;
    const detail::CameraMatrices b = detail::camera_matrices(cam, box, w, h, true, &*frame);
    const float bust_span = detail::project(b, {0.0f, -0.7f, 0.9f}, 0, w, h).y -
                            detail::project(b, {0.0f, 0.75f, 0.9f}, 0, w, h).y;
    EXPECT_NEAR(bust_span / float(h), 0.5, 0.005);
    // fit_box goes back to framing the box.
    cam.view = View::kFront;
    cam.fit_box = true;
    const detail::CameraMatrices fb = detail::camera_matrices(cam, box, w, h, true, &*frame);
    EXPECT_NEAR(detail::project(fb, {0, 0, 0}, 0, w, h).y / float(h), 0.5, 1e-3);
  }
  // A tall narrow picture: the head's width decides, the eyes stay 44% from the top.
  Camera cam;
  const detail::CameraMatrices m = detail::camera_matrices(cam, box, 200, 600, true, &*frame);
  EXPECT_FLOAT_EQ(frame->half_width, 0.75f * 0.8f);
  const auto left = detail::project(m, {frame->half_width, 0.1f, 0.9f}, 0, 200, 600);
  EXPECT_GE(left.x, 200 * 0.95);
  EXPECT_LE(left.x, 200.0f);
  EXPECT_NEAR(detail::project(m, {0.0f, 0.1f, 0.9f}, 0, 200, 600).y / 600, 0.44, 0.005);
  // Without the chin there is no face frame.
  f.feature_points[*fapu::feature_point_index("2.1")].present = false;
  EXPECT_FALSE(face_frame(f).has_value());
}

// A background picture covers the frame the right way up, behind the mesh.
TEST_F(RenderTest, BackgroundPictureIsUprightAndBehind) {
  Image bg(8, 8);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 8; ++x) {
      uint8_t* p = &bg.rgba[(size_t(y) * 8 + x) * 4];
      p[0] = y < 4 ? 255 : 0;
      p[2] = y < 4 ? 0 : 255;
      p[3] = 255;
    }
  }
  DrawOptions o;
  o.background_image = &bg;
  const Image im = render(testing::make_sphere(20, 40), o);
  const uint8_t* top = im.pixel(2, 2);
  const uint8_t* bottom = im.pixel(2, kHeight - 3);
  EXPECT_GT(top[0], 200);
  EXPECT_LT(top[2], 50);
  EXPECT_GT(bottom[2], 200);
  EXPECT_LT(bottom[0], 50);
  const uint8_t* centre = im.pixel(kWidth / 2, kHeight / 2);  // the sphere, lit grey-white
  EXPECT_GT(centre[1], 60);
  // A picture with no pixels is a usage error.
  Image empty;
  o.background_image = &empty;
  EXPECT_FALSE(renderer_->draw({}, {}, o, context_->target()).ok());
}

TEST_F(RenderTest, MarkersAndLabelsAppear) {
  const face::FaceModel sphere = testing::make_sphere(24, 48, false);
  const std::vector<Marker> markers = {
      {{0.0f, 0.0f, 0.1f}, {255, 0, 255, 255}, "2.1"},       // front centre: visible
      {{0.0f, 0.0f, -0.1f}, {0, 255, 255, 255}, "9.99"},     // back: hidden by the sphere
      {{0.0707f, 0.0707f, 0.0f}, {255, 255, 0, 255}, "ab"},  // upper right rim
  };
  DrawOptions o;
  o.markers = markers;
  const Image im = render(sphere, o);
  expect_golden(im, "sphere_markers");
  auto count = [&](int x0, int y0, int x1, int y1, auto pred) {
    int n = 0;
    for (int y = std::max(0, y0); y < std::min(im.height, y1); ++y) {
      for (int x = std::max(0, x0); x < std::min(im.width, x1); ++x) {
        n += pred(im.pixel(x, y)) ? 1 : 0;
      }
    }
    return n;
  };
  auto magenta = [](const uint8_t* p) { return p[0] > 200 && p[1] < 60 && p[2] > 200; };
  auto cyan = [](const uint8_t* p) { return p[0] < 60 && p[1] > 200 && p[2] > 200; };
  auto white = [](const uint8_t* p) { return p[0] > 240 && p[1] > 240 && p[2] > 240; };
  const int cx = kWidth / 2, cy = kHeight / 2;
  EXPECT_GT(count(cx - 4, cy - 4, cx + 5, cy + 5, magenta), 10);
  EXPECT_EQ(count(0, 0, kWidth, kHeight, cyan), 0);
  // The label "2.1" is white text to the right of the marker.
  EXPECT_GT(count(cx + 4, cy - 8, cx + 40, cy + 8, white), 15);

  DrawOptions all = o;
  all.hide_occluded_markers = false;
  const Image im2 = render(sphere, all);
  int cyan2 = 0;
  for (int y = 0; y < im2.height; ++y) {
    for (int x = 0; x < im2.width; ++x) {
      cyan2 += cyan(im2.pixel(x, y)) ? 1 : 0;
    }
  }
  EXPECT_GT(cyan2, 10);
}

TEST_F(RenderTest, VertexColorOverride) {
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  std::vector<uint8_t> colors(sphere.vertex_count() * 4);
  for (size_t v = 0; v < sphere.vertex_count(); ++v) {
    const bool top = sphere.positions[3 * v + 1] > 0;
    const uint8_t c[4] = {uint8_t(top ? 40 : 230), uint8_t(top ? 90 : 200), uint8_t(top ? 230 : 40),
                          255};
    std::copy(c, c + 4, &colors[4 * v]);
  }
  DrawOptions o;
  o.vertex_colors = colors;
  const Image im = render(sphere, o);
  expect_golden(im, "sphere_regions");
  const uint8_t* top = im.pixel(kWidth / 2, kHeight / 2 - 40);
  const uint8_t* bottom = im.pixel(kWidth / 2, kHeight / 2 + 40);
  EXPECT_GT(top[2], top[0] + 60);
  EXPECT_GT(bottom[0], bottom[2] + 60);
}

TEST_F(RenderTest, PositionsMoveThePicture) {
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  const Image neutral = render(sphere, DrawOptions{});
  // The camera frames the neutral box; moved positions move on screen.
  std::vector<float> moved = sphere.positions;
  for (size_t i = 0; i < moved.size(); i += 3) {
    moved[i] += 0.03f;
  }
  const Image shifted = render(sphere, DrawOptions{}, moved);
  const auto a = foreground_centroid(neutral, neutral.pixel(0, 0));
  const auto b = foreground_centroid(shifted, shifted.pixel(0, 0));
  EXPECT_GT(b[0], a[0] + 10);
  EXPECT_NEAR(b[1], a[1], 2);
  // Neutral positions passed explicitly give the same picture as an empty span.
  const Image explicit_neutral = render(sphere, DrawOptions{}, sphere.positions);
  EXPECT_EQ(explicit_neutral.rgba, neutral.rgba);
}

TEST_F(RenderTest, Deterministic) {
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  std::vector<Marker> markers = {{{0.0f, 0.05f, 0.09f}, {255, 0, 0, 255}, "3.5"}};
  DrawOptions o;
  o.markers = markers;
  o.camera.view = View::kThreeQuarter;
  const Image first = render(sphere, o);
  const Image second = render(sphere, o);
  EXPECT_EQ(first.rgba, second.rgba);
  // And through the one-call path, with its own context.
  auto still = render_still(sphere, {}, o, kWidth, kHeight);
  ASSERT_TRUE(still.ok()) << still.error().to_string();
  EXPECT_EQ(still->rgba, first.rgba);
}

TEST_F(RenderTest, FrameLoopDoesNotAllocate) {
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  ASSERT_TRUE(renderer_->set_face(sphere).ok());
  std::vector<float> positions = sphere.positions;
  std::vector<uint8_t> frame(size_t{kWidth} * kHeight * 4);
  const std::vector<Marker> markers = {{{0.0f, 0.0f, 0.1f}, {255, 0, 0, 255}, "2.1"},
                                       {{0.0f, 0.05f, 0.08f}, {0, 255, 0, 255}, "3.5"}};
  DrawOptions o;
  o.markers = markers;
  // The first frame sizes the buffers; later frames must reuse them.
  ASSERT_TRUE(renderer_->draw(positions, {}, o, context_->target()).ok());
  ASSERT_TRUE(context_->read_pixels(frame).ok());
  const long before = alloc_counter::allocations();
  for (int i = 0; i < 5; ++i) {
    positions[1] += 0.001f;
    o.camera.yaw_deg = float(i);
    const bool drawn = renderer_->draw(positions, {}, o, context_->target()).ok() &&
                       context_->read_pixels(frame).ok();
    if (!drawn) {
      break;
    }
  }
  EXPECT_EQ(alloc_counter::allocations() - before, 0);
}

// A front-facing quad at z = 0 and, nearer the camera and overlapping it, a quad turned
// away from the camera (a back face), as two parts; the back face is drawn first.
face::FaceModel back_face_in_front() {
  face::FaceModel f = testing::make_textured_quad();
  // Part 0 (vertices 0..3): move it forward and reverse its winding.
  for (int v = 0; v < 4; ++v) {
    f.positions[3 * v + 0] += 0.05f;
    f.positions[3 * v + 2] = 0.05f;
  }
  f.triangles = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7};
  return f;
}

// RendererSettings::front_faces_first (front-facing triangles first, the default) and
// vertex_reuse_order (then each group reordered for vertex reuse) against the face's own
// order: the same picture, bit for bit, with and without multisampling, for
// a closed mesh from several sides, a mesh seen from behind and a back face in front of a
// front face.
TEST(RendererPasses, FrontFacesFirstMatchesOnePassReference) {
  auto ctx = OffscreenContext::create(kWidth, kHeight, OffscreenBackend::kOsMesa);
  ASSERT_TRUE(ctx.ok()) << ctx.error().to_string();
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  const face::FaceModel quad = testing::make_textured_quad();
  const face::FaceModel mixed = back_face_in_front();
  struct Case {
    const face::FaceModel* face;
    float yaw;
  };
  const Case cases[] = {{&sphere, 0}, {&sphere, 70}, {&sphere, 200}, {&quad, 180},
                        {&quad, 30},  {&mixed, 0},   {&mixed, 25}};
  for (int samples : {1, 4}) {
    std::vector<Image> pictures[2];
    for (bool two_pass : {false, true}) {
      RendererSettings rs;
      rs.samples = samples;
      rs.front_faces_first = two_pass;
      rs.vertex_reuse_order = two_pass;  // the reference: the face's own order
      auto r = Renderer::create(ctx->get_proc_address(), rs);
      ASSERT_TRUE(r.ok()) << r.error().to_string();
      for (const Case& c : cases) {
        ASSERT_TRUE(r->set_face(*c.face).ok());
        DrawOptions o;
        o.camera.yaw_deg = c.yaw;
        ASSERT_TRUE(r->draw({}, {}, o, ctx->target()).ok());
        auto im = ctx->read_image();
        ASSERT_TRUE(im.ok());
        pictures[two_pass].push_back(std::move(*im));
      }
    }
    for (size_t i = 0; i < std::size(cases); ++i) {
      const ImageDiff d = compare_images(pictures[1][i], pictures[0][i], 0);
      EXPECT_EQ(d.pixels_over, 0) << "case " << i << ", " << samples << " samples: max diff "
                                  << d.max_abs_diff;
    }
  }
  // The mixed case really shows both quads: the back face's grey and the front quad's
  // green part colour.
  RendererSettings rs;
  rs.samples = 1;
  auto r = Renderer::create(ctx->get_proc_address(), rs);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->set_face(mixed).ok());
  ASSERT_TRUE(r->draw({}, {}, DrawOptions{}, ctx->target()).ok());
  auto im = ctx->read_image();
  ASSERT_TRUE(im.ok());
  int greenish = 0, light = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const uint8_t* p = im->pixel(x, y);
      greenish += p[1] > p[0] + 40 && p[1] > p[2] + 40;
      light += p[0] > 150 && p[1] > 150 && p[2] > 150;
    }
  }
  EXPECT_GT(greenish, 100);
  EXPECT_GT(light, 100);
}

// A part without a texture is drawn by the shader without the texture lookup; the picture
// equals the one of the same part with a white 1x1 texture, drawn with the lookup.
TEST_F(RenderTest, UntexturedPartMatchesWhiteTexture) {
  const face::FaceModel plain = testing::make_sphere(24, 48);
  face::FaceModel white = plain;
  face::Texture t;
  t.width = 1;
  t.height = 1;
  t.rgba = {255, 255, 255, 255};
  white.textures = {t};
  for (face::Part& p : white.parts) {
    p.texture = 0;
  }
  ASSERT_FALSE(white.parts.empty());
  DrawOptions o;
  o.camera.view = View::kThreeQuarter;
  const Image a = render(plain, o);
  const Image b = render(white, o);
  // The same colours up to rounding: an untextured matte part is lit per vertex
  // (colour x light interpolated), a textured one per pixel (each interpolated).
  const ImageDiff d = compare_images(a, b, 4);
  EXPECT_TRUE(d.same_size);
  EXPECT_LE(d.pixels_over, kWidth * kHeight / 1000) << "max " << d.max_abs_diff;
  EXPECT_LT(d.mean_abs_diff, 0.5);
}

// Without multisampling the renderer draws straight into a target that has a depth buffer
// (OffscreenContext's); the picture equals the one drawn into the renderer's own buffer and
// copied over (a target without a depth buffer).
TEST(RendererPasses, DirectDrawMatchesCopiedFrame) {
  auto ctx = OffscreenContext::create(kWidth, kHeight, OffscreenBackend::kOsMesa);
  ASSERT_TRUE(ctx.ok()) << ctx.error().to_string();
  ASSERT_TRUE(ctx->target().has_depth);
  RendererSettings rs;
  rs.samples = 1;
  auto r = Renderer::create(ctx->get_proc_address(), rs);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  ASSERT_TRUE(r->set_face(sphere).ok());
  const std::vector<Marker> markers = {{{0.0f, 0.05f, 0.09f}, {255, 0, 0, 255}, "3.5"}};
  DrawOptions o;
  o.markers = markers;
  o.camera.view = View::kThreeQuarter;
  ASSERT_TRUE(r->draw({}, {}, o, ctx->target()).ok());
  auto direct = ctx->read_image();
  ASSERT_TRUE(direct.ok());
  Target copied = ctx->target();
  copied.has_depth = false;
  ASSERT_TRUE(r->draw({}, {}, DrawOptions{}, ctx->target()).ok());  // something else first
  ASSERT_TRUE(r->draw({}, {}, o, copied).ok());
  auto via_copy = ctx->read_image();
  ASSERT_TRUE(via_copy.ok());
  EXPECT_EQ(direct->rgba, via_copy->rgba);
}

TEST_F(RenderTest, ReadPixelsIntoCallerBuffer) {
  const face::FaceModel sphere = testing::make_sphere(12, 24);
  ASSERT_TRUE(renderer_->set_face(sphere).ok());
  ASSERT_TRUE(renderer_->draw({}, {}, DrawOptions{}, context_->target()).ok());
  std::vector<uint8_t> buffer(size_t{kWidth} * kHeight * 4);
  ASSERT_TRUE(context_->read_pixels(buffer).ok());
  auto image = context_->read_image();
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(buffer, image->rgba);
  std::vector<uint8_t> small(16);
  const Status s = context_->read_pixels(small);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::kUsage);
}

TEST_F(RenderTest, RejectsBadFaces) {
  const face::FaceModel good = testing::make_sphere(6, 8);
  auto expect_invalid = [&](face::FaceModel f, const char* what) {
    const Status s = renderer_->set_face(f);
    ASSERT_FALSE(s.ok()) << what;
    EXPECT_FALSE(s.error().message.empty());
    // A failed set_face leaves no face to draw.
    EXPECT_FALSE(renderer_->draw({}, {}, DrawOptions{}, context_->target()).ok()) << what;
  };
  face::FaceModel f = good;
  f.triangles[4] = 100000;
  expect_invalid(f, "index out of range");
  f = good;
  f.positions.pop_back();
  expect_invalid(f, "positions not #V by 3");
  f = good;
  f.colors.resize(7);
  expect_invalid(f, "colors size");
  f = good;
  f.uvs.resize(3);
  expect_invalid(f, "uvs size");
  f = good;
  f.triangles.clear();
  expect_invalid(f, "no triangles");
  f = good;
  f.parts[0].triangle_count += 1;
  expect_invalid(f, "part range");
  f = good;
  f.parts[0].texture = 3;
  expect_invalid(f, "texture index");
  f = good;
  f.textures.push_back(face::Texture{4, 4, std::vector<uint8_t>(10)});
  expect_invalid(f, "texture bytes");
  f = good;
  f.positions[5] = std::nanf("");
  expect_invalid(f, "NaN position");
  expect_invalid(face::FaceModel{}, "empty face");
}

TEST_F(RenderTest, RejectsBadDrawArguments) {
  const face::FaceModel sphere = testing::make_sphere(6, 8);
  ASSERT_TRUE(renderer_->set_face(sphere).ok());
  const std::vector<float> short_positions(6, 0.0f);
  Status s = renderer_->draw(short_positions, {}, DrawOptions{}, context_->target());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::kUsage);
  s = renderer_->draw({}, short_positions, DrawOptions{}, context_->target());
  EXPECT_FALSE(s.ok());
  DrawOptions o;
  const std::vector<uint8_t> colors(5);
  o.vertex_colors = colors;
  EXPECT_FALSE(renderer_->draw({}, {}, o, context_->target()).ok());
  EXPECT_FALSE(renderer_->draw({}, {}, DrawOptions{}, Target{0, 0, 0, true}).ok());
}

TEST(Offscreen, RejectsBadSizes) {
  for (auto [w, h] : {std::pair{0, 10}, std::pair{10, -1}, std::pair{kMaxOffscreenSide + 1, 10}}) {
    auto ctx = OffscreenContext::create(w, h);
    ASSERT_FALSE(ctx.ok());
    EXPECT_EQ(ctx.error().kind, ErrorKind::kUsage);
  }
}

TEST(Offscreen, EglBackendMatchesOsMesa) {
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  auto egl = OffscreenContext::create(kWidth, kHeight, OffscreenBackend::kEgl);
  ASSERT_TRUE(egl.ok()) << egl.error().to_string();
  EXPECT_STREQ(egl->backend_name(), "egl");
  auto r = Renderer::create(egl->get_proc_address());
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  ASSERT_TRUE(r->set_face(sphere).ok());
  ASSERT_TRUE(r->draw({}, {}, DrawOptions{}, egl->target()).ok());
  auto im = egl->read_image();
  ASSERT_TRUE(im.ok());
  expect_golden(*im, "sphere_front");
}

// A helper thread creates the context, compiles the shaders, uploads the face and draws
// once, then releases it; the drawing thread takes it over (m4face render's start-up).
// Both backends; the picture is the golden one.
TEST(Offscreen, ContextHandedOverToAnotherThread) {
  const face::FaceModel sphere = testing::make_sphere(24, 48);
  for (OffscreenBackend backend : {OffscreenBackend::kOsMesa, OffscreenBackend::kEgl}) {
    std::optional<OffscreenContext> ctx;
    std::optional<Renderer> renderer;
    std::thread helper([&] {
      auto c = OffscreenContext::create(kWidth, kHeight, backend);
      ASSERT_TRUE(c.ok()) << c.error().to_string();
      ctx.emplace(std::move(*c));
      auto r = Renderer::create(ctx->get_proc_address());
      ASSERT_TRUE(r.ok()) << r.error().to_string();
      renderer.emplace(std::move(*r));
      ASSERT_TRUE(renderer->set_face(sphere).ok());
      ASSERT_TRUE(renderer->draw({}, {}, DrawOptions{}, ctx->target()).ok());
      EXPECT_TRUE(ctx->read_image().ok());
      ASSERT_TRUE(ctx->release_current().ok());
    });
    helper.join();
    ASSERT_TRUE(ctx && renderer);
    ASSERT_TRUE(ctx->make_current().ok());
    ASSERT_TRUE(renderer->draw({}, {}, DrawOptions{}, ctx->target()).ok());
    auto im = ctx->read_image();
    ASSERT_TRUE(im.ok());
    expect_golden(*im, "sphere_front");
  }
}

TEST(DistinctColor, SixteenDifferentOpaqueColorsThatCycle) {
  for (int i = 0; i < 16; ++i) {
    EXPECT_EQ(distinct_color(i)[3], 255);
    EXPECT_EQ(distinct_color(i), distinct_color(i + 16));
    EXPECT_EQ(distinct_color(i), distinct_color(i - 16));
    for (int j = 0; j < i; ++j) {
      const auto a = distinct_color(i), b = distinct_color(j);
      EXPECT_GT(std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]), 40)
          << i << " " << j;
    }
  }
}

TEST(ViewNames, RoundTrip) {
  for (View v : {View::kFront, View::kSide, View::kThreeQuarter, View::kBust}) {
    EXPECT_EQ(parse_view(view_name(v)), v);
  }
  EXPECT_FALSE(parse_view("top").has_value());
}

}  // namespace
}  // namespace m4face::render
