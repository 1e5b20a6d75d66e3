// open_fap_stream(): content sniffing, not file names.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "fap_test_util.h"
#include "m4face/codec/stream.h"

namespace m4face::codec::test {
namespace {

std::filesystem::path temp_file(const std::string& name, const std::string& bytes) {
  auto p = std::filesystem::temp_directory_path() /
           ("m4face_stream_" + std::to_string(getpid()) + "_" + name);
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

TEST(OpenFapStream, TextWhateverTheName) {
  auto p = temp_file("looks_binary.fba", canonical_file());
  auto s = open_fap_stream(p.string());
  std::filesystem::remove(p);
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  EXPECT_EQ((*s)->info().format, "fap");
  EXPECT_EQ((*s)->info().byte_size, static_cast<int64_t>(canonical_file().size()));
  FapFrame f;
  auto got = (*s)->next(f);
  ASSERT_TRUE(got.ok());
  EXPECT_TRUE(*got);
  EXPECT_EQ(f.get(48), -300);
}

// The FBA start code is never read as text: either the FBA decoder reads it, or it
// reports a binary (non-line) error.
TEST(OpenFapStream, FbaStartCodeIsNotText) {
  auto p = temp_file("bitstream.fap", std::string("\x00\x00\x01\xba\x12\x34", 6));
  auto s = open_fap_stream(p.string());
  std::filesystem::remove(p);
  if (s.ok()) {
    EXPECT_EQ((*s)->info().format, "fba");
  } else {
    EXPECT_EQ(s.error().where.line, -1) << s.error().to_string();
    EXPECT_EQ(s.error().message.find("header line"), std::string::npos) << s.error().to_string();
  }
}

TEST(OpenFapStream, ShortAndEmptyInputsAreText) {
  for (std::string bytes :
       {std::string(), std::string("\x00\x00", 2), std::string("\x00\x00\x01", 3)}) {
    auto p = temp_file("short.fap", bytes);
    auto s = open_fap_stream(p.string());
    std::filesystem::remove(p);
    ASSERT_FALSE(s.ok());
    EXPECT_GE(s.error().where.line, 1) << s.error().to_string();
  }
}

TEST(OpenFapStream, MissingFileAndFolderAreIoErrors) {
  auto s = open_fap_stream("/nonexistent/talk.fap");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::kIo);
  EXPECT_EQ(s.error().where.file, "/nonexistent/talk.fap");
  auto d = open_fap_stream(std::filesystem::temp_directory_path().string());
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().kind, ErrorKind::kIo);
}

}  // namespace
}  // namespace m4face::codec::test
