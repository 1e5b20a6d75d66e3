#include "m4face/drive/timing.h"

#include <gtest/gtest.h>

#include <vector>

namespace m4face::drive {
namespace {

using codec::FapFrame;

// A stream over frames held in memory; counts how far it has been read.
class VectorStream : public codec::FapStream {
 public:
  VectorStream(std::vector<FapFrame> frames, double fps) : frames_(std::move(frames)) {
    info_.fps = fps;
  }
  const codec::StreamInfo& info() const override { return info_; }
  Result<bool> next(FapFrame& f) override {
    if (fail_at_ >= 0 && pos_ == static_cast<size_t>(fail_at_))
      return make_error(ErrorKind::kSyntax, "broken", {"x.fap", 7, 1, -1, ""});
    if (pos_ >= frames_.size()) return false;
    f = frames_[pos_++];
    return true;
  }
  const std::vector<std::string>& warnings() const override { return warnings_; }
  size_t pos_ = 0;
  int fail_at_ = -1;

 private:
  std::vector<FapFrame> frames_;
  codec::StreamInfo info_;
  std::vector<std::string> warnings_;
};

FapFrame frame(int64_t n, double t, int32_t v5) {
  FapFrame f;
  f.frame_number = n;
  f.time_s = t;
  f.set(5, v5);
  return f;
}

TEST(FrameClock, UsesStreamTimesRebasedToTheFirstFrame) {
  FrameClock c(2);
  EXPECT_DOUBLE_EQ(c.time_of(frame(1, 0.5, 0)), 0);
  EXPECT_DOUBLE_EQ(c.time_of(frame(2, 1.0, 0)), 0.5);
  EXPECT_DOUBLE_EQ(c.time_of(frame(7, 3.5, 0)), 3.0);  // sparse numbers / skipped frames
}

TEST(FrameClock, FallsBackToFrameNumbersWhenTimesDoNotAdvance) {
  FrameClock c(10);
  EXPECT_DOUBLE_EQ(c.time_of(frame(0, 0, 0)), 0);
  EXPECT_DOUBLE_EQ(c.time_of(frame(1, 0, 0)), 0.1);
  EXPECT_DOUBLE_EQ(c.time_of(frame(5, 0, 0)), 0.5);
  EXPECT_DOUBLE_EQ(c.time_of(frame(3, 0, 0)), 0.5);  // backwards: clamped
  EXPECT_EQ(c.backward_frames(), 1);
}

TEST(FrameClock, BadFpsIsReplaced) {
  FrameClock c(0);
  EXPECT_TRUE(c.bad_fps());
  EXPECT_EQ(c.fps(), 25);
}

TEST(Sampler, InterpolatesLinearlyBetweenFrames) {
  VectorStream s({frame(0, 0, 0), frame(1, 0.1, 100), frame(2, 0.2, -100)}, 10);
  FapSampler sampler(s);
  FapValues v;
  auto at = [&](double t) {
    auto r = sampler.sample(t, v);
    EXPECT_TRUE(r.ok());
    return r.ok() && *r;
  };
  EXPECT_TRUE(at(0));
  EXPECT_DOUBLE_EQ(v.get(5), 0);
  EXPECT_TRUE(at(0.025));
  EXPECT_NEAR(v.get(5), 25, 1e-9);
  EXPECT_TRUE(at(0.1));
  EXPECT_NEAR(v.get(5), 100, 1e-9);
  EXPECT_TRUE(at(0.15));
  EXPECT_NEAR(v.get(5), 0, 1e-9);
  EXPECT_TRUE(at(0.25));  // after the last frame, before the end (0.2 + 1/10)
  EXPECT_NEAR(v.get(5), -100, 1e-9);
  EXPECT_FALSE(at(0.3));
  EXPECT_NEAR(sampler.end_time(), 0.3, 1e-12);
  EXPECT_EQ(sampler.frames_read(), 3);
}

TEST(Sampler, ReadsLazily) {
  std::vector<FapFrame> frames;
  for (int i = 0; i < 1000; ++i) frames.push_back(frame(i, i / 25.0, i));
  VectorStream s(frames, 25);
  FapSampler sampler(s);
  FapValues v;
  ASSERT_TRUE(sampler.sample(0.5, v).ok());
  EXPECT_NEAR(v.get(5), 12.5 * 1, 1e-6);
  EXPECT_LE(s.pos_, 15u);  // only what the time needs
  EXPECT_EQ(sampler.end_time(), -1);
}

TEST(Sampler, ResamplesToAnotherRateWithoutInterpolation) {
  VectorStream s({frame(0, 0, 10), frame(1, 0.5, 20)}, 2);
  SamplerSettings st;
  st.interpolate = false;
  FapSampler sampler(s, st);
  FapValues v;
  std::vector<double> got;
  for (int k = 0;; ++k) {
    auto r = sampler.sample(k / 4.0, v);
    ASSERT_TRUE(r.ok());
    if (!*r) break;
    got.push_back(v.get(5));
  }
  EXPECT_EQ(got, (std::vector<double>{10, 10, 20, 20}));
}

TEST(Sampler, ErrorsPropagateAndTimeMustNotGoBack) {
  VectorStream s({frame(0, 0, 1), frame(1, 0.04, 2), frame(2, 0.08, 3)}, 25);
  s.fail_at_ = 2;
  FapSampler sampler(s);
  FapValues v;
  ASSERT_TRUE(sampler.sample(0.01, v).ok());
  auto back = sampler.sample(0.0, v);
  ASSERT_FALSE(back.ok());
  EXPECT_EQ(back.error().kind, ErrorKind::kUsage);
  auto bad = sampler.sample(0.05, v);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().where.line, 7);
}

TEST(Sampler, EmptyStream) {
  VectorStream s({}, 25);
  FapSampler sampler(s);
  FapValues v;
  auto r = sampler.sample(0, v);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(*r);
}

}  // namespace
}  // namespace m4face::drive
