// The phoneme -> viseme tables (see the header). Choices follow what the lips, jaw and
// tongue tip do on the sound, since that is all a viseme shows:
// - bilabials (p b m, the bilabial fricative B) close the lips: PP;
// - labiodentals f v: FF; dentals (th) TH; alveolar stops and flaps (t d, the US flap
//   t#, dental t[ d[) DD; alveolar fricatives s z SS; postalveolars and palatal
//   fricatives (sh zh ch j, C as in German ich) CH; velar, uvular and palatal stops and
//   fricatives (k g x, ng) kk; n and the l family nn; the r family RR;
// - w is rounded (ou) and j (y as in yes) spread (ih);
// - vowels by jaw height and rounding: open ones (a, A: as in father, the US "lot" vowel
//   when it is [a]) aa; mid front and central ones (e, E, schwa @, strut V) E; close
//   front ones (i, I) ih; mid and open back rounded ones (o, O, 0 as in British "lot") oh;
//   close back rounded ones (u, U) ou; r-coloured vowels (3 in US "bird", "butter") RR;
// - diphthongs: their first part, then their glide (aI: aa then ih; oU: oh then ou);
//   vowel + r sequences (A@ "car", O@ "more" in en-us) end in RR, vowel + schwa in E;
// - syllabic consonants (m- n- l- N-) take their consonant's viseme, @L (syllabic l as
//   in "apple") is schwa then nn;
// - h and the glottal stop ? have no lip shape of their own: transparent;
// - pauses are sil.
#include "m4face/speech/phoneme_visemes.h"

#include <array>
#include <cctype>
#include <string>

namespace m4face::speech {
namespace {

constexpr int sil = 0, PP = 1, FF = 2, TH = 3, DD = 4, kk = 5, CH = 6, SS = 7, nn = 8, RR = 9,
              aa = 10, E = 11, ih = 12, oh = 13, ou = 14, T_ = kTransparent;

constexpr PhonemeEntry kEspeakEnglish[] = {
    // Pauses.
    {"_", {sil}, "short pause"},
    {"_:", {sil}, "pause (comma, end of clause)"},
    {"_!", {sil}, "pause"},
    {"_::", {sil}, "long pause"},
    {"_;_", {sil}, "pause"},
    {"_X1", {sil}, "pause"},
    {"_^_", {sil}, "language switch"},
    {"_|", {sil}, "pause"},
    {"||", {sil}, "word boundary"},
    // Vowels.
    {"0", {oh}, "lot (British)"},
    {"0#", {oh}, "lot, unstressed"},
    {"02", {oh}, "lot, variant"},
    {"3", {RR}, "butter (US r-coloured schwa)"},
    {"3:", {RR}, "bird"},
    {"@", {E}, "about (schwa)"},
    {"@#", {E}, "schwa, variant"},
    {"@-", {E}, "schwa, shortened"},
    {"@2", {E}, "schwa, unstressed 'the'"},
    {"@5", {ou}, "schwa in 'to' (rounded)"},
    {"@L", {E, nn}, "apple (syllabic l)"},
    {"A#", {aa}, "bath (US)"},
    {"A:", {aa}, "father"},
    {"A@", {aa, RR}, "car"},
    {"A~", {aa}, "nasal a (French loans)"},
    {"E", {E}, "bed"},
    {"E#", {E}, "bed, unstressed"},
    {"E2", {E}, "bed, variant"},
    {"I", {ih}, "tip"},
    {"I#", {ih}, "roses (reduced)"},
    {"I2", {ih}, "tip, unstressed"},
    {"I2#", {ih}, "tip, reduced"},
    {"IR", {ih, RR}, "near (US)"},
    {"N-", {kk}, "syllabic ng"},
    {"O", {oh}, "thought (short)"},
    {"O2", {oh}, "thought, variant"},
    {"O:", {oh}, "thought"},
    {"O@", {oh, RR}, "more"},
    {"OI", {oh, ih}, "boy"},
    {"O~", {oh}, "nasal o (French loans)"},
    {"U", {ou}, "book"},
    {"U@", {ou, RR}, "cure"},
    {"V", {E}, "strut"},
    {"VR", {E, RR}, "hurry (British)"},
    {"a", {aa}, "trap"},
    {"a#", {E}, "reduced a (about)"},
    {"a#2", {E}, "reduced a, variant"},
    {"a2", {aa}, "trap, variant"},
    {"aI", {aa, ih}, "price"},
    {"aI2", {aa, ih}, "price (Scottish)"},
    {"aI3", {aa, RR}, "fire (US)"},
    {"aI@", {aa, E}, "fire"},
    {"aU", {aa, ou}, "mouth"},
    {"aU@", {aa, E}, "hour"},
    {"aa", {aa}, "bath"},
    {"e", {E}, "bed (close)"},
    {"e#", {E}, "e, reduced"},
    {"e:", {E}, "e, long"},
    {"e@", {E, RR}, "square"},
    {"eI", {E, ih}, "face"},
    {"i", {ih}, "happy"},
    {"i:", {ih}, "fleece"},
    {"i@", {ih, E}, "near"},
    {"i@3", {ih, RR}, "near (US)"},
    {"l-", {nn}, "syllabic l"},
    {"m-", {PP}, "syllabic m"},
    {"n-", {nn}, "syllabic n"},
    {"o", {oh}, "o (foreign words)"},
    {"o:", {oh}, "o, long"},
    {"o@", {oh, RR}, "force"},
    {"oU", {oh, ou}, "goat"},
    {"oU#", {oh, ou}, "goat, unstressed"},
    {"u", {ou}, "u (foreign words)"},
    {"u:", {ou}, "goose"},
    // Liquids and glides.
    {"**", {RR}, "r, variant"},
    {";", {T_}, "palatal modifier"},
    {"L", {nn}, "palatal l"},
    {"L/", {nn}, "l, variant"},
    {"R", {RR}, "r, trilled"},
    {"R2", {RR}, "r, variant"},
    {"R3", {RR}, "r, variant"},
    {"j", {ih}, "yes"},
    {"l", {nn}, "let"},
    {"l.", {nn}, "retroflex l"},
    {"l/", {nn}, "dark l (full)"},
    {"l/2", {nn}, "dark l"},
    {"l/3", {nn}, "dark l"},
    {"l^", {nn}, "palatal l"},
    {"r", {RR}, "red"},
    {"r-", {RR}, "linking r"},
    {"r.", {RR}, "retroflex r"},
    {"r/", {RR}, "r, final"},
    {"w", {ou}, "wet"},
    // Stops.
    {"*", {DD}, "tap"},
    {"?", {T_}, "glottal stop"},
    {"J", {kk}, "palatal stop (voiced)"},
    {"b", {PP}, "bed"},
    {"c", {kk}, "palatal stop"},
    {"d", {DD}, "dog"},
    {"d#", {DD}, "d, variant"},
    {"dZ", {CH}, "judge"},
    {"dZ;", {CH}, "palatalised dZ"},
    {"d[", {DD}, "dental d"},
    {"g", {kk}, "go"},
    {"k", {kk}, "cat"},
    {"p", {PP}, "pen"},
    {"q", {kk}, "uvular stop"},
    {"t", {DD}, "top"},
    {"t#", {DD}, "butter (US flap)"},
    {"t2", {DD}, "t, unreleased"},
    {"tS", {CH}, "church"},
    {"tS;", {CH}, "palatalised tS"},
    {"t[", {DD}, "dental t"},
    // Fricatives.
    {"#X1", {T_}, "aspiration"},
    {"B", {PP}, "bilabial fricative"},
    {"C", {CH}, "palatal fricative (German ich)"},
    {"D", {TH}, "this"},
    {"J^", {CH}, "voiced palatal fricative"},
    {"Q", {kk}, "voiced velar fricative"},
    {"Q\"", {kk}, "voiced uvular fricative"},
    {"Q^", {kk}, "voiced velar fricative, variant"},
    {"S", {CH}, "ship"},
    {"S;", {CH}, "palatalised sh"},
    {"T", {TH}, "thin"},
    {"X", {kk}, "uvular fricative"},
    {"Z", {CH}, "measure"},
    {"Z;", {CH}, "palatalised zh"},
    {"f", {FF}, "fat"},
    {"h", {T_}, "hat"},
    {"l#", {nn}, "voiceless l"},
    {"r\"", {RR}, "r, uvular"},
    {"s", {SS}, "sit"},
    {"s.", {SS}, "retroflex s"},
    {"s;", {SS}, "palatalised s"},
    {"v", {FF}, "van"},
    {"v#", {FF}, "v, variant"},
    {"w#", {ou}, "which (voiceless w)"},
    {"x", {kk}, "loch"},
    {"z", {SS}, "zoo"},
    {"z#", {SS}, "z, devoiced"},
    {"z.", {SS}, "retroflex z"},
    {"z/2", {SS}, "z, variant"},
    {"z;", {SS}, "palatalised z"},
    // Nasals.
    {"N", {kk}, "sing"},
    {"m", {PP}, "man"},
    {"n", {nn}, "nut"},
    {"n.", {nn}, "retroflex n"},
    {"n^", {nn}, "palatal n"},
};

constexpr PhonemeEntry kArpabet[] = {
    {"AA", {aa}, "odd"},       {"AE", {aa}, "at"},      {"AH", {E}, "hut"},
    {"AO", {oh}, "ought"},     {"AW", {aa, ou}, "cow"}, {"AY", {aa, ih}, "hide"},
    {"B", {PP}, "be"},         {"CH", {CH}, "cheese"},  {"D", {DD}, "dee"},
    {"DH", {TH}, "thee"},      {"EH", {E}, "Ed"},       {"ER", {RR}, "hurt"},
    {"EY", {E, ih}, "ate"},    {"F", {FF}, "fee"},      {"G", {kk}, "green"},
    {"HH", {T_}, "he"},        {"IH", {ih}, "it"},      {"IY", {ih}, "eat"},
    {"JH", {CH}, "gee"},       {"K", {kk}, "key"},      {"L", {nn}, "lee"},
    {"M", {PP}, "me"},         {"N", {nn}, "knee"},     {"NG", {kk}, "ping"},
    {"OW", {oh, ou}, "oat"},   {"OY", {oh, ih}, "toy"}, {"P", {PP}, "pee"},
    {"R", {RR}, "read"},       {"S", {SS}, "sea"},      {"SH", {CH}, "she"},
    {"T", {DD}, "tea"},        {"TH", {TH}, "theta"},   {"UH", {ou}, "hood"},
    {"UW", {ou}, "two"},       {"V", {FF}, "vee"},      {"W", {ou}, "we"},
    {"Y", {ih}, "yield"},      {"Z", {SS}, "zee"},      {"ZH", {CH}, "seizure"},
    {"SIL", {sil}, "silence"},
};

bool starts(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

int vowel_letter(char c) {
  switch (c) {
    case 'a':
    case 'A':
    case '&':
      return aa;
    case 'e':
    case 'E':
    case '@':
    case '3':
    case 'V':
      return E;
    case 'i':
    case 'I':
      return ih;
    case 'o':
    case 'O':
    case '0':
    case 'W':
      return oh;
    case 'u':
    case 'U':
    case 'y':
    case 'Y':
      return ou;
    default:
      return T_;
  }
}

}  // namespace

std::span<const PhonemeEntry> espeak_english_table() {
  return kEspeakEnglish;
}
std::span<const PhonemeEntry> arpabet_table() {
  return kArpabet;
}

std::optional<VisemePair> find_espeak_english(std::string_view mnemonic) {
  for (const PhonemeEntry& e : kEspeakEnglish)
    if (e.phoneme == mnemonic) return e.visemes;
  return std::nullopt;
}

VisemePair rule_viseme(std::string_view m) {
  if (m.empty()) return {T_};
  if (m[0] == '_' || m[0] == '!' || starts(m, "||")) return {sil};
  // Consonants, longest spellings first.
  if (starts(m, "tS") || starts(m, "dZ") || starts(m, "ts") || starts(m, "dz")) return {CH};
  switch (m[0]) {
    case 'p':
    case 'b':
    case 'm':
    case 'B':
      return {PP};
    case 'f':
    case 'v':
      return {FF};
    case 'T':
    case 'D':
      return {TH};
    case 'S':
    case 'Z':
    case 'C':
      return {CH};
    case 't':
    case 'd':
    case '*':
      return {DD};
    case 's':
    case 'z':
      return {SS};
    case 'k':
    case 'g':
    case 'q':
    case 'c':
    case 'J':
    case 'x':
    case 'X':
    case 'G':
    case 'Q':
    case 'N':
      return {kk};
    case 'n':
    case 'l':
    case 'L':
      return {nn};
    case 'r':
    case 'R':
      return {RR};
    case 'w':
      return {ou};
    case 'j':
      return {ih};
    case 'h':
    case '?':
      return {T_};
    default:
      break;
  }
  const int first = vowel_letter(m[0]);
  if (first == T_) return {T_};
  VisemePair v{first};
  // A diphthong: a second vowel letter that changes the viseme (not a length mark ':').
  for (size_t i = 1; i < m.size(); ++i) {
    const int g = vowel_letter(m[i]);
    if (g != T_ && g != first) {
      v.second = g;
      break;
    }
  }
  return v;
}

VisemePair espeak_viseme(std::string_view mnemonic) {
  if (auto v = find_espeak_english(mnemonic)) return *v;
  return rule_viseme(mnemonic);
}

VisemePair arpabet_viseme(std::string_view phone) {
  std::string p;
  for (char c : phone)
    if (!std::isdigit(static_cast<unsigned char>(c)))
      p += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const PhonemeEntry& e : kArpabet)
    if (e.phoneme == p) return e.visemes;
  return {sil};
}

}  // namespace m4face::speech
