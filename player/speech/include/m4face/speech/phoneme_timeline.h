// Phonemes with their times: what speech synthesis (espeak-ng) and speech recognition
// (PocketSphinx) produce, and what the coarticulation model turns into mouth motion.
#pragma once

#include <string>
#include <vector>

#include "m4face/speech/phoneme_visemes.h"

namespace m4face::speech {

struct PhonemeSegment {
  std::string phoneme;  // as its source names it (espeak-ng mnemonic or ARPAbet phone)
  VisemePair visemes;
  double start_s = 0;  // seconds from the first audio sample
  double end_s = 0;    // > start_s
};

using PhonemeTimeline = std::vector<PhonemeSegment>;

}  // namespace m4face::speech
