// Reads espeak-ng's compiled phoneme tables (espeak-ng-data/phontab), to check the
// phoneme -> viseme table against the phonemes espeak-ng really has. Layout (espeak-ng
// 1.51 synthdata.c, LoadPhData): a byte with the number of tables and 3 of padding; per
// table a byte with its phoneme count, a byte with the index + 1 of the table it includes
// (0: none), 2 of padding, a 32-byte name, then 16-byte PHONEME_TAB entries (uint32
// mnemonic of up to 4 characters, first in the low byte; uint32 flags; uint16 program;
// uint8 code, type, start_type, end_type, std_length, length_mod).
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

namespace m4face::speech_test {

// espeak-ng phoneme types (phoneme.h).
enum PhonemeType : uint8_t {
  kPause = 0,
  kStress = 1,
  kVowel = 2,
  kLiquid = 3,
  kStop = 4,
  kVStop = 5,
  kFricative = 6,
  kVFricative = 7,
  kNasal = 8,
  kVirtual = 9,
};

struct PhonemeTable {
  std::string name;
  int includes = -1;  // index of the included table, -1 for none
  std::map<int, std::pair<uint8_t, std::string>> phonemes;  // code -> (type, mnemonic)
};

inline std::vector<PhonemeTable> read_phontab(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  const std::string d{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  std::vector<PhonemeTable> tables;
  if (d.size() < 4) return tables;
  const int n = static_cast<uint8_t>(d[0]);
  size_t p = 4;
  for (int i = 0; i < n && p + 36 <= d.size(); ++i) {
    PhonemeTable t;
    const int count = static_cast<uint8_t>(d[p]);
    t.includes = static_cast<uint8_t>(d[p + 1]) - 1;
    p += 4;
    t.name = std::string(d.c_str() + p, strnlen(d.c_str() + p, 32));
    p += 32;
    for (int k = 0; k < count && p + 16 <= d.size(); ++k, p += 16) {
      std::string mnemonic(d.data() + p, strnlen(d.data() + p, 4));
      const int code = static_cast<uint8_t>(d[p + 10]);
      const auto type = static_cast<uint8_t>(d[p + 11]);
      t.phonemes[code] = {type, mnemonic};
    }
    tables.push_back(std::move(t));
  }
  return tables;
}

// A table's phonemes with those of the tables it includes (later ones override earlier).
// The root table "base" only reserves codes (every entry of type 0, pause, including
// placeholders such as "1" and "t#" that other tables define): it is left out.
inline std::map<int, std::pair<uint8_t, std::string>> full_table(
    const std::vector<PhonemeTable>& tables, int index) {
  std::map<int, std::pair<uint8_t, std::string>> out;
  if (index < 0 || index >= static_cast<int>(tables.size())) return out;
  if (tables[static_cast<size_t>(index)].includes >= 0 &&
      tables[static_cast<size_t>(index)].includes < index)
    out = full_table(tables, tables[static_cast<size_t>(index)].includes);
  if (tables[static_cast<size_t>(index)].name == "base") return out;
  for (const auto& [code, v] : tables[static_cast<size_t>(index)].phonemes) out[code] = v;
  return out;
}

// Phonemes that can be spoken: pauses and real sounds, not stress marks, virtual
// phonemes or control entries (unprintable names).
inline bool spoken_type(uint8_t type, const std::string& name) {
  if (name.empty()) return false;
  for (char c : name)
    if (static_cast<unsigned char>(c) < 0x20) return false;
  return type == kPause || (type >= kVowel && type <= kNasal);
}

}  // namespace m4face::speech_test
