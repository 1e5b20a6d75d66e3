// Phonemes and their times in recorded speech, with PocketSphinx (5prealpha, Debian 12's
// libpocketsphinx3) and its en-us acoustic model (pocketsphinx-en-us).
// - Without a transcript: phoneme recognition (the allphone search with the model's
//   phone language model, context-independent phones).
// - With one: forced alignment. Each transcript word is looked up in the model's CMU
//   dictionary (all its pronunciations become alternatives); a word it lacks becomes a
//   free sequence of phones. The phones are the words of a grammar (JSGF) that the
//   finite-state search aligns to the audio, with optional silences and fillers between
//   them, so every phone gets its own start and end.
// The audio is one utterance at 16 kHz, mono (kRecognizerRate): a 10 ms frame resolution.
// Silence keeps the mouth closed: a segment more than 40 dB below the recording's loudest
// 10 ms (or below -60 dBFS) is silence, whatever the recogniser made of it.
// Safe on any audio; the transcript is untrusted text.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/base/log.h"
#include "m4face/fapu/result.h"
#include "m4face/speech/phoneme_timeline.h"

namespace m4face::speech {

inline constexpr int kRecognizerRate = 16000;

struct RecognizerSettings {
  // The acoustic model's folder (holding en-us/, cmudict-en-us.dict and
  // en-us-phone.lm.bin). Empty: $M4FACE_POCKETSPHINX_MODEL, else the Debian package's.
  std::string model_dir;
  // The pronunciation dictionary's size limit, checked before reading (kLimitExceeded
  // naming the file); the model's own is 3.2 MB.
  uint64_t max_dictionary_bytes = uint64_t{64} << 20;
  // Receives what was tolerated (words not in the dictionary, a failed alignment that
  // fell back to recognition). May be empty.
  WarnFn warn;  // m4face/base/log.h
};

// Phoneme recognition. Segments carry ARPAbet phones ("SIL" for silence and fillers) and
// cover the audio without gaps. Errors: kMissing when the model is not installed,
// kInvalid for audio shorter than 0.1 s.
Result<PhonemeTimeline> recognize_phonemes(std::span<const int16_t> samples_16k,
                                           const RecognizerSettings& settings = {});

// Forced alignment to `transcript`. When the grammar cannot be aligned to the audio (the
// transcript does not match it), warns and returns recognize_phonemes(). Errors as
// recognize_phonemes, and kInvalid for a transcript without a word.
Result<PhonemeTimeline> align_transcript(std::span<const int16_t> samples_16k,
                                         std::string_view transcript,
                                         const RecognizerSettings& settings = {});

// The alignment grammar of a transcript (JSGF text) and the words the dictionary lacks.
// Words are lower-cased; characters other than letters, digits and apostrophes separate
// them. The dictionary (a line per pronunciation: the word, "(N)" for the Nth one, then
// the model's phones, separated by blanks) is read whole and checked line by line.
// Errors: kMissing (no dictionary), kInvalid (no word), kIo (not a regular file or a
// pipe), kLimitExceeded (larger than max_dictionary_bytes), kSyntax naming the file, line
// and column (a line without phones, or a phone the model does not have).
struct TranscriptGrammar {
  std::string jsgf;
  std::vector<std::string> unknown_words;
  int words = 0;
};
Result<TranscriptGrammar> transcript_grammar(std::string_view transcript,
                                             const RecognizerSettings& settings = {});

// The model folder the settings resolve to.
std::string resolve_model_dir(const RecognizerSettings& settings);

}  // namespace m4face::speech
