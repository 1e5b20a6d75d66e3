// Encode throughput of the media layer on synthetic frames (a scrolling, finely textured
// gradient with a moving box: every pixel changes every frame, harder for x264 than a
// talking head on a still background), side by side with the usual workaround of writing PNG frames
// and running the ffmpeg command-line tool on them.
//
//   build/bench/bench_video --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// items_per_second is frames per second (wall clock; libx264 uses both cores).
#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <time.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "color_convert.h"  // player/video/src: private to the library
#include "m4face/video/frame_pipeline.h"
#include "m4face/video/mp4_writer.h"
#include "m4face/video/png_sequence_writer.h"
#include "media_check.h"

extern "C" {
#include <libswscale/swscale.h>
}

namespace m4face::video {
namespace {

constexpr int kFrames = 100;
constexpr int kDistinct = 25;

// CPU seconds used by this process (all threads: libx264's included) and, separately, by
// its finished children (the ffmpeg tool). On a shared machine wall time is noisy; CPU
// time per frame says what two idle cores could do.
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}
double children_cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_CHILDREN, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
}

class CpuMeter {
 public:
  CpuMeter() : self_(process_cpu_seconds()), children_(children_cpu_seconds()) {}
  // Adds cpu_ms_per_frame (this process and its children) to the state's counters.
  void report(benchmark::State& state, int64_t frames) const {
    const double cpu = (process_cpu_seconds() - self_) + (children_cpu_seconds() - children_);
    state.counters["cpu_ms_per_frame"] = 1000.0 * cpu / static_cast<double>(frames);
  }

 private:
  double self_;
  double children_;
};

const char* const kPresetNames[] = {"ultrafast", "superfast", "veryfast", "faster", "medium"};

// Content 0: the textured scrolling gradient (worst case); 1: the head-like picture.
std::vector<std::vector<uint8_t>> frames_for(const FrameFormat& f, int64_t content = 0) {
  std::vector<std::vector<uint8_t>> v;
  for (int i = 0; i < kDistinct; ++i) {
    v.emplace_back(f.bytes());
    if (content == 0) {
      testing::make_textured_frame(f, i, v.back().data());
    } else {
      testing::make_head_like_frame(f, i, v.back().data());
    }
  }
  return v;
}

const char* content_name(int64_t content) {
  return content == 0 ? "textured" : "head-like";
}

// Encodes kFrames frames; returns false (and reports) on error.
bool encode(benchmark::State& state, const std::string& out, const Mp4Settings& s,
            const std::vector<std::vector<uint8_t>>& frames) {
  Result<std::unique_ptr<Mp4Writer>> w = Mp4Writer::open(out, s);
  if (!w) {
    state.SkipWithError(w.error().to_string().c_str());
    return false;
  }
  for (int i = 0; i < kFrames; ++i) {
    if (!(*w)->write_frame(frames[static_cast<size_t>(i % kDistinct)].data()).ok()) {
      state.SkipWithError("write_frame failed");
      return false;
    }
  }
  if (!(*w)->finish().ok()) {
    state.SkipWithError("finish failed");
    return false;
  }
  return true;
}

// Encode only, default settings: Mp4Writer::write_frame (RGBA -> YUV, x264) and finish.
void BM_EncodeDefault(benchmark::State& state) {
  Mp4Settings s;
  s.frame = {static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
             RowOrder::kBottomUp};
  const auto frames = frames_for(s.frame, state.range(2));
  state.SetLabel(content_name(state.range(2)));
  testing::TempDir dir("bench_default");
  CpuMeter cpu;
  for (auto _ : state) {
    if (!encode(state, dir.file("out.mp4"), s, frames)) return;
  }
  cpu.report(state, state.iterations() * kFrames);
  state.SetItemsProcessed(state.iterations() * kFrames);
  state.counters["kB_per_frame"] =
      static_cast<double>(std::filesystem::file_size(dir.file("out.mp4"))) / 1024.0 / kFrames;
}
BENCHMARK(BM_EncodeDefault)
    ->ArgsProduct({{640}, {480}, {0, 1}})
    ->ArgsProduct({{1280}, {720}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The choice of defaults: speed, size and PSNR (decoded frames against the input) per preset.
void BM_EncodePreset(benchmark::State& state) {
  Mp4Settings s;
  s.frame = {640, 480, RowOrder::kTopDown};
  s.preset = kPresetNames[state.range(0)];
  s.crf = static_cast<int>(state.range(1));
  const auto frames = frames_for(s.frame, state.range(2));
  testing::TempDir dir("bench_preset");
  CpuMeter cpu;
  for (auto _ : state) {
    if (!encode(state, dir.file("out.mp4"), s, frames)) return;
  }
  cpu.report(state, state.iterations() * kFrames);
  state.SetItemsProcessed(state.iterations() * kFrames);
  state.SetLabel(s.preset + " crf " + std::to_string(s.crf) + " " + content_name(state.range(2)));
  state.counters["kB_per_frame"] =
      static_cast<double>(std::filesystem::file_size(dir.file("out.mp4"))) / 1024.0 / kFrames;
  testing::MediaCheck mc = testing::check_media(dir.file("out.mp4"), {10, 60, 99});
  // Against the frame's own 4:2:0 round trip: the encoder's loss alone.
  double worst = 99;
  const int64_t idx[] = {10, 60, 99};
  for (size_t k = 0; k < 3; ++k) {
    const auto& src = frames[static_cast<size_t>(idx[k] % kDistinct)];
    const std::vector<uint8_t> best = testing::yuv420_round_trip(src.data(), 640, 480);
    worst = std::min(worst, testing::psnr_rgb(best.data(), mc.frames[k].data(), 640, 480));
  }
  state.counters["min_psnr_db"] = worst;
}
BENCHMARK(BM_EncodePreset)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {20}, {0, 1}})
    ->ArgsProduct({{2}, {18, 23}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The workaround, same frames: PngSequenceWriter (zlib level 1), then
// `ffmpeg -framerate 25 -i frame_%06d.png -c:v libx264 -pix_fmt yuv420p out.mp4`.
void BM_PngPlusFfmpegCli(benchmark::State& state) {
  if (!testing::have_ffmpeg_cli()) {
    state.SkipWithError("the ffmpeg command-line tool is not installed");
    return;
  }
  PngSequenceSettings ps;
  ps.frame = {static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
              RowOrder::kBottomUp};
  const auto frames = frames_for(ps.frame, 1);
  testing::TempDir dir("bench_cli");
  const std::string cmd = "ffmpeg -hide_banner -loglevel error -y -framerate 25 -i " +
                          dir.file("png/frame_%06d.png") + " -c:v libx264 -pix_fmt yuv420p " +
                          dir.file("out.mp4");
  CpuMeter cpu;
  for (auto _ : state) {
    Result<std::unique_ptr<PngSequenceWriter>> w = PngSequenceWriter::open(dir.file("png"), ps);
    if (!w) {
      state.SkipWithError(w.error().to_string().c_str());
      return;
    }
    for (int i = 0; i < kFrames; ++i) {
      if (!(*w)->write_frame(frames[static_cast<size_t>(i % kDistinct)].data()).ok()) {
        state.SkipWithError("PNG write failed");
        return;
      }
    }
    if (!(*w)->finish().ok() || std::system(cmd.c_str()) != 0) {
      state.SkipWithError("ffmpeg failed");
      return;
    }
  }
  cpu.report(state, state.iterations() * kFrames);
  state.SetItemsProcessed(state.iterations() * kFrames);
}
BENCHMARK(BM_PngPlusFfmpegCli)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The whole frame pipeline with a stand-in renderer that keeps the render thread busy
// for `range(2)` microseconds per frame (the GL renderer's measured 2-4 ms at 640x480),
// then copies a frame: what `m4face render` can reach when encoding overlaps rendering.
// Arguments: width, height, busy microseconds, content.
void BM_PipelineWithSimulatedRender(benchmark::State& state) {
  Mp4Settings s;
  s.frame = {static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
             RowOrder::kBottomUp};
  const auto frames = frames_for(s.frame, state.range(3));
  state.SetLabel(content_name(state.range(3)));
  const auto busy = std::chrono::microseconds(state.range(2));
  testing::TempDir dir("bench_pipeline");
  PipelineSettings ps;
  ps.frame = s.frame;
  ps.frame_count = kFrames;
  RenderFn render = [&](int64_t i, uint8_t* rgba) {
    const auto until = std::chrono::steady_clock::now() + busy;
    while (std::chrono::steady_clock::now() < until) {
    }
    const auto& src = frames[static_cast<size_t>(i % kDistinct)];
    std::copy(src.begin(), src.end(), rgba);
    return Status{};
  };
  CpuMeter cpu;
  for (auto _ : state) {
    Result<std::unique_ptr<Mp4Writer>> w = Mp4Writer::open(dir.file("out.mp4"), s);
    if (!w) {
      state.SkipWithError(w.error().to_string().c_str());
      return;
    }
    FrameSink* sinks[] = {w->get()};
    if (!run_frame_pipeline(ps, render, sinks).ok()) {
      state.SkipWithError("pipeline failed");
      return;
    }
  }
  cpu.report(state, state.iterations() * kFrames);
  state.SetItemsProcessed(state.iterations() * kFrames);
}
BENCHMARK(BM_PipelineWithSimulatedRender)
    ->Args({640, 480, 0, 1})
    ->Args({640, 480, 3000, 1})
    ->Args({640, 480, 3000, 0})
    ->Args({1280, 720, 3000, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// `--png-dir` alone: PngSequenceWriter at its default zlib level.
void BM_PngSequence(benchmark::State& state) {
  PngSequenceSettings ps;
  ps.frame = {static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
              RowOrder::kBottomUp};
  const auto frames = frames_for(ps.frame);
  testing::TempDir dir("bench_png");
  CpuMeter cpu;
  for (auto _ : state) {
    Result<std::unique_ptr<PngSequenceWriter>> w = PngSequenceWriter::open(dir.file("png"), ps);
    if (!w) {
      state.SkipWithError(w.error().to_string().c_str());
      return;
    }
    for (int i = 0; i < kFrames; ++i) {
      if (!(*w)->write_frame(frames[static_cast<size_t>(i % kDistinct)].data()).ok()) {
        state.SkipWithError("PNG write failed");
        return;
      }
    }
    if (!(*w)->finish().ok()) {
      state.SkipWithError("PNG finish failed");
      return;
    }
  }
  cpu.report(state, state.iterations() * kFrames);
  state.SetItemsProcessed(state.iterations() * kFrames);
}
BENCHMARK(BM_PngSequence)->Args({640, 480})->Unit(benchmark::kMillisecond)->UseRealTime();

// The RGBA (bottom-up) to YUV 4:2:0 conversion alone, as Mp4Writer configures it.
void BM_ColourConversion(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0));
  const int h = static_cast<int>(state.range(1));
  const FrameFormat f{w, h, RowOrder::kBottomUp};
  const std::vector<uint8_t> rgba = testing::make_frame(f, 3);
  SwsContext* sws = sws_getContext(w, h, AV_PIX_FMT_RGBA, w, h, AV_PIX_FMT_YUV420P, SWS_BILINEAR,
                                   nullptr, nullptr, nullptr);
  std::vector<uint8_t> yuv(static_cast<size_t>(w) * h * 3 / 2);
  uint8_t* dst[3] = {yuv.data(), yuv.data() + w * h, yuv.data() + w * h * 5 / 4};
  const int dst_stride[3] = {w, w / 2, w / 2};
  const uint8_t* src[1] = {rgba.data() + static_cast<ptrdiff_t>(h - 1) * f.stride()};
  const int src_stride[1] = {-static_cast<int>(f.stride())};
  for (auto _ : state) {
    sws_scale(sws, src, src_stride, 0, h, dst, dst_stride);
    benchmark::DoNotOptimize(yuv.data());
  }
  sws_freeContext(sws);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ColourConversion)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMillisecond);

// The conversion Mp4Writer runs (detail::RgbaToYuv420: libyuv's when the build has it,
// else the libswscale one above), on the top-down frames `m4face render` reads back. It
// runs on the encoder's thread, beside the render thread: what a conversion on the GL
// side (a shader pass into Y, U and V planes, read back at 1.5 bytes a pixel) would take
// off the encoder and put on the render thread (BM_RenderStagesBackground in
// bench_render_mp4 times a full-frame pass on llvmpipe).
void BM_ColourConversionUsed(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0));
  const int h = static_cast<int>(state.range(1));
  const FrameFormat f{w, h, RowOrder::kTopDown};
  const std::vector<uint8_t> rgba = testing::make_frame(f, 3);
  auto conv = detail::RgbaToYuv420::create(f);
  if (!conv.ok()) return state.SkipWithError(conv.error().to_string().c_str());
  std::vector<uint8_t> yuv(static_cast<size_t>(w) * h * 3 / 2);
  uint8_t* const dst[3] = {yuv.data(), yuv.data() + w * h, yuv.data() + w * h * 5 / 4};
  const int dst_stride[3] = {w, w / 2, w / 2};
  for (auto _ : state) {
    conv->convert(rgba.data(), dst, dst_stride);
    benchmark::DoNotOptimize(yuv.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(conv->uses_libyuv() ? "libyuv" : "libswscale");
}
BENCHMARK(BM_ColourConversionUsed)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace m4face::video

BENCHMARK_MAIN();
