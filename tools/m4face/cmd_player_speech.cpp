#include "cmd_player_speech.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "command.h"
#include "m4face/fapu/tables.h"

namespace m4face::cli {

Result<std::string> read_text_file(const std::string& path, const std::string& what) {
  std::ifstream file;
  if (path != "-") {
    file.open(path, std::ios::binary);
    if (!file)
      return make_error(ErrorKind::kIo, "cannot read the " + what, Location{path, -1, -1, -1, ""});
  }
  std::istream& in = path == "-" ? std::cin : file;
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxTextBytes)
      return make_error(
          ErrorKind::kLimitExceeded,
          "the " + what + " is larger than " + std::to_string(kMaxTextBytes) + " bytes",
          Location{path, -1, -1, -1, ""});
  }
  if (in.bad())
    return make_error(ErrorKind::kIo, "cannot read the " + what, Location{path, -1, -1, -1, ""});
  return text;
}

Result<TempDir> TempDir::create() {
  const char* dir = std::getenv("TMPDIR");
  std::string templ = std::string(dir && *dir ? dir : "/tmp") + "/m4face-speech-XXXXXX";
  if (!mkdtemp(templ.data()))
    return make_error(ErrorKind::kIo, templ + ": cannot create a temporary folder");
  return TempDir(templ);
}

TempDir::~TempDir() {
  if (path_.empty()) return;
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void add_animate_options(CLI::App& sub, AnimateOptions& o, bool expression) {
  sub.add_flag("--still", o.still,
               "Only the mouth (and --expression) move: no blinks, head motion or eye saccades");
  if (expression)
    sub.add_option("--expression", o.expression,
                   "Hold an expression under the speech: NAME[:WEIGHT], NAME one of joy, sadness, "
                   "anger, fear, disgust, surprise, WEIGHT 0..1 (default 1), e.g. joy:0.6");
  sub.add_option("--seed", o.seed, "Seed of the blinks', head motion's and saccades' randomness")
      ->capture_default_str();
}

Result<speech::AnimationSettings> animation_settings(const AnimateOptions& o, double fps) {
  speech::AnimationSettings s;
  s.fps = fps;
  s.alive = !o.still;
  s.seed = o.seed;
  if (!o.expression.empty()) {
    auto e = speech::parse_expression(o.expression);
    if (!e.ok()) {
      Error err = e.error();
      err.message = "--expression: " + err.message;
      return err;
    }
    s.expression = e->expression;
    s.expression_weight = e->weight;
  }
  return s;
}

void add_voice_options(CLI::App& sub, VoiceOptions& o) {
  sub.add_option("--voice", o.voice,
                 "espeak-ng voice: a language (en, en-us, en-gb, de, fr, ...) with an optional "
                 "variant (en-us+f3)")
      ->capture_default_str();
  sub.add_option("--rate", o.rate, "Speech rate in words per minute, 80..450")
      ->capture_default_str();
}

Result<Spoken> speak(const std::string& text, const VoiceOptions& voice,
                     const speech::AnimationSettings& animation) {
  speech::SynthSettings ss;
  ss.voice = voice.voice;
  ss.rate_wpm = voice.rate;
  auto sp = speech::synthesize(text, ss);
  if (!sp.ok()) return sp.error();
  auto frames = speech::animate(sp->phonemes, sp->duration_s(), animation);
  if (!frames.ok()) return frames.error();
  return Spoken{std::move(*sp), std::move(*frames)};
}

Status write_phonemes(const std::string& path, const speech::PhonemeTimeline& phonemes) {
  const auto name = [](int v) {
    return v < 0 ? std::string("-") : std::string(fapu::visemes()[static_cast<size_t>(v)].name);
  };
  std::string text;
  for (const speech::PhonemeSegment& p : phonemes) {
    char times[48];
    std::snprintf(times, sizeof times, "%.3f %.3f ", p.start_s, p.end_s);
    text += times + p.phoneme + " " + name(p.visemes.first);
    if (p.visemes.second >= 0) text += "+" + name(p.visemes.second);
    text += "\n";
  }
  const std::string tmp = path + ".m4face-tmp";
  std::ofstream f(tmp, std::ios::binary);
  f << text;
  f.close();
  if (!f || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return make_error(ErrorKind::kIo, "cannot write the phonemes", Location{path, -1, -1, -1, ""});
  }
  return {};
}

int fail_with(const char* cmd, const Error& e) {
  fail(cmd, e.to_string());
  return e.kind == ErrorKind::kUsage ? kExitUsage : kExitFailure;
}

}  // namespace m4face::cli
