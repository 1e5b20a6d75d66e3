// FBA codec benchmark: encode and decode speed (frames/s) per sample file and on two long
// synthetic streams (a random walk; a symmetric face whose pairs are interpolated), and
// the bitrate (kbit/s) at fap_quant 1 and 4 beside the size of the same .fap text
// compressed with xz -9 and gzip -9 (counters; -1 when the tool is absent), and the
// fap_quant 1 size without interpolated pairs (fba_q1_all_bytes).
//   build-*/bench/bench_fba --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "fba_frames.h"
#include "m4face/codec/fba.h"
#include "m4face/codec/stream.h"

namespace {

using namespace m4face;
using namespace m4face::codec;

struct Sample {
  std::string name, path;
  std::vector<FapFrame> frames;
  double fps = 25;
};

double duration_s(const Sample& s) {
  if (s.frames.empty()) return 0;
  return static_cast<double>(s.frames.back().frame_number - s.frames.front().frame_number + 1) /
         s.fps;
}

int64_t command_output_size(const std::string& cmd) {
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  int64_t n = 0;
  char buf[4096];
  size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, p)) > 0) n += static_cast<int64_t>(got);
  return pclose(p) == 0 ? n : -1;
}

std::vector<uint8_t> encode(const Sample& s, int fq, bool pairs = true) {
  FbaEncoderSettings es;
  es.fap_quant = fq;
  es.fps = s.fps;
  es.interpolate_pairs = pairs;
  return encode_fba(s.frames, es).value();
}

void bm_encode(benchmark::State& state, const Sample* s) {
  size_t bytes = 0;
  for (auto _ : state) {
    std::vector<uint8_t> b = encode(*s, 1);
    bytes = b.size();
    benchmark::DoNotOptimize(b.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(s->frames.size()));
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * static_cast<int64_t>(s->frames.size())),
      benchmark::Counter::kIsRate);
  const double d = duration_s(*s);
  if (s->path.empty()) return;
  const std::vector<uint8_t> q4 = encode(*s, 4);
  state.counters["fba_q1_bytes"] = static_cast<double>(bytes);
  state.counters["fba_q4_bytes"] = static_cast<double>(q4.size());
  state.counters["fba_q1_all_bytes"] = static_cast<double>(encode(*s, 1, false).size());
  state.counters["kbps_q1"] = d > 0 ? static_cast<double>(bytes) * 8 / d / 1000 : 0;
  state.counters["kbps_q4"] = d > 0 ? static_cast<double>(q4.size()) * 8 / d / 1000 : 0;
  state.counters["text_bytes"] = static_cast<double>(std::filesystem::file_size(s->path));
  state.counters["xz9_bytes"] =
      static_cast<double>(command_output_size("xz -9 -c '" + s->path + "'"));
  state.counters["gzip9_bytes"] =
      static_cast<double>(command_output_size("gzip -9 -c '" + s->path + "'"));
}

void bm_decode(benchmark::State& state, const Sample* s) {
  const std::vector<uint8_t> bytes = encode(*s, 1);
  for (auto _ : state) {
    Result<std::vector<FapFrame>> out = decode_fba(bytes);
    if (!out.ok()) {
      state.SkipWithError(out.error().to_string().c_str());
      return;
    }
    benchmark::DoNotOptimize(out->data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * static_cast<int64_t>(s->frames.size())),
      benchmark::Counter::kIsRate);
}

std::vector<Sample>& samples() {
  static std::vector<Sample> all;
  return all;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<Sample>& all = samples();
  all.reserve(32);
  Sample synthetic;
  synthetic.name = "synthetic_66faps_10000";
  synthetic.frames = fba_test::random_walk_frames(10000, 1, 1);
  all.push_back(std::move(synthetic));
  Sample symmetric;
  symmetric.name = "synthetic_symmetric_10000";
  symmetric.frames = fba_test::symmetric_frames(10000, 1, 1, 0);
  all.push_back(std::move(symmetric));
  const std::filesystem::path dir = std::filesystem::path(M4FACE_SHARED_DIR) / "samples";
  std::error_code ec;
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(dir, ec)) {
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
      if (e.path().extension() == ".fap") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& p : files) {
    auto stream = open_fap_stream(p.string());
    if (!stream.ok()) continue;
    Sample s;
    s.name = p.parent_path().filename().string() + "/" + p.filename().string();
    s.path = p.string();
    s.fps = (*stream)->info().fps;
    FapFrame f;
    for (;;) {
      Result<bool> more = (*stream)->next(f);
      if (!more.ok() || !more.value()) break;
      s.frames.push_back(f);
    }
    all.push_back(std::move(s));
  }
  for (const Sample& s : all) {
    benchmark::RegisterBenchmark(("fba_encode/" + s.name).c_str(), bm_encode, &s);
    benchmark::RegisterBenchmark(("fba_decode/" + s.name).c_str(), bm_decode, &s);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
