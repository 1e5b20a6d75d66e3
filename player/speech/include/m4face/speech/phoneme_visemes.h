// Phonemes to MPEG-4 visemes (spec §4.1: 0 sil, 1 PP, 2 FF, 3 TH, 4 DD, 5 kk, 6 CH, 7 SS,
// 8 nn, 9 RR, 10 aa, 11 E, 12 ih, 13 oh, 14 ou).
//
// Two phoneme sets are mapped:
// - espeak-ng's phoneme mnemonics (the names its phoneme events carry). The English table
//   lists every phoneme of espeak-ng's "en" and "en-us" phoneme tables (with the base
//   tables they include: pauses, vowels, liquids, stops, fricatives, nasals); the reasons
//   per entry are in src/phoneme_visemes.cpp. Phonemes of other languages go through
//   rule_viseme(): the mnemonic's leading letters (espeak-ng's ASCII-IPA spelling) say the
//   place of articulation or the vowel quality.
// - PocketSphinx's en-us phones (CMU ARPAbet, 39 phones plus SIL and the fillers).
//
// A diphthong maps to two visemes, the first for its first part and the second for its
// glide. Glottal sounds (h, the glottal stop) shape no viseme of their own: they are
// "transparent", and the visemes around them shape the mouth through coarticulation.
// Everything here is constant data, safe on any input.
#pragma once

#include <optional>
#include <span>
#include <string_view>

namespace m4face::speech {

// A viseme number 0..14, or kTransparent.
inline constexpr int kTransparent = -1;

struct VisemePair {
  int first = 0;              // 0..14, or kTransparent
  int second = kTransparent;  // a diphthong's glide (0..14), else kTransparent
  friend bool operator==(const VisemePair&, const VisemePair&) = default;
};

struct PhonemeEntry {
  std::string_view phoneme;  // espeak-ng mnemonic or ARPAbet phone
  VisemePair visemes;
  std::string_view example;  // an English word with the sound, or what the entry is
};

// The English espeak-ng table, one entry per mnemonic.
std::span<const PhonemeEntry> espeak_english_table();
// The ARPAbet table (PocketSphinx en-us), one entry per phone.
std::span<const PhonemeEntry> arpabet_table();

// The English table's entry, if it has one.
std::optional<VisemePair> find_espeak_english(std::string_view mnemonic);
// The rule for a mnemonic the English table does not list (any language's): pauses
// ("_...", "!", "||") are sil; otherwise by leading letters: p b m B -> PP; f v -> FF;
// T D -> TH; tS dZ S Z C -> CH; t d -> DD; s z -> SS; k g q c J x X G Q N -> kk;
// n l L -> nn; r R -> RR; w -> ou; j -> ih; h ? -> transparent; vowels by their first
// letter: a A & -> aa; e E @ 3 V -> E; i I -> ih; o O 0 W -> oh; u U y Y -> ou; a second
// vowel letter after the first (aI, aU, eI, oI ...) adds the glide as the second viseme.
// Anything else is transparent.
VisemePair rule_viseme(std::string_view mnemonic);
// The English table, else the rule.
VisemePair espeak_viseme(std::string_view mnemonic);
// ARPAbet, case-insensitive, stress digits (AH0, IY1) ignored. SIL, fillers (+NSN+,
// +SPN+, <sil>, <s>, </s>, [NOISE] ...) and unknown phones are sil.
VisemePair arpabet_viseme(std::string_view phone);

}  // namespace m4face::speech
