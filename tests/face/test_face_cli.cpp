// `m4face face` through the program: the report, the JSON keys, pictures, errors.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "../conformance/test_faces.h"
#include "m4face/face/face_loader.h"
#include "m4face/render/image.h"

namespace {

struct CliRun {
  int code = -1;
  std::string out;
};

CliRun run(const std::string& args) {
  CliRun r;
  const std::string cmd = std::string(M4FACE_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

bool have_default_head() {
  return m4face::face::load_default_face().ok();
}

TEST(FaceCli, JsonReportOfTheDefaultHead) {
  if (!have_default_head()) GTEST_SKIP() << "default head not built";
  const CliRun r = run("face --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"vertices", "triangles", "parts", "unit_mm", "fapu0_mm", "feature_points",
                        "feature_points_missing", "regions"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["unit_mm"].get<double>(), 1000);
  EXPECT_EQ(j["feature_points"].size(), 84u);
  EXPECT_TRUE(j["feature_points_missing"].empty());
  for (const char* u : {"IRISD0", "ES0", "ENS0", "MNS0", "MW0"})
    EXPECT_GT(j["fapu0_mm"][u].get<double>(), 5) << u;
  const auto& fp = j["feature_points"]["3.5"];
  EXPECT_EQ(fp["part"], "eye_left");
  EXPECT_TRUE(fp["vertex"].is_number_integer());
  EXPECT_EQ(fp["position"].size(), 3u);
  EXPECT_TRUE(j["feature_points"]["7.1"]["vertex"].is_null());
  size_t total = 0;
  for (const auto& [name, n] : j["regions"].items()) total += n.get<size_t>();
  EXPECT_EQ(total, j["vertices"].get<size_t>());
  size_t in_parts = 0;
  for (const auto& [name, n] : j["parts"].items()) in_parts += n.get<size_t>();
  EXPECT_EQ(in_parts, j["vertices"].get<size_t>());
}

TEST(FaceCli, TextReportAndMissingPointsOfABareMesh) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("m4face_cli_face_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto obj = (dir / "q.obj").string();
  FILE* f = fopen(obj.c_str(), "w");
  fputs("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", f);
  fclose(f);
  const CliRun r = run("face --face " + obj + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto brace = r.out.find('{');
  ASSERT_NE(brace, std::string::npos);
  const auto j = nlohmann::json::parse(r.out.substr(brace));
  EXPECT_EQ(j["feature_points_missing"].size(), 84u);
  EXPECT_EQ(j["vertices"], 3);
  const CliRun t = run("face --face " + obj);
  EXPECT_EQ(t.code, 0);
  EXPECT_NE(t.out.find("missing: 2.1"), std::string::npos) << t.out;
  std::filesystem::remove_all(dir);
}

TEST(FaceCli, Pictures) {
  if (!have_default_head()) GTEST_SKIP() << "default head not built";
  const auto dir =
      std::filesystem::temp_directory_path() / ("m4face_cli_png_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const char* show : {"neutral", "feature-points", "regions"}) {
    const std::string out = (dir / (std::string(show) + ".png")).string();
    const CliRun r = run(std::string("face --png ") + out + " --show " + show +
                         " --size 160x120 --view three-quarter");
    if (r.code != 0 && r.out.find("GL") != std::string::npos)
      GTEST_SKIP() << "no headless GL: " << r.out;
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_GT(std::filesystem::file_size(out), 1000u) << show;
  }
  // The camera options and a background colour: the corner is the colour.
  const std::string bust = (dir / "bust.png").string();
  const CliRun b = run("face --png " + bust +
                       " --size 160x120 --camera bust --yaw 10 --pitch 5 --background '#20a040'");
  ASSERT_EQ(b.code, 0) << b.out;
  auto im = m4face::render::read_png(bust);
  ASSERT_TRUE(im.ok());
  EXPECT_EQ(im->pixel(0, 0)[0], 0x20);
  EXPECT_EQ(im->pixel(0, 0)[1], 0xa0);
  EXPECT_EQ(im->pixel(0, 0)[2], 0x40);
  std::filesystem::remove_all(dir);
}

TEST(FaceCli, Errors) {
  CliRun r = run("face --face /nonexistent/face.json");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("/nonexistent/face.json"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no such file"), std::string::npos) << r.out;
  if (!have_default_head()) return;
  r = run("face --png /tmp/x.png --size 12by3");
  EXPECT_EQ(r.code, 2) << r.out;
  r = run("face --png /tmp/x.png --show sideways");
  EXPECT_EQ(r.code, 2) << r.out;
  r = run("face --png /tmp/x.png --view top");
  EXPECT_EQ(r.code, 2) << r.out;
  r = run("face --png /tmp/x.png --camera top");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--camera must be front, three-quarter, side or bust"), std::string::npos)
      << r.out;
  r = run("face --png /tmp/x.png --pitch 120");
  EXPECT_EQ(r.code, 2) << r.out;
  r = run("face --png /tmp/x.png --background '#12345'");
  EXPECT_EQ(r.code, 2) << r.out;
  r = run("face --png /tmp/x.png --background /nonexistent/bg.png");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("/nonexistent/bg.png"), std::string::npos) << r.out;
  r = run("face --png /nonexistent-dir/x.png --size 64x48");
  EXPECT_EQ(r.code, 1) << r.out;
}

// A skin-only face file is completed by default and listed under `completed`;
// --no-complete leaves it as its files are. The default head lacks nothing.
TEST(FaceCli, CompletedPartsAreListedAndNoCompleteLeavesThemOut) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("m4face_cli_complete_" + std::to_string(::getpid()));
  m4face::conformance::testing::WriteOptions o;
  o.skin_only = true;
  const std::string face = m4face::conformance::testing::write_face(
      m4face::face::make_procedural_head(), dir.string(), o);
  const auto json_of = [](const std::string& out) {
    const auto brace = out.find('{');
    return nlohmann::json::parse(out.substr(brace == std::string::npos ? 0 : brace));
  };
  CliRun r = run("face --face " + face + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  auto j = json_of(r.out);
  EXPECT_EQ(j["completed"], nlohmann::json({"eye_left", "eye_right", "teeth_upper", "teeth_lower",
                                            "tongue", "mouth"}));
  EXPECT_EQ(j["part_kinds"]["eye_left"], "eye_left");
  EXPECT_EQ(j["part_kinds"]["mouth"], "other");
  EXPECT_EQ(j["feature_points"]["3.5"]["part"], "eye_left");
  EXPECT_EQ(j["feature_points"]["9.10"]["part"], "teeth_upper");
  r = run("face --face " + face);
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("completed (added procedurally): eye_left eye_right"), std::string::npos)
      << r.out;
  r = run("face --face " + face + " --json --no-complete");
  ASSERT_EQ(r.code, 0) << r.out;
  j = json_of(r.out);
  EXPECT_TRUE(j["completed"].empty());
  EXPECT_EQ(j["parts"].size(), 1u);
  EXPECT_TRUE(j["feature_points"]["3.5"]["part"].is_null());
  // Every command that loads a face takes the flag.
  for (const char* cmd : {"render", "play", "export", "check", "muscles", "say", "lipsync"}) {
    r = run(std::string(cmd) + " --help");
    EXPECT_NE(r.out.find("--no-complete"), std::string::npos) << cmd;
  }
  if (have_default_head()) {
    r = run("face --json");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(json_of(r.out)["completed"].empty()) << r.out.substr(0, 400);
  }
  std::filesystem::remove_all(dir);
}

// `m4face check --face` on a skin-only face: completed (the default), nothing fails that
// did not fail on the face as its files are.
TEST(FaceCli, CheckOfACompletedSkinOnlyFaceFailsNothingNew) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("m4face_cli_complete_check_" + std::to_string(::getpid()));
  m4face::conformance::testing::WriteOptions o;
  o.skin_only = true;
  const std::string face = m4face::conformance::testing::write_face(
      m4face::face::make_procedural_head(), dir.string(), o);
  const auto failed = [](const std::string& out, size_t* total) {
    const auto brace = out.find('{');
    const auto j = nlohmann::json::parse(out.substr(brace == std::string::npos ? 0 : brace));
    std::set<std::string> f;
    *total = 0;
    for (const auto& c : j["checks"]) {
      ++*total;
      if (c["applicable"].get<bool>() && !c["pass"].get<bool>())
        f.insert(c["id"].get<std::string>() + " " + c["item"].get<std::string>());
    }
    return f;
  };
  const std::string args = "check --face " + face + " --quick --json --fap 3,14,19,23,26,29,44";
  const CliRun plain = run(args + " --no-complete");
  const CliRun done = run(args);
  ASSERT_FALSE(plain.out.empty());
  ASSERT_FALSE(done.out.empty());
  size_t n_plain = 0, n_done = 0;
  const auto f_plain = failed(plain.out, &n_plain), f_done = failed(done.out, &n_done);
  for (const std::string& f : f_done)
    EXPECT_TRUE(f_plain.count(f)) << "fails only when completed: " << f;
  EXPECT_LE(done.code, plain.code);
  EXPECT_GT(n_done, 0u);
  std::filesystem::remove_all(dir);
}

}  // namespace
