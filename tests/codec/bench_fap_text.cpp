// Reading speed of the .fap text reader, in MB/s and frames/s, on a ~50 MB file generated
// at start into the system's temporary folder (removed at exit): Xface-like frames, 48
// FAPs per frame with 1-4 digit values, the mask switching every 10 frames.
//   build/bench/bench_fap_text --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// (the median row is the figure to quote).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "m4face/codec/fap_text.h"

namespace {

std::string g_path;
int64_t g_frames = 0;

void generate(const std::string& path, size_t target_bytes) {
  std::FILE* out = std::fopen(path.c_str(), "wb");
  if (!out) std::abort();
  std::mt19937 rng(1);
  std::string body;
  int64_t frames = 0;
  const size_t header_room = 64;
  while (body.size() + header_room < target_bytes) {
    const bool blink = (frames / 10) % 2 == 1;
    std::string mask, data = std::to_string(frames);
    for (int f = 1; f <= 68; ++f) {
      bool on = (f >= 3 && f <= 18) || (f >= 23 && f <= 26) || (f >= 31 && f <= 42) ||
                (f >= 48 && f <= 60) || f == 63 || (blink && (f == 19 || f == 20));
      mask += on ? '1' : '0';
      mask += f < 68 ? ' ' : '\n';
      if (on) data += ' ' + std::to_string(static_cast<int>(rng() % 4001) - 2000);
    }
    body += mask;
    body += data;
    body += '\n';
    ++frames;
  }
  std::fprintf(out, "2.1 bench 25 %lld\n", static_cast<long long>(frames));
  std::fwrite(body.data(), 1, body.size(), out);
  std::fclose(out);
  g_frames = frames;
}

void BM_ReadFapText(benchmark::State& state) {
  const auto bytes = static_cast<int64_t>(std::filesystem::file_size(g_path));
  int64_t frames = 0;
  for (auto _ : state) {
    auto s = m4face::codec::open_fap_text(g_path);
    if (!s.ok()) {
      state.SkipWithError(s.error().to_string().c_str());
      return;
    }
    m4face::codec::FapFrame f;
    frames = 0;
    for (;;) {
      auto got = (*s)->next(f);
      if (!got.ok()) {
        state.SkipWithError(got.error().to_string().c_str());
        return;
      }
      if (!*got) break;
      ++frames;
    }
    benchmark::DoNotOptimize(f);
  }
  if (frames != g_frames) state.SkipWithError("frame count differs");
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations() * frames),
                                                  benchmark::Counter::kIsRate);
  state.counters["MB/s"] = benchmark::Counter(static_cast<double>(state.iterations() * bytes) / 1e6,
                                              benchmark::Counter::kIsRate);
}
// Rates are per CPU second: the machine is shared, and wall time there measures the load.
BENCHMARK(BM_ReadFapText)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  g_path = (std::filesystem::temp_directory_path() /
            ("m4face_bench_" + std::to_string(getpid()) + ".fap"))
               .string();
  generate(g_path, 50u << 20);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove(g_path);
  return 0;
}
