// m4face export through the command line, on the default head (skipped when it is not
// built) and a sample stream (skipped when ../shared is absent).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "m4face/face/face_loader.h"

namespace {

namespace fs = std::filesystem;

// The default head, or the face file named by $M4FACE_TEST_FACE.
const char* test_face() {
  return std::getenv("M4FACE_TEST_FACE");
}

int run(const std::string& args) {
  const std::string face = test_face() ? std::string(" --face ") + test_face() : "";
  const std::string cmd = std::string(M4FACE_CLI_PATH) + " export " + args + face + " 2>/dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

size_t count_lines(const fs::path& p, const std::string& prefix) {
  std::ifstream in(p);
  std::string line;
  size_t n = 0;
  while (std::getline(in, line))
    if (line.rfind(prefix, 0) == 0) ++n;
  return n;
}

class ExportCli : public ::testing::Test {
 protected:
  void SetUp() override {
    sample_ = fs::path(M4FACE_SHARED_DIR) / "samples" / "vreng" / "sad.fap";
    if (!fs::exists(sample_)) GTEST_SKIP() << "no " << sample_;
    auto f = test_face() ? m4face::face::load_face(test_face()) : m4face::face::load_default_face();
    if (!f.ok()) GTEST_SKIP() << "default head not built: " << f.error().to_string();
    vertices_ = f->vertex_count();
    parts_ = f->parts.size();
    // One folder per test: ctest runs the tests of this fixture in parallel.
    dir_ = fs::path(M4FACE_BINARY_DIR) / "test_drive_export_cli" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  fs::path sample_, dir_;
  size_t vertices_ = 0, parts_ = 0;
};

TEST_F(ExportCli, OneFrame) {
  const fs::path out = dir_ / "pose.obj";
  ASSERT_EQ(run(sample_.string() + " --frame 5 -o " + out.string()), 0);
  EXPECT_EQ(count_lines(out, "v "), vertices_);
  EXPECT_EQ(count_lines(out, "o "), parts_);
  EXPECT_FALSE(fs::exists(out.string() + ".tmp"));
}

TEST_F(ExportCli, EveryFrameAndResampled) {
  ASSERT_EQ(run(sample_.string() + " --all -o " + (dir_ / "all").string()), 0);
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "all")) n += e.path().extension() == ".obj";
  EXPECT_EQ(n, 14u);  // vreng/sad.fap: 14 frames at 10 fps
  ASSERT_EQ(run(sample_.string() + " --all --fps 20 -o " + (dir_ / "r").string()), 0);
  n = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "r")) n += e.path().extension() == ".obj";
  EXPECT_EQ(n, 28u);  // 1.4 s at 20 fps
}

TEST_F(ExportCli, FailuresLeaveNoOutput) {
  const fs::path out = dir_ / "none.obj";
  EXPECT_EQ(run(sample_.string() + " --frame 9999 -o " + out.string()), 1);
  EXPECT_EQ(run((dir_ / "missing.fap").string() + " --frame 0 -o " + out.string()), 1);
  EXPECT_EQ(run(sample_.string() + " --frame 1 --all -o " + out.string()), 2);
  EXPECT_EQ(run(sample_.string() + " -o " + out.string()), 2);
  EXPECT_EQ(run(sample_.string() + " --frame 1 --untransmitted maybe -o " + out.string()), 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

// --no-fold-guard leaves the DFFD's folds: on a cheek lifted to its range limit (which
// folds the lower lid's skin) the two exports differ, and only in vertex positions and
// normals.
TEST_F(ExportCli, NoFoldGuardLeavesTheDffdAlone) {
  const fs::path stream = dir_ / "lift.fap";
  {
    std::ofstream out(stream);
    out << "2.1 lift 25 1\n";
    for (int f = 1; f <= 68; ++f) out << (f == 41 ? '1' : '0') << (f < 68 ? ' ' : '\n');
    out << "0 600\n";
  }
  const fs::path guarded = dir_ / "guarded.obj", plain = dir_ / "plain.obj";
  ASSERT_EQ(run(stream.string() + " --frame 0 -o " + guarded.string()), 0);
  ASSERT_EQ(run(stream.string() + " --frame 0 --no-fold-guard -o " + plain.string()), 0);
  std::ifstream a(guarded), b(plain);
  std::string la, lb;
  size_t differ = 0, lines = 0;
  while (std::getline(a, la) && std::getline(b, lb)) {
    ++lines;
    if (la == lb) continue;
    ++differ;
    EXPECT_TRUE(la.rfind("v ", 0) == 0 || la.rfind("vn ", 0) == 0) << la;
  }
  EXPECT_EQ(count_lines(guarded, ""), count_lines(plain, ""));
  EXPECT_GT(differ, 0u) << lines << " lines";
}
