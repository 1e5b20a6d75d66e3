// AudioPlayer through SDL2's dummy driver (SDL_AUDIODRIVER=dummy, set by CTest): it
// consumes audio in real time, so the clock can be checked against the wall clock.
#include "m4face/video/audio_player.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "media_check.h"

namespace m4face::video {
namespace {

using namespace std::chrono_literals;
using testing::TempDir;

// CTest sets SDL_AUDIODRIVER=dummy; this keeps a direct run of the binary working too.
void use_dummy_driver() {
  setenv("SDL_AUDIODRIVER", "dummy", 0);
}

TEST(AudioPlayer, ClockFollowsPlayback) {
  use_dummy_driver();
  TempDir dir("player_clock");
  testing::write_wav(dir.file("a.wav"), 22050, 1, 1.0);
  Result<std::unique_ptr<AudioPlayer>> p = AudioPlayer::open(dir.file("a.wav"));
  ASSERT_TRUE(p.ok()) << p.error().to_string();
  AudioPlayer& player = **p;
  EXPECT_NEAR(player.duration(), 1.0, 0.01);
  EXPECT_EQ(player.clock(), 0.0);
  EXPECT_FALSE(player.playing());
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(player.clock(), 0.0);  // paused at open

  const auto start = std::chrono::steady_clock::now();
  player.play();
  std::this_thread::sleep_for(400ms);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double t = player.clock();
  EXPECT_GT(t, wall - 0.15);
  EXPECT_LT(t, wall + 0.05);

  player.pause();
  const double paused = player.clock();
  std::this_thread::sleep_for(150ms);
  EXPECT_NEAR(player.clock(), paused, 0.06);

  player.seek(0.8);
  EXPECT_NEAR(player.clock(), 0.8, 0.05);
  player.play();
  for (int i = 0; i < 100 && !player.finished(); ++i) std::this_thread::sleep_for(20ms);
  EXPECT_TRUE(player.finished());
  std::this_thread::sleep_for(100ms);
  EXPECT_NEAR(player.clock(), 1.0, 0.01);
}

TEST(AudioPlayer, SeekClamps) {
  use_dummy_driver();
  TempDir dir("player_seek");
  testing::write_wav(dir.file("a.wav"), 48000, 2, 0.5);
  Result<std::unique_ptr<AudioPlayer>> p = AudioPlayer::open(dir.file("a.wav"));
  ASSERT_TRUE(p.ok()) << p.error().to_string();
  (*p)->seek(-3);
  EXPECT_EQ((*p)->clock(), 0.0);
  (*p)->seek(99);
  EXPECT_NEAR((*p)->clock(), 0.5, 1e-3);
  EXPECT_TRUE((*p)->finished());
}

TEST(AudioPlayer, NoAudioDeviceFailsClearly) {
  TempDir dir("player_nodevice");
  testing::write_wav(dir.file("a.wav"), 48000, 2, 0.5);
  setenv("SDL_AUDIODRIVER", "m4face-no-such-driver", 1);
  Result<std::unique_ptr<AudioPlayer>> p = AudioPlayer::open(dir.file("a.wav"));
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.error().kind, ErrorKind::kIo);
  EXPECT_NE(p.error().message.find("no audio device"), std::string::npos) << p.error().message;
}

TEST(AudioPlayer, BadFileFailsBeforeTheDevice) {
  TempDir dir("player_badfile");
  Result<std::unique_ptr<AudioPlayer>> p = AudioPlayer::open(dir.file("missing.wav"));
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.error().kind, ErrorKind::kIo);
  EXPECT_EQ(p.error().where.file, dir.file("missing.wav"));
}

}  // namespace
}  // namespace m4face::video
