// Pictures of the driver at work, rendered headless into the build folder:
//   <build>/drive_pictures/visemes_expressions.png: the default head (or the face file
//     named by $M4FACE_TEST_FACE; the procedural head when neither loads) showing the 15 visemes
//     and 7 expressions at full intensity, labelled;
//   <build>/drive_pictures/samples.png: every sample in ../shared/samples at its most
//     expressive frame (largest total |FAP| of the resolved values), labelled.
// The checks are coarse (every picture differs from the neutral one around the face);
// the pictures are for people to look at.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/high_level.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/procedural_head.h"
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"

namespace m4face::drive {
namespace {

namespace fs = std::filesystem;
constexpr int kTile = 360;

struct Head {
  face::FaceModel face;
  std::unique_ptr<Driver> driver;
  render::Box frame;
  bool is_default = false;
};

Head& head() {
  static Head* h = [] {
    auto* x = new Head;
    // M4FACE_TEST_FACE names another face file (e.g. a default head built elsewhere).
    const char* other = std::getenv("M4FACE_TEST_FACE");
    auto f = other ? face::load_face(other) : face::load_default_face();
    x->is_default = f.ok();
    x->face = f.ok() ? std::move(*f) : face::make_procedural_head();
    auto d = Driver::create(x->face);
    if (d.ok()) x->driver = std::move(*d);
    // Frame the feature points (the face, brows to chin, ear to ear), with a margin.
    std::array<float, 3> lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
    for (const face::FeaturePoint& p : x->face.feature_points) {
      if (!p.present) continue;
      const double c[3] = {p.position.x, p.position.y, p.position.z};
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], static_cast<float>(c[k]));
        hi[k] = std::max(hi[k], static_cast<float>(c[k]));
      }
    }
    x->frame.min = lo;
    x->frame.max = hi;
    return x;
  }();
  return *h;
}

fs::path out_dir() {
  fs::path d = fs::path(M4FACE_BINARY_DIR) / "drive_pictures";
  fs::create_directories(d);
  return d;
}

// One labelled tile of the head deformed by `values`.
render::Image tile(const FapValues& values, const std::string& label) {
  Head& h = head();
  std::vector<float> pos(h.face.positions.size());
  h.driver->apply(values, pos, {});
  render::DrawOptions opt;
  opt.camera.frame = h.frame;
  opt.camera.zoom = 1.1f;
  opt.hide_occluded_markers = false;
  render::Marker m;
  // Top left of the picture: towards the face's right (-x), at the top, in front.
  m.position = {h.frame.min[0], 0.1f * h.frame.min[1] + 0.9f * h.frame.max[1], h.frame.max[2]};
  m.color = {255, 220, 80, 255};
  m.label = label;
  opt.markers = std::span<const render::Marker>(&m, 1);
  opt.marker_radius_px = 3;
  opt.label_scale = 2;
  auto img = render::render_still(h.face, pos, opt, kTile, kTile);
  EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().to_string());
  return img.ok() ? std::move(*img) : render::Image(kTile, kTile);
}

render::Image sheet(const std::vector<render::Image>& tiles, int columns) {
  const int rows = (static_cast<int>(tiles.size()) + columns - 1) / columns;
  render::Image s(columns * kTile, rows * kTile);
  for (size_t i = 0; i < s.rgba.size(); i += 4) {
    s.rgba[i] = 51;
    s.rgba[i + 1] = 54;
    s.rgba[i + 2] = 59;
    s.rgba[i + 3] = 255;
  }
  for (size_t i = 0; i < tiles.size(); ++i) {
    const int ox = static_cast<int>(i % columns) * kTile,
              oy = static_cast<int>(i / columns) * kTile;
    for (int y = 0; y < kTile; ++y)
      std::copy_n(&tiles[i].rgba[static_cast<size_t>(y) * kTile * 4], kTile * 4,
                  &s.rgba[(static_cast<size_t>(oy + y) * s.width + ox) * 4]);
  }
  return s;
}

double difference(const render::Image& a, const render::Image& b) {
  return render::compare_images(a, b, 8).pixels_over / static_cast<double>(a.width * a.height);
}

TEST(Pictures, VisemesAndExpressionsContactSheet) {
  Head& h = head();
  ASSERT_TRUE(h.driver);
  if (!h.is_default) std::cerr << "default head not built: drawing the procedural head\n";
  const HighLevelTable& t = HighLevelTable::standard();
  std::vector<render::Image> tiles;
  for (const fapu::VisemeInfo& v : fapu::visemes())
    tiles.push_back(tile(t.visemes[v.number],
                         "viseme " + std::to_string(v.number) + " " + std::string(v.name)));
  for (const fapu::ExpressionInfo& e : fapu::expressions())
    tiles.push_back(tile(t.expressions[e.number], std::string(e.name)));
  const fs::path path = out_dir() / "visemes_expressions.png";
  ASSERT_TRUE(render::write_png(path.string(), sheet(tiles, 6)).ok());
  std::cerr << "wrote " << path << "\n";
  // Each non-neutral entry changes the picture of the neutral face (viseme 0).
  for (size_t i = 1; i < tiles.size(); ++i)
    if (i != fapu::kNumVisemes) {
      EXPECT_GT(difference(tiles[0], tiles[i]), 0.001) << i;
    }
}

TEST(Pictures, SamplesAtTheirMostExpressiveFrame) {
  const fs::path dir = fs::path(M4FACE_SHARED_DIR) / "samples";
  if (!fs::exists(dir)) GTEST_SKIP() << "no " << dir;
  Head& h = head();
  ASSERT_TRUE(h.driver);
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().extension() == ".fap") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<render::Image> tiles;
  const render::Image neutral = tile(FapValues{}, "neutral");
  for (const fs::path& file : files) {
    auto stream = codec::open_fap_stream(file.string());
    ASSERT_TRUE(stream.ok()) << stream.error().to_string();
    FapResolver resolver;
    codec::FapFrame frame;
    FapValues v, best;
    double best_total = -1;
    int64_t index = 0, best_index = 0;
    for (;; ++index) {
      auto more = (*stream)->next(frame);
      ASSERT_TRUE(more.ok()) << more.error().to_string();
      if (!*more) break;
      resolver.resolve(frame, v);
      double total = 0;
      for (double x : v.value) total += std::abs(x);
      if (total > best_total) best_total = total, best = v, best_index = index;
    }
    const std::string label = file.parent_path().filename().string() + "/" + file.stem().string() +
                              " frame " + std::to_string(best_index);
    tiles.push_back(tile(best, label));
    EXPECT_GT(difference(neutral, tiles.back()), 0.001) << file;
  }
  const fs::path path = out_dir() / "samples.png";
  ASSERT_TRUE(render::write_png(path.string(), sheet(tiles, 6)).ok());
  std::cerr << "wrote " << path << "\n";
}

}  // namespace
}  // namespace m4face::drive
