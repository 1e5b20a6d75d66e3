// `m4face encode`, `m4face decode` and `m4face info` on .fba files, through the CLI.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "fba_test_util.h"
#include "m4face/codec/fap_text.h"
#include "m4face/codec/stream.h"

namespace m4face::codec {
namespace {

namespace fs = std::filesystem;
using namespace fba_test;

struct CliRun {
  int code = -1;
  std::string out;  // stdout and stderr
};

CliRun run(const std::string& args) {
  CliRun r;
  std::FILE* p = popen((std::string(M4FACE_CLI_PATH) + " " + args + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class FbaCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(M4FACE_BINARY_DIR) / "test_fba_cli" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // Writes frames as canonical .fap text.
  void write_fap(const std::string& file, const std::vector<FapFrame>& frames) {
    StreamInfo info;
    info.fps = 25;
    auto w = FapTextWriter::open(file, info);
    ASSERT_TRUE(w.ok());
    for (const FapFrame& f : frames) ASSERT_TRUE((*w)->write(f).ok());
    ASSERT_TRUE((*w)->commit().ok());
  }
  std::vector<FapFrame> read(const std::string& file, StreamInfo* info = nullptr) {
    auto s = open_fap_stream(file);
    EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().to_string());
    if (!s.ok()) return {};
    if (info) *info = (*s)->info();
    std::vector<FapFrame> frames;
    FapFrame f;
    while (true) {
      Result<bool> more = (*s)->next(f);
      EXPECT_TRUE(more.ok());
      if (!more.ok() || !more.value()) break;
      frames.push_back(f);
    }
    return frames;
  }
  size_t files_in_dir() const {
    return static_cast<size_t>(
        std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  fs::path dir_;
};

// Text frames (no kInterpolate: the text format cannot say it).
std::vector<FapFrame> text_frames() {
  std::vector<FapFrame> frames = high_level_frames();
  frames.resize(30);
  for (FapFrame& f : frames)
    for (FapMask& m : f.mask)
      if (m == FapMask::kInterpolate) m = FapMask::kAbsent;
  return frames;
}

TEST_F(FbaCli, EncodeDecodeInfo) {
  const std::vector<FapFrame> in = text_frames();
  write_fap(path("in.fap"), in);
  CliRun e =
      run("encode " + path("in.fap") + " -o " + path("out.fba") + " --quant 4 --intra-every 8");
  ASSERT_EQ(e.code, 0) << e.out;
  StreamInfo info;
  const std::vector<FapFrame> back = read(path("out.fba"), &info);
  EXPECT_EQ(info.format, "fba");
  expect_round_trip(in, back, 4, 25.0, "cli encode");

  CliRun d = run("decode " + path("out.fba") + " -o " + path("out.fap"));
  ASSERT_EQ(d.code, 0) << d.out;
  StreamInfo text_info;
  expect_round_trip(in, read(path("out.fap"), &text_info), 4, 25.0, "cli decode");
  EXPECT_EQ(text_info.format, "fap");

  CliRun i = run("info " + path("out.fba"));
  ASSERT_EQ(i.code, 0) << i.out;
  EXPECT_NE(i.out.find("fba"), std::string::npos) << i.out;
  EXPECT_NE(i.out.find("kbit/s"), std::string::npos) << i.out;
  CliRun j = run("info --json " + path("out.fba"));
  ASSERT_EQ(j.code, 0) << j.out;
  EXPECT_NE(j.out.find("\"bitrate_kbps\""), std::string::npos) << j.out;

  // .fba input to encode (re-encode at another quantiser), and stdout.
  CliRun e2 = run("encode " + path("out.fba") + " -o " + path("again.fba") + " --quant 1");
  ASSERT_EQ(e2.code, 0) << e2.out;
  CliRun d2 = run("decode " + path("again.fba") + " -o -");
  ASSERT_EQ(d2.code, 0);
  EXPECT_EQ(d2.out.rfind("2.1 ", 0), 0u) << d2.out.substr(0, 80);
}

TEST_F(FbaCli, InterpolatedPairs) {
  // Equal left/right eyelids: the default leaves FAP 20 out and the decoder fills it
  // back; --no-interpolated-pairs codes it, in a larger stream.
  std::vector<FapFrame> in;
  for (int n = 0; n < 40; ++n) {
    FapFrame f = frame_with(n);
    f.set(19, (n % 5) * 100);
    f.set(20, (n % 5) * 100);
    f.set(3, n * 3);
    in.push_back(f);
  }
  write_fap(path("in.fap"), in);
  ASSERT_EQ(run("encode " + path("in.fap") + " -o " + path("pairs.fba")).code, 0);
  CliRun e =
      run("encode " + path("in.fap") + " -o " + path("all.fba") + " --no-interpolated-pairs");
  ASSERT_EQ(e.code, 0) << e.out;
  EXPECT_LT(fs::file_size(path("pairs.fba")), fs::file_size(path("all.fba")));
  ASSERT_EQ(run("decode " + path("pairs.fba") + " -o " + path("pairs.fap")).code, 0);
  ASSERT_EQ(run("decode " + path("all.fba") + " -o " + path("all.fap")).code, 0);
  const std::vector<FapFrame> a = read(path("pairs.fap")), b = read(path("all.fap"));
  expect_round_trip(in, a, 1, 25.0, "cli pairs");
  expect_round_trip(in, b, 1, 25.0, "cli all", true);
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]) << k;
}

TEST_F(FbaCli, FailuresLeaveNoOutput) {
  FapFrame big = frame_with(0);
  big.set(48, -7716);  // head_pitch beyond the unquantised limit of 1860
  write_fap(path("big.fap"), {big});
  CliRun e = run("encode " + path("big.fap") + " -o " + path("big.fba") + " --quant 0");
  EXPECT_EQ(e.code, 1);
  EXPECT_NE(e.out.find("FAP 48"), std::string::npos) << e.out;
  EXPECT_FALSE(fs::exists(path("big.fba")));
  EXPECT_EQ(files_in_dir(), 1u) << "a temporary file was left behind";

  // A corrupted bitstream: decode fails with a byte/bit offset and writes nothing.
  std::vector<uint8_t> bytes = encode_fba(text_frames(), {}).value();
  bytes[4] = 0x7F;  // is_intra 0, fba_paramset_mask 11 (BAP)
  {
    std::ofstream o(path("bad.fba"), std::ios::binary);
    o.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  }
  CliRun d = run("decode " + path("bad.fba") + " -o " + path("bad.fap"));
  EXPECT_EQ(d.code, 1);
  EXPECT_NE(d.out.find("bad.fba: byte 4 (bit 33)"), std::string::npos) << d.out;
  EXPECT_FALSE(fs::exists(path("bad.fap")));

  EXPECT_EQ(run("encode " + path("big.fap") + " -o " + path("x.fba") + " --quant 32").code, 2);
  EXPECT_EQ(run("encode " + path("big.fap")).code, 2);
}

}  // namespace
}  // namespace m4face::codec
