// The muscle commands through the m4face program, on the default head (skipped when it is
// not built): `m4face muscles`, `export --expression`, `--muscles`, `--write-fap`, and the
// exit codes and messages for bad files and options.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "m4face/face/face_loader.h"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out, err;
};

CliRun run(const std::string& args, const std::string& prefix = "") {
  const fs::path dir = fs::temp_directory_path();
  const fs::path out = dir / ("m4face_muscles_cli_out_" + std::to_string(::getpid()));
  const fs::path err = dir / ("m4face_muscles_cli_err_" + std::to_string(::getpid()));
  const std::string cmd = prefix + std::string(M4FACE_CLI_PATH) + " " + args + " >" + out.string() +
                          " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream o(out), e(err);
  std::stringstream so, se;
  so << o.rdbuf();
  se << e.rdbuf();
  r.out = so.str();
  r.err = se.str();
  fs::remove(out);
  fs::remove(err);
  return r;
}

// As run, killed after 120 s (exit 124) so that a read that never ends fails the test.
CliRun run_with_timeout(const std::string& args) {
  return run(args, "timeout 120 ");
}

class MusclesCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!m4face::face::load_default_face().ok()) GTEST_SKIP() << "the default head is not built";
    dir_ = fs::temp_directory_path() / ("m4face_muscles_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  fs::path dir_;
};

TEST_F(MusclesCli, ListsTheSetAsJson) {
  CliRun r = run("muscles --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_GE(j["muscles"].size(), 30u);
  bool found = false;
  for (const auto& m : j["muscles"]) {
    if (m["name"] == "Left_Zygomatic_Major") {
      found = true;
      EXPECT_EQ(m["kind"], "linear");
      EXPECT_EQ(m["side"], "left");
      EXPECT_GT(m["insertion"][0].get<double>(), 0);
      EXPECT_GT(m["control_points_in_zone"].get<int>(), 2);
    }
  }
  EXPECT_TRUE(found);
  CliRun t = run("muscles");
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("Orbicularis_Oris"), std::string::npos);
}

TEST_F(MusclesCli, DrawsTheMuscles) {
  const std::string png = (dir_ / "m.png").string();
  CliRun r = run("muscles --png " + png + " --show muscles --size 200x200");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(fs::file_size(png), 1000u);
  EXPECT_EQ(run("muscles --png " + png + " --show nothing").code, 2);
}

TEST_F(MusclesCli, ExportsAStillExpression) {
  const std::string obj = (dir_ / "pose.obj").string();
  CliRun r = run("export --expression HAPPINESS:1 -o " + obj);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(fs::file_size(obj), 10000u);
  CliRun bad = run("export --expression glee:1 -o " + obj);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("glee"), std::string::npos) << bad.err;
  EXPECT_EQ(run("export -o " + obj).code, 2);  // neither a stream nor muscles
}

TEST_F(MusclesCli, ExportsAnAnimationAndWritesFap) {
  const std::string csv = write("a.csv", "time,happiness,Jaw\n0,0,0\n0.2,1,0.3\n");
  const std::string fap = (dir_ / "out.fap").string();
  CliRun r = run("export --muscles " + csv + " --all --fps 10 -o " + (dir_ / "frames").string() +
                 " --write-fap " + fap);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "frames" / "frame_000002.obj"));
  EXPECT_FALSE(fs::exists(dir_ / "frames" / "frame_000003.obj"));
  ASSERT_TRUE(fs::exists(fap));
  EXPECT_NE(r.err.find("mm RMS"), std::string::npos) << r.err;
  // The written stream reads back.
  CliRun info = run("info " + fap);
  EXPECT_EQ(info.code, 0) << info.err;
}

TEST_F(MusclesCli, BadFilesFailWithTheirPlace) {
  const std::string obj = (dir_ / "pose.obj").string();
  const std::string csv = write("bad.csv", "time,Jaw\n0,0\n1,nan\n");
  CliRun r = run("export --muscles " + csv + " --all -o " + (dir_ / "f").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("bad.csv:3:3"), std::string::npos) << r.err;
  const std::string set = write("set.txt", "1\nM\n0 0 0\n1 0 0\n1 0.5 30 1\n");
  r = run("export --expression happiness -o " + obj + " --muscle-set " + set);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("set.txt:5:1"), std::string::npos) << r.err;
  const std::string ex = write("ex.txt", "1\nsmile\nNo_Such 1\n");
  r = run("export --expression happiness -o " + obj + " --muscle-expressions " + ex);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("ex.txt:3:1"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(obj));
}

// The three muscle files are read only when they are regular files within the limit: a
// FIFO (or /dev/zero) gave "internal error: std::bad_alloc" for --muscles and was read
// until the kernel killed the program for --muscle-set and --muscle-expressions.
TEST_F(MusclesCli, NonRegularMuscleFilesAreRefusedBeforeReading) {
  const std::string obj = (dir_ / "pose.obj").string();
  const std::string fifo = (dir_ / "fifo.txt").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& args :
       {"export --muscles " + fifo + " --all -o " + (dir_ / "f").string(),
        "export --expression happiness -o " + obj + " --muscle-set " + fifo,
        "export --expression happiness -o " + obj + " --muscle-expressions " + fifo}) {
    // `timeout`: a regression must fail the test, not hang it.
    const CliRun r = run_with_timeout(args);
    EXPECT_EQ(r.code, 1) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(fifo + ": not a regular file"), std::string::npos) << args << "\n"
                                                                            << r.err;
  }
  EXPECT_FALSE(fs::exists(obj));
}

// A muscle set, expressions file or mode without --muscles or --expression changes
// nothing: a usage error naming the option (before: ignored, the file never read, exit 0
// even for a file that does not exist).
TEST_F(MusclesCli, MuscleShapingOptionsAloneAreUsageErrors) {
  std::string mask;
  for (int k = 1; k <= 68; ++k) {
    mask += k == 3 ? "1" : "0";
    mask += k < 68 ? " " : "\n";
  }
  const std::string fap = write("s.fap", "2.1 s 25 1\n" + mask + "0 100\n");
  const std::string obj = (dir_ / "pose.obj").string();
  for (const std::string& opt :
       {std::string("--muscle-set /no/such.json"),
        std::string("--muscle-expressions /no/such.json"), std::string("--muscle-mode classic")}) {
    for (const std::string& cmd :
         {"export " + fap + " --frame 0 -o " + obj, "render " + fap + " -o " + obj + ".mp4"}) {
      const CliRun r = run(cmd + " " + opt);
      EXPECT_EQ(r.code, 2) << cmd << " " << opt << ": " << r.err;
      EXPECT_NE(r.err.find(opt.substr(0, opt.find(' ')) + " needs --muscles or --expression"),
                std::string::npos)
          << r.err;
    }
  }
  EXPECT_FALSE(fs::exists(obj));
  EXPECT_EQ(run("export " + fap + " --frame 0 -o " + obj).code, 0);
}

TEST_F(MusclesCli, UsesFileExpressionsByName) {
  const std::string ex = write("ex.txt", "1\nsmirk\nLeft_Zygomatic_Major 1.2\n");
  const std::string obj = (dir_ / "smirk.obj").string();
  CliRun r = run("export --expression Smirk:0.5 --muscle-expressions " + ex + " -o " + obj);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(obj));
}

}  // namespace
