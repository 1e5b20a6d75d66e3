// `m4face check --report DIR` for a small face, opened in a real browser: the report of a
// few FAPs of the procedural head (one of them driven with its sign flipped, so there are
// failures to show) is written by the command's write_report(), with its pictures, and
// headless chromium loads index.html from disk and takes a screenshot, which must show
// the page, the verdict and the pictures. Skips only when chromium is not installed.
//
// The FaceCheck here is built from measures of this test's own (the feature point along
// the FAP's axis, NaN, flipped skin triangles with and without the fold guard), standing
// in for conformance::check_face (conformance/face.h): what is tested is the report, not
// the checks.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "cmd_player_check.h"
#include "cmd_player_check_face_report.h"
#include "command.h"
#include "m4face/conformance/html_report.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/high_level.h"
#include "m4face/face/procedural_head.h"
#include "m4face/face/vec3.h"
#include "m4face/render/image.h"

namespace m4face::cli {
// The program's main.cpp defines this; the test links the report's source file alone.
int fail(const std::string& command, const std::string& message) {
  std::cerr << "m4face " << command << ": " << message << "\n";
  return kExitFailure;
}
}  // namespace m4face::cli

namespace m4face {
namespace {

namespace fs = std::filesystem;
using face::operator-;

constexpr int kFlippedFap = 31;  // raise_l_i_eyebrow, driven the wrong way

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

drive::DriverSettings flipped_settings() {
  drive::DriverSettings settings;
  for (double& a : settings.routing[kFlippedFap - 1].axis) a = -a;
  return settings;
}

struct Fixture {
  face::FaceModel face = face::make_procedural_head();
  std::unique_ptr<drive::Driver> driver, unguarded;
};

Fixture& fixture() {
  static Fixture* f = [] {
    auto* x = new Fixture;
    drive::DriverSettings settings = flipped_settings();
    if (auto d = drive::Driver::create(x->face, settings); d.ok()) x->driver = std::move(*d);
    settings.deform.fold_guard = false;
    if (auto d = drive::Driver::create(x->face, settings); d.ok()) x->unguarded = std::move(*d);
    return x;
  }();
  return *f;
}

// Skin triangles whose normal turned by 90 degrees or more from the neutral one.
int flipped_triangles(const face::FaceModel& f, const std::vector<float>& pos) {
  const auto normal = [](const float* p, const uint32_t* t) {
    const face::Vec3 a = face::vertex(p, t[0]);
    return face::cross(face::vertex(p, t[1]) - a, face::vertex(p, t[2]) - a);
  };
  int n = 0;
  for (const face::Part& part : f.parts) {
    if (part.kind != face::PartKind::kSkin) continue;
    for (uint32_t t = part.first_triangle; t < part.first_triangle + part.triangle_count; ++t) {
      const uint32_t* tri = &f.triangles[3 * t];
      const auto n0 = normal(f.positions.data(), tri), n1 = normal(pos.data(), tri);
      n += face::dot(n0, n1) <= 0 ? 1 : 0;
    }
  }
  return n;
}

// FAPs 3, 19 and 31 at eight values up to their range (i_max): the feature point's
// displacement along the FAP's standard axis against value x FAPU (mm), NaN, and at the
// limits the flipped skin triangles (with the fold guard, the verdict, and without); the
// curves and the poses (each FAP at its two limits, failing first, then a viseme and two
// expressions at full intensity) as conformance/face.h's check_face gives them.
conformance::FaceCheck sample_check(drive::Driver& driver, drive::Driver& unguarded) {
  const face::FaceModel& f = driver.face();
  conformance::FaceCheck check;
  conformance::Report& report = check.report;
  report.subject = "procedural head";
  report.kind = "face";
  report.notes.push_back("fold guard on (the verdict); FAP " + std::to_string(kFlippedFap) +
                         " driven with its sign flipped on purpose");
  std::vector<float> pos(f.positions.size());
  const double fractions[] = {-1, -0.5, -0.125, -1.0 / 64, 1.0 / 64, 0.125, 0.5, 1};
  std::vector<conformance::Pose> fap_poses;
  for (int fap : {3, 19, kFlippedFap}) {
    const drive::Route& route = drive::standard_routing()[static_cast<size_t>(fap - 1)];
    const face::FeaturePoint& fp = f.feature_points[static_cast<size_t>(route.feature_point)];
    const double fapu_mm = f.fapus.get(route.unit) * f.unit_mm;
    const std::string name(fapu::fap(fap).name);
    const std::string item = "FAP " + std::to_string(fap) + " " + name;
    conformance::FapCurve curve;
    curve.fap = fap;
    curve.name = name;
    curve.unit = "mm";
    for (double frac : fractions) {
      const double v = frac * fapu::fap(fap).i_max;
      drive::FapValues values;
      values.at(fap) = v;
      driver.apply(values, pos, {});
      const size_t k = static_cast<size_t>(fp.vertex);
      double along = 0;
      bool finite = true;
      for (size_t a = 0; a < 3; ++a)
        along += (pos[3 * k + a] - f.positions[3 * k + a]) * route.axis[a];
      for (float p : pos) finite = finite && std::isfinite(p);
      conformance::Check m;
      m.id = "fap.motion";
      m.group = "FAP motion";
      m.item = item;
      m.fap = fap;
      m.value = v;
      m.expected = route.unidirectional && v < 0 ? 0 : v * fapu_mm;
      m.measured = along * f.unit_mm;
      m.tolerance = std::max(0.02 * std::abs(m.expected), 0.02 * 1024 * fapu_mm);
      m.unit = "mm";
      m.pass = std::abs(m.measured - m.expected) <= m.tolerance;
      if (!m.pass)
        m.message = "feature point moved " + std::to_string(m.measured) + " mm along the axis";
      report.add(m);
      const bool limit = std::abs(frac) == 1;
      conformance::Check fold;
      if (limit) {
        fold.id = "fap.folds";
        fold.group = "No folded skin at the limits";
        fold.item = item;
        fold.fap = fap;
        fold.value = v;
        fold.expected = 0;
        fold.measured = flipped_triangles(f, pos);
        fold.tolerance = 0;
        fold.pass = fold.measured == 0;
        report.add(fold);
      }
      conformance::Check n;
      n.id = "fap.finite";
      n.group = "No NaN";
      n.item = item;
      n.fap = fap;
      n.value = v;
      n.pass = finite;
      report.add(n);
      conformance::FapSample sample;
      sample.value = v;
      sample.expected = m.expected;
      sample.measured = m.measured;
      sample.pass = m.pass && n.pass && (!limit || fold.pass);
      if (limit) {
        sample.folds = static_cast<int>(fold.measured);
        std::vector<float> raw(pos.size());
        unguarded.apply(values, raw, {});
        sample.folds_unguarded = flipped_triangles(f, raw);
      }
      curve.pass = curve.pass && sample.pass;
      curve.samples.push_back(sample);
      if (limit) {
        conformance::Pose pose;
        pose.kind = "fap";
        pose.fap = fap;
        pose.value = v;
        pose.values = values;
        pose.pass = sample.pass;
        pose.label = item + " = " + std::to_string(static_cast<int>(v));
        fap_poses.push_back(pose);
      }
    }
    check.faps.push_back(curve);
  }
  std::stable_partition(fap_poses.begin(), fap_poses.end(),
                        [](const conformance::Pose& p) { return !p.pass; });
  check.poses = fap_poses;
  conformance::Pose viseme;
  viseme.kind = "viseme";
  viseme.number = 1;
  viseme.label = "viseme 1 PP";
  codec::Viseme vis;
  vis.select1 = 1;
  vis.blend = 63;
  drive::add_viseme(drive::HighLevelTable::standard(), vis, viseme.values);
  check.poses.push_back(viseme);
  for (int e : {1, 6}) {
    conformance::Pose expr;
    expr.kind = "expression";
    expr.number = e;
    expr.label = "expression " + std::to_string(e) + " " +
                 std::string(fapu::expressions()[static_cast<size_t>(e)].name);
    codec::Expression ex;
    ex.select1 = e;
    ex.intensity1 = 63;
    drive::add_expression(drive::HighLevelTable::standard(), ex, expr.values);
    check.poses.push_back(expr);
  }
  conformance::Check na;
  na.id = "fap.applicable";
  na.group = "FAPs applicable";
  na.item = "FAP 2 expression";
  na.fap = 2;
  na.applicable = false;
  na.message = "high-level FAP: checked through the expressions";
  report.add(na);
  return check;
}

class ReportFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::path(M4FACE_BINARY_DIR) / "test_output" / "conformance_report" / info->name();
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  // Nothing but `expected` is left in the folder: no temporary folders.
  void expect_only(const std::set<std::string>& expected) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(root_)) names.insert(e.path().filename().string());
    EXPECT_EQ(names, expected);
  }
  fs::path root_;
};

bool has_chromium() {
  return std::system("command -v chromium > /dev/null 2>&1") == 0;
}

TEST_F(ReportFolder, WritesThePageAndEveryPicture) {
  Fixture& fx = fixture();
  ASSERT_TRUE(fx.driver && fx.unguarded);
  const conformance::FaceCheck check = sample_check(*fx.driver, *fx.unguarded);
  ASSERT_GT(check.report.failed(), 0);  // the flipped FAP
  cli::CheckOptions opts;
  opts.report_dir = (root_ / "report").string();
  opts.quiet = true;
  ASSERT_EQ(cli::write_face_report(opts, check, fx.face, flipped_settings()), cli::kExitOk);
  expect_only({"report"});
  const fs::path dir = root_ / "report";
  const std::string html = slurp(dir / "index.html");
  EXPECT_NE(html.find("</html>"), std::string::npos);
  // Every picture the page shows exists, full size and thumbnail: the neutral face, 3
  // FAPs x 2 limits, a viseme and two expressions.
  const std::regex src(
      R"re(<a href="(img/[a-z0-9_]+\.png)"><img src="(img/[a-z0-9_]+_small\.png)")re");
  std::set<std::string> files;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator();
       ++it) {
    const std::string full = (*it)[1], small = (*it)[2];
    files.insert(full);
    auto a = render::read_png((dir / full).string());
    auto b = render::read_png((dir / small).string());
    ASSERT_TRUE(a.ok()) << full;
    ASSERT_TRUE(b.ok()) << small;
    EXPECT_EQ(a->width, 360);
    EXPECT_EQ(b->width, 120);
    EXPECT_EQ(b->height, 120);
  }
  EXPECT_EQ(files,
            (std::set<std::string>{"img/neutral.png", "img/fap3_min.png", "img/fap3_max.png",
                                   "img/fap19_min.png", "img/fap19_max.png", "img/fap31_min.png",
                                   "img/fap31_max.png", "img/viseme1.png", "img/expression1.png",
                                   "img/expression6.png"}));
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir / "img")) n += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(n, 2 * files.size());  // nothing else
  auto neutral = render::read_png((dir / "img/neutral.png").string());
  ASSERT_TRUE(neutral.ok());
  for (const std::string& f : files) {
    if (f == "img/neutral.png") continue;
    auto img = render::read_png((dir / f).string());
    // Posed (and framed on what moves): not the neutral picture.
    EXPECT_GT(render::compare_images(*neutral, *img, 8).pixels_over, 1000) << f;
  }
  // The eyelid's two limits differ: wide open and closed.
  auto lo = render::read_png((dir / "img/fap19_min.png").string());
  auto hi = render::read_png((dir / "img/fap19_max.png").string());
  ASSERT_TRUE(lo.ok() && hi.ok());
  EXPECT_GT(render::compare_images(*lo, *hi, 8).pixels_over, 200);
  // The failing FAP comes first.
  EXPECT_LT(html.find("id=\"fap31\""), html.find("id=\"fap3\""));
}

TEST_F(ReportFolder, ReplacesAFormerReportWhole) {
  conformance::Report report;
  report.subject = "s";
  report.kind = "stream";
  conformance::Check c;
  c.group = "g";
  report.add(c);
  cli::CheckOptions opts;
  opts.report_dir = (root_ / "report").string() + "/";
  opts.quiet = true;
  ASSERT_EQ(cli::write_report(opts, report), cli::kExitOk);
  fs::create_directories(root_ / "report" / "img");
  std::ofstream(root_ / "report" / "img" / "stale.png") << "x";
  ASSERT_EQ(cli::write_report(opts, report), cli::kExitOk);
  EXPECT_TRUE(fs::exists(root_ / "report" / "index.html"));
  EXPECT_FALSE(fs::exists(root_ / "report" / "img" / "stale.png"));
  expect_only({"report"});
}

TEST_F(ReportFolder, NeverReplacesAnythingElse) {
  conformance::Report report;
  report.subject = "s";
  report.kind = "stream";
  cli::CheckOptions opts;
  opts.quiet = true;
  fs::create_directories(root_ / "mine");
  std::ofstream(root_ / "mine" / "notes.txt") << "keep me";
  std::ofstream(root_ / "file") << "keep me too";
  opts.report_dir = (root_ / "mine").string();
  EXPECT_EQ(cli::write_report(opts, report), cli::kExitFailure);
  opts.report_dir = (root_ / "file").string();
  EXPECT_EQ(cli::write_report(opts, report), cli::kExitFailure);
  opts.report_dir = ".";
  EXPECT_EQ(cli::write_report(opts, report), cli::kExitFailure);
  EXPECT_EQ(slurp(root_ / "mine" / "notes.txt"), "keep me");
  EXPECT_EQ(slurp(root_ / "file"), "keep me too");
  expect_only({"mine", "file"});
}

// When the pictures cannot be made (here: a part names a texture the face does not have,
// which the renderer refuses), the command fails, leaves no temporary folder and keeps
// the former report.
TEST_F(ReportFolder, AFailureLeavesTheFormerReportAlone) {
  conformance::Report report;
  report.subject = "s";
  report.kind = "face";
  cli::CheckOptions opts;
  opts.report_dir = (root_ / "report").string();
  opts.quiet = true;
  ASSERT_EQ(cli::write_report(opts, report), cli::kExitOk);
  const std::string before = slurp(root_ / "report" / "index.html");
  conformance::FaceCheck check;
  check.report = report;
  check.report.subject = "broken";
  conformance::Pose pose;
  pose.kind = "fap";
  pose.fap = 3;
  pose.value = 100;
  pose.values.at(3) = 100;
  check.poses.push_back(pose);
  face::FaceModel broken = face::make_procedural_head();
  broken.parts[0].texture = 7;
  EXPECT_EQ(cli::write_face_report(opts, check, broken, {}), cli::kExitFailure);
  EXPECT_EQ(slurp(root_ / "report" / "index.html"), before);
  expect_only({"report"});
}

// The screenshot is kept in the build tree (test_output/conformance_report/...) to look at.
TEST_F(ReportFolder, OpensInHeadlessChromium) {
  if (!has_chromium()) GTEST_SKIP() << "chromium is not installed (apt-get install chromium)";
  Fixture& fx = fixture();
  ASSERT_TRUE(fx.driver && fx.unguarded);
  const conformance::FaceCheck check = sample_check(*fx.driver, *fx.unguarded);
  cli::CheckOptions opts;
  opts.report_dir = (root_ / "report").string();
  opts.quiet = true;
  ASSERT_EQ(cli::write_face_report(opts, check, fx.face, flipped_settings()), cli::kExitOk);
  const fs::path index = fs::absolute(root_ / "report" / "index.html");
  const fs::path shot = root_ / "screenshot.png";
  const fs::path profile = root_ / "profile";
  fs::create_directories(profile);
  const std::string cmd =
      "timeout 180 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync "
      "--disable-dev-shm-usage --hide-scrollbars --user-data-dir=" +
      quote(profile.string()) + " --screenshot=" + quote(shot.string()) +
      " --window-size=1200,1600 " + quote("file://" + index.string()) + " > " +
      quote((root_ / "chromium.log").string()) + " 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_EQ(rc, 0) << cmd << "\n" << slurp(root_ / "chromium.log");
  auto img = render::read_png(shot.string());
  ASSERT_TRUE(img.ok()) << slurp(root_ / "chromium.log");
  EXPECT_EQ(img->width, 1200);
  EXPECT_EQ(img->height, 1600);
  // Not blank: many colours, text and boxes on most rows; the red FAIL verdict; and the
  // pictures loaded (the renderer's dark grey background, which nothing else in the page
  // uses: a missing picture shows as a small broken-image icon).
  std::set<uint32_t> colours;
  int64_t ink = 0, red = 0, picture = 0;
  const auto near = [](const uint8_t* p, int r, int g, int b, int tol) {
    return std::abs(p[0] - r) <= tol && std::abs(p[1] - g) <= tol && std::abs(p[2] - b) <= tol;
  };
  for (int y = 0; y < img->height; ++y)
    for (int x = 0; x < img->width; ++x) {
      const uint8_t* p = img->pixel(x, y);
      colours.insert(static_cast<uint32_t>(p[0] >> 3) << 10 |
                     static_cast<uint32_t>(p[1] >> 3) << 5 | (p[2] >> 3));
      if (!near(p, 255, 255, 255, 6)) ++ink;
      if (near(p, 0xcf, 0x22, 0x2e, 24)) ++red;
      if (near(p, 51, 54, 59, 3)) ++picture;
    }
  const double pixels = static_cast<double>(img->width) * img->height;
  EXPECT_GT(colours.size(), 200u);
  EXPECT_GT(ink / pixels, 0.05);
  EXPECT_GT(red, 500);
  EXPECT_GT(picture, 20000);
  std::cout << "screenshot: " << fs::absolute(shot).string() << "\n";
}

}  // namespace
}  // namespace m4face
