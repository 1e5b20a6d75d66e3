// m4face convert (and render/export reading a capture directly) through the command line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include "m4face/codec/stream.h"
#include "m4face/fapu/tables.h"
#include "m4face/interop/arkit.h"

namespace {

namespace fs = std::filesystem;
using namespace m4face;

struct Outcome {
  int code;
  std::string err;
};

class ConvertCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(M4FACE_BINARY_DIR) / "test_interop_convert" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  Outcome run(const std::string& args) {
    const fs::path err = dir_ / "stderr.txt";
    const std::string cmd = std::string(M4FACE_CLI_PATH) + " " + args + " 2>" + err.string();
    const int st = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream ss;
    ss << in.rdbuf();
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, ss.str()};
  }
  // A 2-second Live Link Face capture at 30 fps: the jaw opening and closing, a blink,
  // a smile on the face's left, the head turning.
  fs::path write_capture() {
    const fs::path p = dir_ / "capture.csv";
    std::ofstream out(p);
    out << "Timecode,BlendShapeCount";
    for (auto n : interop::arkit_shape_names()) out << ',' << n;
    for (auto n : interop::arkit_rotation_names()) out << ',' << n;
    out << "\n";
    for (int k = 0; k < 60; ++k) {
      char tc[32];
      std::snprintf(tc, sizeof tc, "09:15:%02d:%02d.000", 30 + k / 30, k % 30);
      out << tc << ",61";
      for (int s = 0; s < interop::kNumArkitShapes; ++s) {
        double w = 0;
        if (s == 17) w = 0.5 * (1 - std::cos(k * 0.2));  // JawOpen
        if (s == 0) w = k >= 20 && k < 25 ? 1.0 : 0.0;   // EyeBlinkLeft
        if (s == 23) w = k / 60.0;                       // MouthSmileLeft
        char b[32];
        std::snprintf(b, sizeof b, ",%.6f", w);
        out << b;
      }
      char b[64];
      std::snprintf(b, sizeof b, ",%.6f,0,0,0,0,0,0,0,0", 0.2 * std::sin(k * 0.1));
      out << b << "\n";
    }
    return p;
  }
  std::vector<codec::FapFrame> read(const fs::path& p) {
    auto s = codec::open_fap_stream(p.string());
    EXPECT_TRUE(s.ok()) << s.error().to_string();
    std::vector<codec::FapFrame> frames;
    codec::FapFrame f;
    while (s.ok() && (*s)->next(f).value()) frames.push_back(f);
    if (s.ok()) fps_ = (*s)->info().fps;
    return frames;
  }
  fs::path dir_;
  double fps_ = 0;
};

TEST_F(ConvertCli, CsvToFapKeepsTimingAndValues) {
  const fs::path csv = write_capture(), fap = dir_ / "capture.fap";
  const Outcome r = run("convert " + csv.string() + " -o " + fap.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto frames = read(fap);
  ASSERT_EQ(frames.size(), 60u);
  EXPECT_EQ(fps_, 30);
  EXPECT_NEAR(frames[59].time_s, 59.0 / 30, 1e-9);
  EXPECT_EQ(frames[0].frame_number, 0);
  EXPECT_EQ(frames[22].get(19), 1100);  // the blink closes the left upper lid
  EXPECT_EQ(frames[22].get(20), 0);
  const double jaw = 0.5 * (1 - std::cos(15 * 0.2));
  EXPECT_NEAR(frames[15].get(3), std::round(jaw * 1000), 1);
  EXPECT_NEAR(frames[10].get(49), std::round(0.2 * std::sin(1.0) * 1e5), 1);
}

TEST_F(ConvertCli, CsvToFbaDecodesToTheSameFrames) {
  const fs::path csv = write_capture(), fap = dir_ / "c.fap", fba = dir_ / "c.fba";
  ASSERT_EQ(run("convert " + csv.string() + " -o " + fap.string()).code, 0);
  const Outcome r = run("convert " + csv.string() + " -o " + fba.string() + " --quant 1");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto a = read(fap), b = read(fba);
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k)
    for (int f = 3; f <= 68; ++f)  // the quantiser's step: QP * fap_quant
      EXPECT_LE(std::abs(a[k].get(f) - b[k].get(f)), fapu::fap(f).qp / 2)
          << "frame " << k << " FAP " << f;
}

TEST_F(ConvertCli, FapToCsvAndBack) {
  const fs::path csv = write_capture(), fap = dir_ / "c.fap", back = dir_ / "back.csv";
  ASSERT_EQ(run("convert " + csv.string() + " -o " + fap.string()).code, 0);
  const Outcome r = run("convert " + fap.string() + " -o " + back.string());
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream a(csv), b(back);
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  auto ca = interop::parse_arkit_csv(sa.str(), "a"), cb = interop::parse_arkit_csv(sb.str(), "b");
  ASSERT_TRUE(ca.ok() && cb.ok());
  ASSERT_EQ(ca->frames.size(), cb->frames.size());
  EXPECT_EQ(cb->fps, 30);
  for (size_t k = 0; k < ca->frames.size(); ++k) {
    EXPECT_NEAR(cb->frames[k].time_s, ca->frames[k].time_s, 1e-3);
    for (int s = 0; s < interop::kNumArkitShapes; ++s)
      EXPECT_NEAR(cb->frames[k].weights[static_cast<size_t>(s)],
                  ca->frames[k].weights[static_cast<size_t>(s)], 0.01)
          << "frame " << k << " " << interop::arkit_shape_names()[static_cast<size_t>(s)];
    EXPECT_NEAR(cb->frames[k].rotations[0], ca->frames[k].rotations[0], 1e-4);
  }
}

TEST_F(ConvertCli, BadFilesSayWhere) {
  const fs::path bad = dir_ / "bad.csv";
  std::ofstream(bad)
      << "Timecode,BlendShapeCount,JawOpen,Wink\n00:00:00:00,2,0.1,0\n00:00:00:01,2,zero,0\n";
  const Outcome r = run("convert " + bad.string() + " -o " + (dir_ / "x.fap").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("bad.csv:3:15: expected a number for JawOpen, found \"zero\""),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("bad.csv:1:34: unknown column \"Wink\" is ignored"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "x.fap"));
  EXPECT_EQ(run("convert " + bad.string() + " -o " + (dir_ / "x.txt").string()).code, 2);
}

TEST_F(ConvertCli, MappingOverrides) {
  const fs::path csv = write_capture(), fap = dir_ / "m.fap", map = dir_ / "map.json";
  std::ofstream(map) << R"({"shapes": {"EyeBlinkLeft": {"close_t_l_eyelid": 900}}})";
  ASSERT_EQ(
      run("convert " + csv.string() + " -o " + fap.string() + " --mapping " + map.string()).code,
      0);
  EXPECT_EQ(read(fap)[22].get(19), 900);
  std::ofstream(map) << R"({"shapes": {"EyeBlinkLeft": {"blink": 900}}})";
  const Outcome r =
      run("convert " + csv.string() + " -o " + fap.string() + " --mapping " + map.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("shapes.EyeBlinkLeft.blink"), std::string::npos) << r.err;
}

TEST_F(ConvertCli, RenderAndExportReadTheCaptureDirectly) {
  const fs::path csv = write_capture(), obj = dir_ / "f.obj", png = dir_ / "png";
  if (run("face").code != 0) GTEST_SKIP() << "default head not built";
  Outcome r = run("export " + csv.string() + " --frame 15 -o " + obj.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(obj));
  r = run("render " + csv.string() + " --size 160x120 --fps 10 --png-dir " + png.string() + " -o " +
          (dir_ / "c.mp4").string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "c.mp4"));
}

// The output is checked as every command's is: an input given as -o is refused (it was
// overwritten), a symbolic link stays a link, a FIFO is written in place (it was
// replaced by a regular file); --fps must be a rate (nan and 0 were taken silently).
TEST_F(ConvertCli, OutputsAndRatesAreChecked) {
  const fs::path csv = write_capture(), fap = dir_ / "c.fap";
  ASSERT_EQ(run("convert " + csv.string() + " -o " + fap.string()).code, 0);
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  const std::string before = slurp(fap), capture = slurp(csv);
  for (const std::string& args : {"convert " + fap.string() + " -o " + fap.string(),
                                  "convert " + csv.string() + " -o " + csv.string(),
                                  "convert " + fap.string() + " --to fba -o " + fap.string()}) {
    SCOPED_TRACE(args);
    const Outcome r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("is the input"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(fap), before);
  EXPECT_EQ(slurp(csv), capture);

  fs::create_symlink("real.fba", dir_ / "link.fba");  // dangling until written
  Outcome r = run("convert " + fap.string() + " -o " + (dir_ / "link.fba").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.fba"));
  EXPECT_GT(fs::file_size(dir_ / "real.fba"), 0u);

  const fs::path fifo = dir_ / "out.fifo", got = dir_ / "got.csv";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const std::string reader = "(timeout 60 cat " + fifo.string() + " >" + got.string() + " &)";
  ASSERT_EQ(std::system(reader.c_str()), 0);
  r = run("convert " + fap.string() + " --to csv -o " + fifo.string());
  ASSERT_EQ(r.code, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  for (int i = 0; i < 200 && slurp(got).size() < 1000; ++i) usleep(50000);
  EXPECT_EQ(slurp(got).rfind("Timecode,BlendShapeCount,", 0), 0u);

  for (const char* bad : {"nan", "0", "-1", "inf"}) {
    r = run("convert " + csv.string() + " --fps " + bad + " -o " + (dir_ / "r.fap").string());
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("--fps"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "r.fap"));
  EXPECT_EQ(run("convert " + csv.string() + " --fps 60 -o " + (dir_ / "r.fap").string()).code, 0);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
  for (const std::string& n : names) EXPECT_EQ(n.find(".tmp"), std::string::npos) << n;
}

}  // namespace
