// Helpers shared by `m4face say`, `m4face lipsync` and `m4face play --say`: the options
// that shape the animation, speaking a text into a FAP stream and a WAV file in a
// temporary folder, and a temporary folder that removes itself.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "m4face/codec/fap_frame.h"
#include "m4face/fapu/result.h"
#include "m4face/speech/animation.h"
#include "m4face/speech/espeak_synth.h"

namespace m4face::cli {

// A fresh folder in $TMPDIR (else /tmp), removed with its contents by the destructor.
class TempDir {
 public:
  static Result<TempDir> create();
  TempDir(TempDir&& other) noexcept : path_(std::move(other.path_)) { other.path_.clear(); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  TempDir& operator=(TempDir&&) = delete;
  ~TempDir();
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  explicit TempDir(std::string path) : path_(std::move(path)) {}
  std::string path_;
};

// The most bytes of text `say --text-file` and `lipsync --text-file` read (about 170,000
// words, far more than anyone speaks in one file).
inline constexpr size_t kMaxTextBytes = size_t{1} << 20;

// The text of `path` ("-": stdin), read once (a FIFO or a device works) and at most
// kMaxTextBytes of it: kLimitExceeded past that (/dev/zero was read forever), kIo when it
// cannot be read. `what` names it in the error ("text file", "transcript").
Result<std::string> read_text_file(const std::string& path, const std::string& what);

struct AnimateOptions {
  bool still = false;
  std::string expression;  // "NAME:W", or empty
  uint32_t seed = 1;
};
// --still, --expression, --seed.
// `expression`: also --expression (FAP 2 under the speech). `play` leaves it out: there
// --expression is the muscle driver's (cmd_player_muscle_options.h), which works with --say
// as with a stream.
void add_animate_options(CLI::App& sub, AnimateOptions& o, bool expression = true);
// The settings they give, at `fps`; kUsage for a bad --expression.
Result<speech::AnimationSettings> animation_settings(const AnimateOptions& o, double fps);

struct VoiceOptions {
  std::string voice = speech::SynthSettings{}.voice;
  int rate = speech::SynthSettings{}.rate_wpm;
};
// --voice, --rate.
void add_voice_options(CLI::App& sub, VoiceOptions& o);

struct Spoken {
  speech::Speech speech;
  std::vector<codec::FapFrame> frames;
};
// Speaks `text` and animates it at `fps`.
Result<Spoken> speak(const std::string& text, const VoiceOptions& voice,
                     const speech::AnimationSettings& animation);

// Writes "START END PHONEME VISEME" lines (seconds; the viseme's name, "-" for a
// transparent phoneme, "a+b" for a diphthong) through a temporary file. Errors: kIo.
Status write_phonemes(const std::string& path, const speech::PhonemeTimeline& phonemes);

// Exit code for an error: kExitUsage for kUsage, else kExitFailure; prints it.
int fail_with(const char* cmd, const Error& e);

}  // namespace m4face::cli
