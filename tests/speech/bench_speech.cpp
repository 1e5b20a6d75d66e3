// Accuracy and speed of the speech paths.
//
// Accuracy: sentences are synthesised with espeak-ng, whose phoneme events are the truth;
// lipsync's recogniser runs on the audio (through a WAV file and FFmpeg's resampler to
// 16 kHz, as `m4face lipsync` reads it), with the transcript (forced alignment) and
// without (phoneme recognition). Both timelines go through viseme_targets(), the visemes
// that drive the mouth, and are compared every 10 ms:
//   viseme_acc  share of frames with the same MPEG-4 viseme (15 classes)
//   class_acc   share with the same mouth class: closed (PP), lip-teeth (FF), rounded
//               (CH RR oh ou), open (aa E ih), other (sil TH DD kk SS nn)
//   closure_ms  median |time difference| between a true lip closure (a PP target's
//               centre) and the nearest found one within 200 ms
//   missed_pct  true closures with no found closure within 200 ms
//   false_pct   found closures with no true one within 200 ms (share of found ones)
//   x_realtime  seconds of audio recognised per second of processing
//   warnings    the recogniser's warnings (an alignment that fell back to recognition)
// Speed: `m4face say` of a ~10 s text to a 640x480 MP4, and `m4face lipsync` of the
// speech to .fap and to MP4, end to end through the program (x_realtime: seconds of
// speech per second of wall time). The machine's load changes these; run with
// --benchmark_repetitions=3 for medians.
#include <benchmark/benchmark.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "m4face/speech/audio_io.h"
#include "m4face/speech/coarticulation.h"
#include "m4face/speech/espeak_synth.h"
#include "m4face/speech/recognizer.h"

namespace m4face::speech {
namespace {

// Harvard sentences (IEEE 1969), lists 1 and 2.
const char* const kSentences[] = {
    "The birch canoe slid on the smooth planks.",
    "Glue the sheet to the dark blue background.",
    "It's easy to tell the depth of a well.",
    "These days a chicken leg is a rare dish.",
    "Rice is often served in round bowls.",
    "The juice of lemons makes fine punch.",
    "The box was thrown beside the parked truck.",
    "The hogs were fed chopped corn and garbage.",
    "Four hours of steady work faced us.",
    "A large size in stockings is hard to sell.",
    "The boy was there when the sun rose.",
    "A rod is used to catch pink salmon.",
    "The source of the huge river is the clear spring.",
    "Kick the ball straight and follow through.",
    "Help the woman get back to her feet.",
    "A pot of tea helps to pass the evening.",
};

const char* const kTenSeconds =
    "The birch canoe slid on the smooth planks. Glue the sheet to the dark blue background. "
    "It's easy to tell the depth of a well. These days a chicken leg is a rare dish. "
    "Rice is often served in round bowls.";

std::filesystem::path scratch() {
  const auto d = std::filesystem::path(M4FACE_BINARY_DIR) / "tests_tmp" /
                 ("bench_speech_" + std::to_string(getpid()));
  std::filesystem::create_directories(d);
  return d;
}

struct Sample {
  std::string text;
  PhonemeTimeline truth;
  std::vector<int16_t> audio16k;
  double duration = 0;
};

const std::vector<Sample>& samples() {
  static const std::vector<Sample> all = [] {
    std::vector<Sample> v;
    const std::string wav = (scratch() / "sample.wav").string();
    for (const char* text : kSentences) {
      auto sp = synthesize(text);
      if (!sp.ok() || !write_wav(wav, sp->samples, sp->sample_rate).ok()) std::abort();
      auto a = read_audio_mono(wav, kRecognizerRate);
      if (!a.ok()) std::abort();
      v.push_back({text, sp->phonemes, std::move(*a), sp->duration_s()});
    }
    return v;
  }();
  return all;
}

int viseme_at(const std::vector<VisemeTarget>& t, double time) {
  for (const VisemeTarget& v : t)
    if (time >= v.start_s && time < v.end_s) return v.viseme;
  return 0;
}

int mouth_class(int v) {
  switch (v) {
    case 1:
      return 0;
    case 2:
      return 1;
    case 6:
    case 9:
    case 13:
    case 14:
      return 2;
    case 10:
    case 11:
    case 12:
      return 3;
    default:
      return 4;
  }
}

std::vector<double> closures(const std::vector<VisemeTarget>& t) {
  std::vector<double> c;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i].viseme != 1) continue;
    size_t j = i;
    while (j + 1 < t.size() && t[j + 1].viseme == 1) ++j;
    c.push_back(0.5 * (t[i].start_s + t[j].end_s));
    i = j;
  }
  return c;
}

double nearest(const std::vector<double>& xs, double x) {
  double best = 1e9;
  for (double y : xs) best = std::min(best, std::abs(y - x));
  return best;
}

void accuracy(benchmark::State& state, bool with_transcript) {
  const auto& all = samples();
  double frames = 0, same = 0, same_class = 0, audio_s = 0, busy_s = 0;
  double truth_closures = 0, missed = 0, found_closures = 0, false_closures = 0;
  std::vector<double> errors;
  double warnings = 0;  // alignments that fell back to recognition, unknown words
  RecognizerSettings rs;
  rs.warn = [&](const std::string&) { warnings += 1; };
  for (auto _ : state) {
    for (const Sample& s : all) {
      const auto t0 = std::chrono::steady_clock::now();
      auto found =
          with_transcript ? align_transcript(s.audio16k, s.text) : recognize_phonemes(s.audio16k);
      busy_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!found.ok()) {
        state.SkipWithError(found.error().to_string().c_str());
        return;
      }
      audio_s += s.duration;
      const auto truth = viseme_targets(s.truth, s.duration);
      const auto got = viseme_targets(*found, s.duration);
      for (double t = 0.005; t < s.duration; t += 0.01) {
        const int a = viseme_at(truth, t), b = viseme_at(got, t);
        frames += 1;
        same += a == b;
        same_class += mouth_class(a) == mouth_class(b);
      }
      const auto tc = closures(truth), gc = closures(got);
      for (double c : tc) {
        truth_closures += 1;
        const double e = nearest(gc, c);
        if (e <= 0.2)
          errors.push_back(e * 1000);
        else
          missed += 1;
      }
      for (double c : gc) {
        found_closures += 1;
        false_closures += nearest(tc, c) > 0.2;
      }
    }
  }
  std::sort(errors.begin(), errors.end());
  state.counters["viseme_acc"] = same / frames;
  state.counters["class_acc"] = same_class / frames;
  state.counters["closure_ms"] = errors.empty() ? -1 : errors[errors.size() / 2];
  state.counters["missed_pct"] = 100 * missed / std::max(1.0, truth_closures);
  state.counters["false_pct"] = 100 * false_closures / std::max(1.0, found_closures);
  state.counters["closures"] = truth_closures / static_cast<double>(state.iterations());
  state.counters["x_realtime"] = audio_s / busy_s;
  state.counters["warnings"] = warnings;
}

void BM_LipsyncAccuracyAligned(benchmark::State& state) {
  accuracy(state, true);
}
void BM_LipsyncAccuracyRecognised(benchmark::State& state) {
  accuracy(state, false);
}
BENCHMARK(BM_LipsyncAccuracyAligned)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_LipsyncAccuracyRecognised)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

double ten_second_duration() {
  static const double d = [] {
    auto sp = synthesize(kTenSeconds);
    return sp.ok() ? sp->duration_s() : 0.0;
  }();
  return d;
}

// Runs the program; the wall time in seconds, or a negative value on failure.
double run_cli(const std::string& args) {
  const std::string cmd = quote(M4FACE_CLI_PATH) + " " + args + " >/dev/null 2>&1";
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system(cmd.c_str());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? s : -1;
}

void cli(benchmark::State& state, const std::string& args) {
  double wall = 0;
  for (auto _ : state) {
    const double s = run_cli(args);
    if (s < 0) {
      state.SkipWithError(("m4face " + args + " failed").c_str());
      return;
    }
    state.SetIterationTime(s);
    wall += s;
  }
  state.counters["speech_s"] = ten_second_duration();
  state.counters["x_realtime"] =
      ten_second_duration() * static_cast<double>(state.iterations()) / wall;
}

void BM_SayMp4(benchmark::State& state) {
  cli(state,
      "say " + quote(kTenSeconds) + " --quiet -o " + quote((scratch() / "say.mp4").string()));
}
void BM_SayFapWav(benchmark::State& state) {
  cli(state, "say " + quote(kTenSeconds) + " --quiet --fap " +
                 quote((scratch() / "say.fap").string()) + " --wav " +
                 quote((scratch() / "say.wav").string()));
}
void BM_LipsyncFap(benchmark::State& state, bool transcript) {
  const std::string wav = (scratch() / "speech.wav").string();
  if (!std::filesystem::exists(wav) &&
      run_cli("say " + quote(kTenSeconds) + " --wav " + quote(wav)) < 0) {
    state.SkipWithError("cannot make the speech");
    return;
  }
  cli(state, "lipsync " + quote(wav) + (transcript ? " --text " + quote(kTenSeconds) : "") +
                 " --quiet -o " + quote((scratch() / "lipsync.fap").string()));
}
void BM_LipsyncMp4(benchmark::State& state) {
  const std::string wav = (scratch() / "speech.wav").string();
  if (!std::filesystem::exists(wav) &&
      run_cli("say " + quote(kTenSeconds) + " --wav " + quote(wav)) < 0) {
    state.SkipWithError("cannot make the speech");
    return;
  }
  cli(state, "lipsync " + quote(wav) + " --text " + quote(kTenSeconds) + " --quiet -o " +
                 quote((scratch() / "lipsync.mp4").string()));
}
BENCHMARK(BM_SayMp4)->Iterations(1)->Unit(benchmark::kSecond)->UseManualTime();
BENCHMARK(BM_SayFapWav)->Iterations(1)->Unit(benchmark::kSecond)->UseManualTime();
BENCHMARK_CAPTURE(BM_LipsyncFap, aligned, true)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseManualTime();
BENCHMARK_CAPTURE(BM_LipsyncFap, recognised, false)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseManualTime();
BENCHMARK(BM_LipsyncMp4)->Iterations(1)->Unit(benchmark::kSecond)->UseManualTime();

}  // namespace
}  // namespace m4face::speech

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ec;
  std::filesystem::remove_all(m4face::speech::scratch(), ec);
  return 0;
}
