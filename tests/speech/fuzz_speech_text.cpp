// Fuzz target: the text the speech commands parse from users: transcripts (lipsync --text,
// turned into an alignment grammar against a small dictionary), --expression values and
// phoneme names (the viseme tables and the rule for other languages). Any input gives a
// result or an Error, never a crash; a grammar is one JSGF rule with balanced brackets.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "m4face/speech/animation.h"
#include "m4face/speech/phoneme_visemes.h"
#include "m4face/speech/recognizer.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace m4face::speech;
  const std::string text(reinterpret_cast<const char*>(data), size);
  RecognizerSettings rs;
  rs.model_dir = M4FACE_SPEECH_FUZZ_MODEL;
  auto g = transcript_grammar(text, rs);
  if (g.ok()) {
    int depth = 0;
    for (char c : g->jsgf) {
      depth += c == '(' ? 1 : c == ')' ? -1 : 0;
      if (depth < 0) std::abort();
    }
    if (depth != 0 || g->words <= 0 || g->jsgf.find("public <utterance> =") == std::string::npos)
      std::abort();
    // A word is letters, digits and apostrophes only: nothing can break out of the rule.
    for (const std::string& w : g->unknown_words)
      if (w.find_first_of(" ;()|<>=*+[]") != std::string::npos) std::abort();
  }
  auto e = parse_expression(text);
  if (e.ok() && (e->expression < 0 || e->expression > 6 || e->weight < 0 || e->weight > 1))
    std::abort();
  for (size_t i = 0; i < text.size() && i < 64; i += 3) {
    const std::string m = text.substr(i, 4);
    for (VisemePair v : {espeak_viseme(m), rule_viseme(m), arpabet_viseme(m)})
      if (v.first < kTransparent || v.first > 14 || v.second < kTransparent || v.second > 14)
        std::abort();
  }
  return 0;
}
