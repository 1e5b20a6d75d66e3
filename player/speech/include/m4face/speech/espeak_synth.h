// Text to speech with espeak-ng, with the phonemes' sample positions (its phoneme events).
// espeak-ng keeps global state: calls are serialised by a lock inside; safe from any
// thread, one synthesis at a time.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/fapu/result.h"
#include "m4face/speech/phoneme_timeline.h"

namespace m4face::speech {

struct SynthSettings {
  std::string voice = "en-us";  // an espeak-ng voice name or language (en, en-us, de, fr+f3, ...)
  int rate_wpm = 175;           // words per minute, 80..450 (espeak-ng's range)
  double lead_s = 0.3;          // silence before the speech (the face starts at rest)
  double tail_s = 0.3;          // silence after it
};

struct Speech {
  int sample_rate = 0;           // Hz (22050 for espeak-ng's voices)
  std::vector<int16_t> samples;  // mono PCM, lead and tail silence included
  // The phonemes espeak-ng spoke, with espeak-ng's mnemonics and times from the first
  // sample (so shifted by lead_s); each ends where the next begins. Pauses included.
  PhonemeTimeline phonemes;
  double duration_s() const {
    return sample_rate > 0 ? static_cast<double>(samples.size()) / sample_rate : 0;
  }
};

// Speaks UTF-8 `text`. Errors: kInvalid for text with nothing to say (empty or only
// blanks) or an unknown voice (the message lists the English voices), kUsage for a rate
// outside 80..450 or negative lead/tail, kMissing when espeak-ng's data cannot be found,
// kLimitExceeded beyond `max_seconds` of speech.
Result<Speech> synthesize(std::string_view text, const SynthSettings& settings = {},
                          double max_seconds = 3600);

// The voices espeak-ng knows, by name (for --list-voices and error messages).
std::vector<std::string> list_voices();

// espeak-ng's data folder (where its phontab lives), "" when espeak-ng does not start.
std::string espeak_data_path();

}  // namespace m4face::speech
