// run_frame_pipeline against the sequential reference, cancellation, progress and errors
// from either side; failed runs leave no output. (Signals are the command's: tests/cli.)
#include "m4face/video/frame_pipeline.h"

#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <thread>

#include "m4face/video/mp4_writer.h"
#include "m4face/video/png_sequence_writer.h"
#include "media_check.h"

namespace m4face::video {
namespace {

using testing::make_frame;
using testing::TempDir;

// Records a hash of every frame it receives; optionally slow, or failing at one frame.
class RecordingSink final : public FrameSink {
 public:
  explicit RecordingSink(FrameFormat f, int fail_at = -1, bool slow = false)
      : format_(f), fail_at_(fail_at), slow_(slow) {}
  Status write_frame(const uint8_t* rgba) override {
    if (static_cast<int>(hashes.size()) == fail_at_) {
      return make_error(ErrorKind::kIo, "disk full (test)");
    }
    if (slow_) std::this_thread::sleep_for(std::chrono::microseconds(rng_() % 800));
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < format_.bytes(); ++i) h = (h ^ rgba[i]) * 1099511628211ull;
    hashes.push_back(h);
    return {};
  }
  Status finish() override {
    finished = true;
    return {};
  }
  const FrameFormat& format() const override { return format_; }
  int64_t frames_written() const override { return static_cast<int64_t>(hashes.size()); }

  std::vector<uint64_t> hashes;
  bool finished = false;

 private:
  FrameFormat format_;
  int fail_at_;
  bool slow_;
  std::mt19937 rng_{7};
};

PipelineSettings settings(int64_t frames, int queue = 4) {
  PipelineSettings s;
  s.frame = {96, 64, RowOrder::kBottomUp};
  s.frame_count = frames;
  s.queue_frames = queue;
  return s;
}

TEST(FramePipeline, MatchesTheSequentialReference) {
  for (int queue : {2, 3, 8}) {
    for (bool slow_render : {false, true}) {
      PipelineSettings s = settings(40, queue);
      std::mt19937 rng(static_cast<unsigned>(queue));
      RenderFn render = [&](int64_t i, uint8_t* rgba) {
        if (slow_render) std::this_thread::sleep_for(std::chrono::microseconds(rng() % 800));
        make_frame(s.frame, i, rgba);
        return Status{};
      };
      RecordingSink ref(s.frame), a(s.frame, -1, !slow_render), b(s.frame);
      FrameSink* ref_sinks[] = {&ref};
      ASSERT_TRUE(run_frames_sequential(s, render, ref_sinks).ok());
      FrameSink* sinks[] = {&a, &b};
      ASSERT_TRUE(run_frame_pipeline(s, render, sinks).ok());
      EXPECT_EQ(ref.hashes.size(), 40u);
      EXPECT_EQ(a.hashes, ref.hashes) << "queue " << queue;
      EXPECT_EQ(b.hashes, ref.hashes);
      EXPECT_TRUE(a.finished && b.finished && ref.finished);
    }
  }
}

TEST(FramePipeline, ReportsProgress) {
  for (bool threaded : {true, false}) {
    PipelineSettings s = settings(12);
    std::vector<int64_t> seen;  // on the encoder thread, read after the run has joined it
    s.progress = [&](int64_t done) { seen.push_back(done); };
    RecordingSink sink(s.frame);
    FrameSink* sinks[] = {&sink};
    const auto fill = [&](int64_t i, uint8_t* p) {
      make_frame(s.frame, i, p);
      return Status{};
    };
    ASSERT_TRUE(
        (threaded ? run_frame_pipeline(s, fill, sinks) : run_frames_sequential(s, fill, sinks))
            .ok());
    std::vector<int64_t> expected(12);
    for (int64_t i = 0; i < 12; ++i) expected[static_cast<size_t>(i)] = i + 1;
    EXPECT_EQ(seen, expected) << (threaded ? "threaded" : "sequential");
  }
}

struct OutputRun {
  TempDir dir{"pipeline_out"};
  Mp4Settings mp4;
  PngSequenceSettings png;
  std::unique_ptr<Mp4Writer> writer;
  std::unique_ptr<PngSequenceWriter> pngs;
  OutputRun() {
    testing::write_wav(dir.file("a.wav"), 48000, 2, 4.0);
    mp4.frame = {160, 120, RowOrder::kBottomUp};
    mp4.audio_path = dir.file("a.wav");
    png.frame = mp4.frame;
    writer = Mp4Writer::open(dir.file("out.mp4"), mp4).value();
    pngs = PngSequenceWriter::open(dir.file("png"), png).value();
  }
  Status run(const RenderFn& render, const std::atomic<bool>* cancel = nullptr) {
    PipelineSettings s;
    s.frame = mp4.frame;
    s.frame_count = 100;
    s.cancel = cancel;
    FrameSink* sinks[] = {writer.get(), pngs.get()};
    Status st = run_frame_pipeline(s, render, sinks);
    if (!st) {  // what the caller does with a failed run: drop the sinks
      writer.reset();
      pngs.reset();
    }
    return st;
  }
  // Everything but the input is gone, the PNG folder the writer created included.
  bool clean() const { return dir.entries() == std::vector<std::string>{"a.wav"}; }
};

TEST(FramePipeline, CompleteRunWritesBothOutputs) {
  OutputRun run;
  Status st = run.run([&](int64_t i, uint8_t* p) {
    make_frame(run.mp4.frame, i, p);
    return Status{};
  });
  ASSERT_TRUE(st.ok()) << st.error().to_string();
  EXPECT_EQ(TempDir::entries_of(run.dir.file("png")).size(), 100u);
  testing::MediaCheck mc = testing::check_media(run.dir.file("out.mp4"));
  EXPECT_EQ(mc.video.decoded_frames, 100);
  EXPECT_NEAR(mc.audio.duration, 4.0, 0.04);
}

TEST(FramePipeline, CancelMidwayLeavesNoOutput) {
  OutputRun run;
  std::atomic<bool> cancel{false};
  Status st = run.run(
      [&](int64_t i, uint8_t* p) {
        if (i == 30) cancel = true;
        make_frame(run.mp4.frame, i, p);
        return Status{};
      },
      &cancel);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("cancelled"), std::string::npos);
  EXPECT_TRUE(run.clean());
}

TEST(FramePipeline, RenderErrorStopsTheRun) {
  OutputRun run;
  Status st = run.run([&](int64_t i, uint8_t* p) {
    if (i == 5) return Status(make_error(ErrorKind::kInvalid, "renderer lost its context"));
    make_frame(run.mp4.frame, i, p);
    return Status{};
  });
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().message, "renderer lost its context");
  EXPECT_TRUE(run.clean());
}

TEST(FramePipeline, SinkErrorStopsTheRenderer) {
  PipelineSettings s = settings(1000, 3);
  RecordingSink failing(s.frame, 10);
  FrameSink* sinks[] = {&failing};
  int64_t rendered = 0;
  Status st = run_frame_pipeline(
      s,
      [&](int64_t i, uint8_t* p) {
        ++rendered;
        make_frame(s.frame, i, p);
        return Status{};
      },
      sinks);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().message, "disk full (test)");
  EXPECT_LE(rendered, 10 + 3 + 1);
  EXPECT_FALSE(failing.finished);
}

TEST(FramePipeline, RejectsMismatchedSinksAndBadSettings) {
  PipelineSettings s = settings(10);
  RecordingSink other({96, 64, RowOrder::kTopDown});
  FrameSink* sinks[] = {&other};
  auto render = [](int64_t, uint8_t*) { return Status{}; };
  EXPECT_EQ(run_frame_pipeline(s, render, sinks).error().kind, ErrorKind::kUsage);
  s.frame.rows = RowOrder::kTopDown;
  s.queue_frames = 1;
  EXPECT_EQ(run_frame_pipeline(s, render, sinks).error().kind, ErrorKind::kUsage);
  s.queue_frames = 4;
  s.frame_count = 0;
  EXPECT_EQ(run_frame_pipeline(s, render, sinks).error().kind, ErrorKind::kUsage);
}

}  // namespace
}  // namespace m4face::video
