// The canonical 2.1 writer: exact bytes, read(write(x)) == x, atomic files.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include "fap_test_util.h"

namespace m4face::codec::test {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::string write_all(const StreamInfo& info, const std::vector<FapFrame>& frames) {
  std::string out = fap_text_header(info, static_cast<int64_t>(frames.size()));
  for (const FapFrame& f : frames) EXPECT_TRUE(append_fap_text_frame(f, out).ok());
  return out;
}

// A fresh folder per test under the system's temporary folder.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    static int n = 0;
    path = std::filesystem::temp_directory_path() /
           ("m4face_writer_" + std::to_string(getpid()) + "_" + std::to_string(++n));
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  size_t entries() const {
    return static_cast<size_t>(std::distance(std::filesystem::directory_iterator(path),
                                             std::filesystem::directory_iterator()));
  }
};

TEST(FapTextWriter, WritesTheCanonicalBytes) {
  auto r = read_all(canonical_file(), true);
  ASSERT_FALSE(r.error);
  EXPECT_EQ(write_all(r.info, r.frames), canonical_file());
}

TEST(FapTextWriter, RoundTripsWhatTheLenientReaderRead) {
  // Every tolerance at once; what the reader returns is written back canonically and
  // reads back identically, in strict mode, with no warnings.
  std::string text = "# from a producer\r\n2.0 AU Interpolation 10 4\r\n" +
                     mask_line({1, 2, 3, 68}) + "1\t5 3 77 -4\r\n" +
                     mask_line({19, 20}).substr(0, 135) + " 0\r\n" + "4 -100.4 -100 # blink\r\n" +
                     mask_line({}) + "9 \r\n" + mask_line({1, 2, 50}) +
                     "12 14 0 63 1 6 63 5 0 1 1 -2147483648";
  auto r = read_all(text);
  ASSERT_FALSE(r.error) << r.error->to_string();
  ASSERT_EQ(r.frames.size(), 4u);
  std::string written = write_all(r.info, r.frames);
  auto back = read_all(written, true);
  ASSERT_FALSE(back.error) << back.error->to_string();
  EXPECT_TRUE(back.warnings.empty());
  EXPECT_EQ(back.frames, r.frames);
  EXPECT_EQ(back.info.name, "AU_Interpolation");
  EXPECT_EQ(back.info.version, "2.1");
  EXPECT_EQ(back.info.fps, 10.0);
}

TEST(FapTextWriter, RoundTripsRandomFrames) {
  std::mt19937 rng(7);
  StreamInfo info;
  info.name = "random";
  info.fps = 30;
  std::vector<FapFrame> frames;
  int64_t number = 0;
  for (int i = 0; i < 200; ++i) {
    FapFrame f;
    number += 1 + static_cast<int64_t>(rng() % 3);
    f.frame_number = number;
    f.time_s = static_cast<double>(number) / info.fps;
    for (int fap = 3; fap <= 68; ++fap)
      if (rng() % 2) f.set(fap, static_cast<int32_t>(rng()) >> static_cast<int>(rng() % 31));
    if (rng() % 2) {
      f.mask[0] = FapMask::kPresent;
      f.viseme = {static_cast<int32_t>(rng() % 15), static_cast<int32_t>(rng() % 15),
                  static_cast<int32_t>(rng() % 64), rng() % 2 == 1};
    }
    if (rng() % 2) {
      f.mask[1] = FapMask::kPresent;
      f.expression = {static_cast<int32_t>(rng() % 7),
                      static_cast<int32_t>(rng() % 64),
                      static_cast<int32_t>(rng() % 7),
                      static_cast<int32_t>(rng() % 64),
                      rng() % 2 == 1,
                      rng() % 2 == 1};
    }
    frames.push_back(f);
  }
  auto back = read_all(write_all(info, frames), true);
  ASSERT_FALSE(back.error) << back.error->to_string();
  EXPECT_EQ(back.frames, frames);
}

TEST(FapTextWriter, HeaderNameAndRate) {
  StreamInfo info;
  info.name = "#my\tface name";
  info.fps = 29.97;
  EXPECT_EQ(fap_text_header(info, 7), "2.1 _my_face_name 29.97 7\n");
  info.name.clear();
  info.fps = 25;
  EXPECT_EQ(fap_text_header(info, 0), "2.1 m4face 25 0\n");
}

TEST(FapTextWriter, InterpolateIsWrittenAsNotTransmitted) {
  FapFrame f;
  f.mask[2] = FapMask::kInterpolate;
  f.set(4, 9);
  std::string out;
  ASSERT_TRUE(append_fap_text_frame(f, out).ok());
  EXPECT_EQ(out, mask_line({4}) + "0 9\n");
}

TEST(FapTextWriter, RejectsInvalidFrames) {
  FapFrame f;
  f.mask[0] = FapMask::kPresent;
  f.viseme.select1 = 15;
  std::string out;
  Status s = append_fap_text_frame(f, out);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::kInvalid);
  EXPECT_NE(s.error().message.find("viseme_select1 = 15"), std::string::npos);
  FapFrame e;
  e.mask[1] = FapMask::kPresent;
  e.expression.intensity2 = 64;
  EXPECT_FALSE(append_fap_text_frame(e, out).ok());
  FapFrame n;
  n.frame_number = -1;
  EXPECT_FALSE(append_fap_text_frame(n, out).ok());
}

TEST(FapTextWriter, FileIsWrittenAtCommitOnly) {
  TempDir dir;
  auto path = dir.path / "out.fap";
  auto r = read_all(canonical_file());
  ASSERT_FALSE(r.error);
  auto w = FapTextWriter::open(path.string(), r.info);
  ASSERT_TRUE(w.ok()) << w.error().to_string();
  for (const FapFrame& f : r.frames) ASSERT_TRUE((*w)->write(f).ok());
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_EQ((*w)->frames_written(), 3);
  Status c = (*w)->commit();
  ASSERT_TRUE(c.ok()) << c.error().to_string();
  EXPECT_EQ(slurp(path), canonical_file());
  EXPECT_EQ(dir.entries(), 1u);  // no temporary file left
  EXPECT_FALSE((*w)->write(r.frames[0]).ok());
}

TEST(FapTextWriter, AbandonedWriterLeavesNothing) {
  TempDir dir;
  auto path = dir.path / "out.fap";
  {
    std::ofstream(path) << "old";
    auto w = FapTextWriter::open(path.string(), StreamInfo{});
    ASSERT_TRUE(w.ok());
    FapFrame f;
    ASSERT_TRUE((*w)->write(f).ok());
    Status bad = (*w)->write(f);  // frame 0 again
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().kind, ErrorKind::kInvalid);
  }
  EXPECT_EQ(slurp(path), "old");
  EXPECT_EQ(dir.entries(), 1u);
}

// "-" writes to stdout at commit(); run in a child process whose stdout is a file.
TEST(FapTextWriter, WritesToStdout) {
  TempDir dir;
  const auto out = dir.path / "stdout.fap";
  auto r = read_all(canonical_file());
  ASSERT_FALSE(r.error);
  std::fflush(stdout);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (!std::freopen(out.c_str(), "wb", stdout)) _exit(2);
    auto w = FapTextWriter::open("-", r.info);
    if (!w.ok()) _exit(3);
    for (const FapFrame& f : r.frames)
      if (!(*w)->write(f).ok()) _exit(4);
    _exit((*w)->commit().ok() ? 0 : 5);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(slurp(out), canonical_file());
}

TEST(FapTextWriter, UnwritableFolderIsAnIoError) {
  auto w = FapTextWriter::open("/nonexistent-folder/out.fap", StreamInfo{});
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().kind, ErrorKind::kIo);
}

}  // namespace
}  // namespace m4face::codec::test
