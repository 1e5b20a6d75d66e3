// `m4face check --face` through the program: exit codes, the summary, --json, a stream on
// the face, a face the loader refuses, usage errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "m4face/face/procedural_head.h"
#include "test_faces.h"

namespace m4face::conformance {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out;
};

CliRun run(const std::string& args) {
  const std::string cmd = std::string(M4FACE_CLI_PATH) + " check --quiet " + args + " 2>&1";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

struct TempDir {
  std::string path =
      (fs::temp_directory_path() / ("m4face_check_cli_" + std::to_string(::getpid()))).string();
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

TEST(CheckFaceCli, JsonHasEveryCheckAndTheExitCodeFollowsTheVerdict) {
  TempDir dir;
  const std::string face = testing::write_face(face::make_procedural_head(), dir.path + "/head");
  CliRun r = run("--face " + face + " --fap 4,5 --quick --json");
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.out;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "face");
  EXPECT_EQ(r.code, j["pass"].get<bool>() ? 0 : 1);
  int motion = 0, fp = 0;
  for (const auto& c : j["checks"]) {
    for (const char* key : {"id", "group", "item", "fap", "value", "expected", "measured",
                            "tolerance", "unit", "pass", "applicable", "message"})
      ASSERT_TRUE(c.contains(key)) << key;
    motion += c["id"] == "fap.motion";
    fp += c["id"] == "fp.present";
  }
  EXPECT_EQ(motion, 2 * 4);  // FAPs 4 and 5 at 4 values
  EXPECT_EQ(fp, 85);         // 84 points and the list
  EXPECT_EQ(j["totals"]["checks"].get<int>(), static_cast<int>(j["checks"].size()));
}

TEST(CheckFaceCli, TheSummaryListsGroupsAndFailures) {
  TempDir dir;
  testing::WriteOptions o;
  o.unit_scale = 10;
  const std::string face = testing::write_face(face::make_procedural_head(), dir.path + "/big", o);
  CliRun r = run("--face " + face + " --fap 4 --quick");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("FAPUs"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAIL fapu.scale"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("is unit_mm (10) right?"), std::string::npos) << r.out;
}

TEST(CheckFaceCli, AFaceTheLoaderRefusesFailsWithEveryProblemListed) {
  TempDir dir;
  testing::WriteOptions o;
  o.mirror_x = true;
  const std::string face = testing::write_face(face::make_procedural_head(), dir.path + "/m", o);
  CliRun r = run("--face " + face + " --json");
  EXPECT_EQ(r.code, 1) << r.out;
  auto j = nlohmann::json::parse(r.out);
  int side = 0;
  bool load_failed = false;
  for (const auto& c : j["checks"]) {
    side += c["id"] == "fp.side" && !c["pass"].get<bool>();
    load_failed = load_failed || (c["id"] == "face.load" && !c["pass"].get<bool>());
  }
  EXPECT_TRUE(load_failed);
  EXPECT_GE(side, 60);
}

TEST(CheckFaceCli, BadInputAndUsage) {
  CliRun missing = run("--face /nonexistent/face.json");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find("/nonexistent/face.json"), std::string::npos) << missing.out;
  EXPECT_EQ(run("--face default --fap 2").code, 2);
  EXPECT_EQ(run("--face default --fap 3,x").code, 2);
  EXPECT_EQ(run("--face default --tolerance-leak 2").code, 2);
}

// A tolerance that is no number (NaN passed CLI::Range and then passed every check it
// governs) and an option of the other kind of check (it was ignored) are usage errors,
// before any face is loaded.
TEST(CheckFaceCli, UncheckedOptionsAreUsageErrors) {
  TempDir dir;
  const std::string fap = dir.path + "/s.fap";
  {
    std::FILE* f = std::fopen(fap.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("2.1 s 25 1\n", f);
    for (int k = 1; k <= 68; ++k) std::fputs(k == 68 ? "0\n" : "0 ", f);
    std::fputs("0\n", f);
    std::fclose(f);
  }
  ASSERT_EQ(run(fap).code, 0) << run(fap).out;
  for (const char* t : {"displacement", "rotation", "leak"})
    for (const char* bad : {"nan", "-nan", "x", "-0.5", "1.5"}) {
      const std::string args = std::string("--face /nonexistent.json --tolerance-") + t + " " + bad;
      const CliRun r = run(args);
      EXPECT_EQ(r.code, 2) << args << ": " << r.out;
      EXPECT_NE(r.out.find("must be a number from 0 to 1"), std::string::npos) << r.out;
    }
  for (const char* opt :
       {"--fap 3", "--quick", "--no-fold-guard", "--no-complete", "--tolerance-leak 0.5"}) {
    const CliRun r = run(fap + " " + opt);
    EXPECT_EQ(r.code, 2) << opt << ": " << r.out;
    EXPECT_NE(r.out.find("applies to face checks"), std::string::npos) << r.out;
  }
  for (const char* opt : {"--hash", "--framecrc", "--verify 00000000000000000000000000000000"}) {
    const CliRun r = run("--face /nonexistent.json " + fap + " " + opt);
    EXPECT_EQ(r.code, 2) << opt << ": " << r.out;
    EXPECT_NE(r.out.find("applies to stream checks"), std::string::npos) << r.out;
  }
}

TEST(CheckFaceCli, AStreamIsPlayedOnTheFace) {
  const fs::path sample = fs::path(M4FACE_SHARED_DIR) / "samples/xface/anger.fap";
  if (!fs::exists(sample)) GTEST_SKIP() << "no " << sample;
  TempDir dir;
  const std::string face = testing::write_face(face::make_procedural_head(), dir.path + "/s");
  CliRun r = run("--face " + face + " --fap 3 --quick --json " + sample.string());
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.out;
  auto j = nlohmann::json::parse(r.out);
  bool all = false;
  for (const auto& c : j["checks"])
    if (c["id"] == "stream.frames" && c["item"] == "every frame") {
      all = true;
      EXPECT_EQ(c["value"].get<double>(), 108);  // frames played
    }
  EXPECT_TRUE(all);
  CliRun bad = run("--face " + face + " --fap 3 --quick /nonexistent.fap");
  EXPECT_EQ(bad.code, 1);
}

}  // namespace
}  // namespace m4face::conformance
