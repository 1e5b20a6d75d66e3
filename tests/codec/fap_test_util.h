// Helpers shared by the .fap tests: building .fap text and reading it back.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "m4face/codec/fap_text.h"

namespace m4face::codec::test {

// A mask line with the given FAPs set (68 entries, single spaces).
inline std::string mask_line(std::initializer_list<int> faps) {
  std::string s;
  for (int f = 1; f <= 68; ++f) {
    bool on = false;
    for (int x : faps) on = on || x == f;
    s += on ? '1' : '0';
    s += f < 68 ? ' ' : '\n';
  }
  return s;
}

// A canonical 3-frame file: FAP 1 and 2 with sub-values, changing masks.
inline std::string canonical_file() {
  return "2.1 talk 25 3\n" + mask_line({1, 2, 3, 48}) + "0 3 7 40 1 2 50 4 10 0 1 120 -300\n" +
         mask_line({3, 19, 20}) + "1 130 -1024 -1024\n" + mask_line({}) + "2\n";
}

struct ReadAll {
  StreamInfo info;  // valid when the header was read
  std::vector<FapFrame> frames;
  std::optional<Error> error;  // open or next() error
  std::vector<std::string> warnings;
};

inline ReadAll read_all(const std::string& text, bool strict = false, ReadSettings settings = {}) {
  settings.strict = strict;
  ReadAll r;
  auto stream = open_fap_text_memory(text, "t.fap", settings);
  if (!stream.ok()) {
    r.error = stream.error();
    return r;
  }
  r.info = (*stream)->info();
  FapFrame f;
  for (;;) {
    auto got = (*stream)->next(f);
    if (!got.ok()) {
      r.error = got.error();
      break;
    }
    if (!*got) break;
    r.frames.push_back(f);
  }
  r.warnings = (*stream)->warnings();
  return r;
}

}  // namespace m4face::codec::test
