// `m4face info` as a user runs it: text and JSON reports, stdin, exit codes, --help,
// --version.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

namespace {

struct Ran {
  int code = -1;
  std::string out, err;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

class CliInfo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("m4face_cli_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string file(const std::string& name, const std::string& bytes) {
    auto p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p.string();
  }
  // Runs `m4face <args>` through the shell; args are already quoted.
  // stdin_file is redirected to stdin, or piped through cat with `pipe`.
  Ran run(const std::string& args, const std::string& stdin_file = "", bool pipe = false) {
    const auto out = dir_ / "stdout", err = dir_ / "stderr";
    std::string cmd = std::string("'") + M4FACE_CLI_PATH + "' " + args + " >'" + out.string() +
                      "' 2>'" + err.string() + "'";
    if (!stdin_file.empty() && pipe) cmd = "cat '" + stdin_file + "' | " + cmd;
    if (!stdin_file.empty() && !pipe) cmd += " <'" + stdin_file + "'";
    Ran r;
    int status = std::system(cmd.c_str());
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }
  std::filesystem::path dir_;
};

std::string mask(std::initializer_list<int> faps) {
  std::string s;
  for (int f = 1; f <= 68; ++f) {
    bool on = false;
    for (int x : faps) on = on || x == f;
    s += on ? '1' : '0';
    s += f < 68 ? ' ' : '\n';
  }
  return s;
}

// 4 frames at 10 fps, numbered from 1, masks changing, one tab (a lenient warning).
std::string talk() {
  return "2.1 talk 10 4\n" + mask({3, 19, 20}) + "1 100 -20 -20\n" + mask({3}) + "2 -50\n" +
         mask({3, 19, 20}) + "3 300\t0 0\n" + mask({1, 3}) + "4 1 2 40 0 7\n";
}

TEST_F(CliInfo, TextReport) {
  Ran r = run("info '" + file("talk.fap", talk()) + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  for (const char* want :
       {"format:     fap (version 2.1)\n", "name:       talk\n", "fps:        10\n",
        "frames:     4 (header declares 4), numbered 1..4, contiguous\n", "duration:   0.500 s\n",
        "FAPs used:  1,3,19-20 (4)\n", "masks:      3 distinct\n", "  3,19-20: 2 frames\n",
        "  3: 1 frame\n", "  1,3: 1 frame\n", "visemes:    1 PP 2 FF\n",
        "FAP  3 open_jaw               min     -50  max     300\n",
        "FAP 19 close_t_l_eyelid       min     -20  max       0\n", "warnings:   1\n",
        "talk.fap:7:6: tab separator"})
    EXPECT_NE(r.out.find(want), std::string::npos) << "missing: " << want << "\n" << r.out;
}

TEST_F(CliInfo, JsonReport) {
  const std::string path = file("talk.fap", talk());
  Ran r = run("info --json '" + path + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["format"], "fap");
  EXPECT_EQ(j["version"], "2.1");
  EXPECT_EQ(j["name"], "talk");
  EXPECT_EQ(j["fps"], 10.0);
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["declared_frames"], 4);
  EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 0.5);
  EXPECT_EQ(j["faps_used"], (std::vector<int>{1, 3, 19, 20}));
  EXPECT_EQ(j["byte_size"], static_cast<int64_t>(talk().size()));
  ASSERT_EQ(j["warnings"].size(), 1u);
  EXPECT_NE(j["warnings"][0].get<std::string>().find("tab separator"), std::string::npos);
  ASSERT_EQ(j["ranges"].size(), 3u);
  EXPECT_EQ(j["ranges"][0],
            (nlohmann::json{{"fap", 3}, {"name", "open_jaw"}, {"min", -50}, {"max", 300}}));
  ASSERT_EQ(j["masks"].size(), 3u);
  EXPECT_EQ(j["masks"][0], (nlohmann::json{{"faps", {3, 19, 20}}, {"frames", 2}}));
  EXPECT_EQ(j["visemes_used"], (std::vector<int>{1, 2}));
  EXPECT_FALSE(j.contains("bitrate_kbps"));  // fba only
}

TEST_F(CliInfo, StdinGivesTheSameReport) {
  const std::string path = file("talk.fap", talk());
  Ran a = run("info --json '" + path + "'");
  Ran b = run("info --json -", path);
  ASSERT_EQ(b.code, 0) << b.err;
  auto ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out);
  EXPECT_EQ(jb["byte_size"], static_cast<int64_t>(talk().size()));  // stdin redirected from a file
  // Warnings name the input: the path, or "-".
  EXPECT_NE(jb["warnings"][0].get<std::string>().find("-:7:6: tab"), std::string::npos)
      << jb["warnings"];
  ja.erase("warnings");
  jb.erase("warnings");
  EXPECT_EQ(ja, jb);

  Ran piped = run("info --json -", path, true);
  ASSERT_EQ(piped.code, 0) << piped.err;
  auto jp = nlohmann::json::parse(piped.out);
  EXPECT_TRUE(jp["byte_size"].is_null());  // a pipe has no size
  EXPECT_EQ(jp["frames"], 4);
}

TEST_F(CliInfo, StrictRejectsWhatLenientTolerates) {
  Ran r = run("info --strict '" + file("talk.fap", talk()) + "'");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("m4face info: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("talk.fap:7:6: tab separator"), std::string::npos) << r.err;
}

TEST_F(CliInfo, BadInputExitsOneWithTheErrorOnStderr) {
  std::string bad = talk();
  bad.replace(bad.find("2 -50"), 5, "2 -5x");
  Ran r = run("info --json '" + file("bad.fap", bad) + "'");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("bad.fap:5:3: expected an integer value, found '-5x'"), std::string::npos)
      << r.err;

  Ran missing = run("info '" + (dir_ / "nope.fap").string() + "'");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("nope.fap: cannot open"), std::string::npos) << missing.err;

  Ran version = run("info '" + file("v3.fap", "3.0 x 25 0\n") + "'");
  EXPECT_EQ(version.code, 1);
  EXPECT_NE(version.err.find("v3.fap:1:1: unknown .fap version '3.0'"), std::string::npos)
      << version.err;
}

TEST_F(CliInfo, UsageErrorsExitTwo) {
  EXPECT_EQ(run("info").code, 2);
  EXPECT_EQ(run("info --no-such-option x.fap").code, 2);
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("no-such-command").code, 2);
}

TEST_F(CliInfo, HelpAndVersion) {
  Ran h = run("--help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("info"), std::string::npos) << h.out;
  Ran ih = run("info --help");
  EXPECT_EQ(ih.code, 0);
  EXPECT_NE(ih.out.find("--json"), std::string::npos) << ih.out;
  EXPECT_NE(ih.out.find("--strict"), std::string::npos) << ih.out;
  Ran v = run("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("m4face ", 0), 0u) << v.out;
}

// info reads any FapStream: an FBA bitstream written by `m4face encode` reports its
// bitrate, byte_size * 8 / duration / 1000.
TEST_F(CliInfo, FbaBitstreamReportsItsBitrate) {
  const std::string fap = file("talk.fap", talk()), fba = (dir_ / "talk.fba").string();
  Ran e = run("encode '" + fap + "' -o '" + fba + "'");
  ASSERT_EQ(e.code, 0) << e.err;
  Ran r = run("info --json '" + fba + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["format"], "fba");
  EXPECT_EQ(j["frames"], 4);
  const double bytes = static_cast<double>(std::filesystem::file_size(fba));
  EXPECT_EQ(j["byte_size"], static_cast<int64_t>(bytes));
  const double duration = j["duration_s"].get<double>();
  ASSERT_GT(duration, 0);
  EXPECT_DOUBLE_EQ(j["bitrate_kbps"].get<double>(), bytes * 8 / duration / 1000);
  Ran t = run("info '" + fba + "'");
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("format:     fba\n"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("bitrate:    "), std::string::npos) << t.out;
}

TEST_F(CliInfo, SharedSampleAsAUserRunsIt) {
  const auto sample = std::filesystem::path(M4FACE_SHARED_DIR) / "samples/xface/anger.fap";
  if (!std::filesystem::exists(sample)) GTEST_SKIP() << sample << " is absent";
  Ran r = run("info --json '" + sample.string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 108);
  EXPECT_EQ(j["fps"], 25.0);
  EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 108 / 25.0);
}

}  // namespace
