// ProgressBar: the line's content, and silence when not on a terminal or when quiet.
#include "progress_bar.h"

#include <gtest/gtest.h>

#include <string>

namespace m4face::cli {
namespace {

std::string contents(std::FILE* f) {
  std::rewind(f);
  std::string s;
  for (int c; (c = std::fgetc(f)) != EOF;) s.push_back(static_cast<char>(c));
  return s;
}

TEST(ProgressBar, FormatsFramesRateAndTimeLeft) {
  EXPECT_EQ(ProgressBar::format_line("render", 50, 200, 2.0, 10),
            "render [###.......] 50/200 frames  25.0 fps  0:06 left");
  EXPECT_EQ(ProgressBar::format_line("render", 200, 200, 4.0, 4),
            "render [####] 200/200 frames  50.0 fps  0:00 left");
  EXPECT_EQ(ProgressBar::format_line("r", 7, 0, 0.0, 4), "r 7 frames  0.0 fps");
  EXPECT_EQ(ProgressBar::format_line("r", 0, 9000, 0.0, 2), "r [..] 0/9000 frames  0.0 fps");
  EXPECT_EQ(ProgressBar::format_line("r", 10, 9010, 1.0, 2),
            "r [..] 10/9010 frames  10.0 fps  15:00 left");
}

TEST(ProgressBar, DrawsInPlaceWhenForced) {
  std::FILE* f = std::tmpfile();
  {
    ProgressBar bar(10, "enc", ProgressMode::kAlways, f);
    EXPECT_TRUE(bar.enabled());
    for (int i = 1; i <= 10; ++i) bar.update(i);
    bar.finish();
    bar.finish();
  }
  const std::string s = contents(f);
  std::fclose(f);
  EXPECT_EQ(s.front(), '\r');
  EXPECT_NE(s.find("10/10 frames"), std::string::npos);
  EXPECT_EQ(s.back(), '\n');
  EXPECT_EQ(s.find('\n'), s.size() - 1);
}

TEST(ProgressBar, QuietOffTerminalOrWhenAsked) {
  std::FILE* f = std::tmpfile();
  {
    ProgressBar auto_bar(10, "enc", ProgressMode::kAuto, f);
    EXPECT_FALSE(auto_bar.enabled());
    auto_bar.update(10);
    auto_bar.finish();
    ProgressBar quiet(10, "enc", ProgressMode::kNever, f);
    quiet.update(5);
    quiet.finish();
  }
  EXPECT_EQ(contents(f), "");
  std::fclose(f);
}

}  // namespace
}  // namespace m4face::cli
