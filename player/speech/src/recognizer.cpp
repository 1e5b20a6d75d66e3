// PocketSphinx 5prealpha: a decoder is configured by a cmd_ln argument list, fed the whole
// utterance at once (full_utt: the model's batch cepstral mean normalisation sees all of
// it) and read back segment by segment (ps_seg_iter: word, start and end frame; with the
// allphone search and with the phone grammar the "words" are phones). Two settings matter
// beyond the model's own: -remove_silence no (its voice activity detector drops silent
// frames, and the segments' frame numbers then no longer match the audio's time), and
// -dither yes with a fixed seed (digital silence, exact zeros, gives cepstra that derail
// long alignments: "Final result does not match the grammar"; 1 LSB of reproducible
// noise does not).
#include "m4face/speech/recognizer.h"

#include <pocketsphinx.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>

#include "m4face/base/read_file.h"

namespace m4face::speech {
namespace {

constexpr double kFrameSeconds = 0.01;  // -frate 100

// The 39 ARPAbet phones of the en-us model.
constexpr const char* kPhones[] = {"AA", "AE", "AH", "AO", "AW", "AY", "B",  "CH", "D",  "DH",
                                   "EH", "ER", "EY", "F",  "G",  "HH", "IH", "IY", "JH", "K",
                                   "L",  "M",  "N",  "NG", "OW", "OY", "P",  "R",  "S",  "SH",
                                   "T",  "TH", "UH", "UW", "V",  "W",  "Y",  "Z",  "ZH"};

// By a table of the one- and two-letter names (a dictionary's 900 000 phones are each
// looked up: a search of the list took 0.2 s of a transcript's grammar).
bool is_phone(std::string_view w) {
  static const std::array<bool, 27 * 27> table = [] {
    std::array<bool, 27 * 27> t{};
    for (std::string_view p : kPhones)
      t[(p[0] - 'A') * 27 + (p.size() > 1 ? p[1] - 'A' + 1 : 0)] = true;
    return t;
  }();
  auto letter = [](char c) { return c >= 'A' && c <= 'Z'; };
  if (w.empty() || w.size() > 2 || !letter(w[0]) || (w.size() == 2 && !letter(w[1]))) return false;
  return table[(w[0] - 'A') * 27 + (w.size() > 1 ? w[1] - 'A' + 1 : 0)];
}

// A file in the temporary folder, removed by the destructor.
class TempFile {
 public:
  static Result<TempFile> create(const std::string& contents) {
    const char* dir = std::getenv("TMPDIR");
    std::string path = std::string(dir && *dir ? dir : "/tmp") + "/m4face-sphinx-XXXXXX";
    const int fd = mkstemp(path.data());
    if (fd < 0) return make_error(ErrorKind::kIo, path + ": cannot create a temporary file");
    const bool ok =
        write(fd, contents.data(), contents.size()) == static_cast<ssize_t>(contents.size());
    close(fd);
    TempFile t(path);
    if (!ok) return make_error(ErrorKind::kIo, path + ": cannot write a temporary file");
    return t;
  }
  TempFile(TempFile&& o) noexcept : path_(std::move(o.path_)) { o.path_.clear(); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  TempFile& operator=(TempFile&&) = delete;
  ~TempFile() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  const std::string& path() const { return path_; }

 private:
  explicit TempFile(std::string path) : path_(std::move(path)) {}
  std::string path_;
};

struct DecoderDeleter {
  void operator()(ps_decoder_t* ps) const { ps_free(ps); }
};
using Decoder = std::unique_ptr<ps_decoder_t, DecoderDeleter>;

Status check_model(const std::string& dir) {
  namespace fs = std::filesystem;
  for (const char* f : {"en-us/mdef", "en-us/means", "cmudict-en-us.dict", "en-us-phone.lm.bin"})
    if (!fs::exists(fs::path(dir) / f))
      return make_error(ErrorKind::kMissing,
                        dir + "/" + f +
                            ": PocketSphinx's en-us model is not installed (Debian: apt-get "
                            "install pocketsphinx-en-us, or set M4FACE_POCKETSPHINX_MODEL)");
  return {};
}

// args: name/value pairs. The decoder owns its configuration (cmd_ln is reference-counted).
Result<Decoder> make_decoder(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::vector<std::string> copy = args;
  for (std::string& a : copy) argv.push_back(a.data());
  cmd_ln_t* config =
      cmd_ln_parse_r(nullptr, ps_args(), static_cast<int32>(argv.size()), argv.data(), TRUE);
  if (!config) return make_error(ErrorKind::kInvalid, "PocketSphinx rejected its configuration");
  ps_decoder_t* ps = ps_init(config);
  cmd_ln_free_r(config);
  if (!ps) return make_error(ErrorKind::kInvalid, "PocketSphinx could not load its model");
  return Decoder(ps);
}

// Decodes the utterance: its first segment, nullptr when the search found no complete
// result. The caller runs the iterator to its end (segments; ps_seg_next frees it there).
// ps_seg_iter is called once per utterance: the allphone search builds a new segment list
// on each call and drops the previous one unfreed; the last one is released by
// release_allphone_segments.
ps_seg_t* decode(ps_decoder_t* ps, std::span<const int16_t> samples) {
  if (ps_start_utt(ps) < 0) return nullptr;
  ps_process_raw(ps, samples.data(), samples.size(), FALSE, TRUE);
  ps_end_utt(ps);
  int32 score = 0;
  if (ps_get_hyp(ps, &score) == nullptr) return nullptr;
  return ps_seg_iter(ps);
}

// PocketSphinx 5prealpha's allphone search keeps the segment list its ps_seg_iter built
// (a glist of phone segments, 720 bytes for a 2 s recording) after the iterator has run
// to its end, and ps_free does not free it (LeakSanitizer, in `m4face lipsync` and
// Recognizer.RecognitionWithoutTranscriptGivesPhonesAndSilences). An empty utterance,
// searched, makes the search drop it: called once the segments are read.
void release_allphone_segments(ps_decoder_t* ps) {
  if (ps_start_utt(ps) < 0) return;
  ps_end_utt(ps);
  ps_seg_t* none = ps_seg_iter(ps);
  if (none) ps_seg_free(none);
}

PhonemeTimeline segments(ps_seg_t* first, double duration_s) {
  PhonemeTimeline out;
  for (ps_seg_t* s = first; s; s = ps_seg_next(s)) {
    int sf = 0, ef = 0;
    ps_seg_frames(s, &sf, &ef);
    const char* w = ps_seg_word(s);
    std::string phone = w && is_phone(w) ? w : "SIL";
    PhonemeSegment seg;
    seg.start_s = std::min(sf * kFrameSeconds, duration_s);
    seg.end_s = std::min((ef + 1) * kFrameSeconds, duration_s);
    if (seg.end_s <= seg.start_s) continue;
    seg.visemes = arpabet_viseme(phone);
    seg.phoneme = std::move(phone);
    if (!out.empty() && seg.start_s < out.back().end_s) seg.start_s = out.back().end_s;
    if (seg.end_s > seg.start_s) out.push_back(std::move(seg));
  }
  return out;
}

// Silence keeps the mouth closed whatever the recogniser made of it (on digital silence
// or faint noise it may find phones): a segment whose RMS level is more than 40 dB below
// the loudest 10 ms of the recording, or below -60 dBFS, becomes SIL.
void gate_silence(std::span<const int16_t> samples, PhonemeTimeline& timeline) {
  const auto rms = [&](size_t a, size_t b) {
    b = std::min(b, samples.size());
    if (b <= a) return 0.0;
    double sum = 0;
    for (size_t i = a; i < b; ++i) sum += static_cast<double>(samples[i]) * samples[i];
    return std::sqrt(sum / static_cast<double>(b - a));
  };
  const size_t frame = kRecognizerRate / 100;
  double peak = 0;
  for (size_t i = 0; i < samples.size(); i += frame) peak = std::max(peak, rms(i, i + frame));
  const double threshold = std::max(32768 * 1e-3, peak * 1e-2);
  for (PhonemeSegment& p : timeline) {
    const auto a = static_cast<size_t>(p.start_s * kRecognizerRate);
    const auto b = static_cast<size_t>(p.end_s * kRecognizerRate);
    if (p.phoneme != "SIL" && rms(a, b) < threshold) {
      p.phoneme = "SIL";
      p.visemes = arpabet_viseme("SIL");
    }
  }
}

Status check_audio(std::span<const int16_t> samples) {
  if (samples.size() < kRecognizerRate / 10)
    return make_error(ErrorKind::kInvalid,
                      "the audio is shorter than 0.1 s: there is no speech to find");
  return {};
}

std::vector<std::string> split_words(std::string_view text) {
  std::vector<std::string> words;
  std::string w;
  for (char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '\'' || u >= 0x80) {
      w += static_cast<char>(std::tolower(u));
    } else if (!w.empty()) {
      words.push_back(std::move(w));
      w.clear();
    }
  }
  if (!w.empty()) words.push_back(std::move(w));
  // Apostrophes at the ends are quotes, not part of the word.
  for (std::string& x : words) {
    while (!x.empty() && x.front() == '\'') x.erase(x.begin());
    while (!x.empty() && x.back() == '\'') x.pop_back();
  }
  std::erase_if(words, [](const std::string& x) { return x.empty(); });
  return words;
}

// The pronunciations of the `wanted` words in a dictionary's text, each as its phones
// joined by single spaces (they become JSGF text, so nothing but the model's phones may
// pass). Every line is checked: blank lines are skipped; any other holds a word, then at
// least one phone, separated by blanks (spaces, tabs; a CR before the newline is allowed).
Status read_dictionary(std::string_view text, const std::string& path,
                       const std::set<std::string>& wanted,
                       std::map<std::string, std::vector<std::string>>& prons) {
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  int64_t line_no = 0;
  for (size_t at = 0; at < text.size();) {
    ++line_no;
    const size_t eol = std::min(text.find('\n', at), text.size());
    const std::string_view line = text.substr(at, eol - at);
    at = eol + 1;
    auto error_at = [&](size_t col, std::string what) {
      return make_error(ErrorKind::kSyntax, std::move(what),
                        Location{path, line_no, static_cast<int64_t>(col) + 1, -1, {}});
    };
    size_t k = 0;
    while (k < line.size() && blank(line[k])) ++k;
    if (k == line.size()) continue;
    const size_t word_start = k;
    while (k < line.size() && !blank(line[k])) ++k;
    const std::string_view token = line.substr(word_start, k - word_start);
    std::string word(token);
    if (const size_t paren = word.find('('); paren != std::string::npos) word.resize(paren);
    const bool keep = wanted.count(word) > 0;
    std::string pron;
    int phones = 0;
    for (;;) {
      while (k < line.size() && blank(line[k])) ++k;
      if (k == line.size()) break;
      const size_t start = k;
      while (k < line.size() && !blank(line[k])) ++k;
      const std::string_view phone = line.substr(start, k - start);
      if (!is_phone(phone))
        return error_at(start, "'" + std::string(phone.substr(0, 24)) +
                                   "' is not a phone of the model (expected an ARPAbet "
                                   "phone, AA to ZH, without a stress digit)");
      ++phones;
      if (keep) {
        if (!pron.empty()) pron += ' ';
        pron += phone;
      }
    }
    if (phones == 0)
      return error_at(word_start, "expected a word and its phones, found '" +
                                      std::string(token.substr(0, 24)) + "' alone");
    if (keep) prons[word].push_back(std::move(pron));
  }
  return {};
}

}  // namespace

std::string resolve_model_dir(const RecognizerSettings& settings) {
  if (!settings.model_dir.empty()) return settings.model_dir;
  const char* env = std::getenv("M4FACE_POCKETSPHINX_MODEL");
  if (env && *env) return env;
  return M4FACE_POCKETSPHINX_MODEL;
}

Result<PhonemeTimeline> recognize_phonemes(std::span<const int16_t> samples,
                                           const RecognizerSettings& settings) {
  if (Status st = check_audio(samples); !st.ok()) return st.error();
  const std::string dir = resolve_model_dir(settings);
  if (Status st = check_model(dir); !st.ok()) return st.error();
  // Context-independent phones and narrow beams: 10-30 times faster than triphones with
  // the default beams, for about the same phone accuracy (bench_speech measures it).
  auto ps =
      make_decoder({"-hmm",         dir + "/en-us", "-allphone",       dir + "/en-us-phone.lm.bin",
                    "-allphone_ci", "yes",          "-backtrace",      "yes",
                    "-beam",        "1e-20",        "-pbeam",          "1e-20",
                    "-lw",          "2.0",          "-remove_silence", "no",
                    "-dither",      "yes",          "-seed",           "1",
                    "-logfn",       "/dev/null"});
  if (!ps.ok()) return ps.error();
  const double duration = static_cast<double>(samples.size()) / kRecognizerRate;
  ps_seg_t* first = decode(ps->get(), samples);
  if (!first) {
    // Nothing recognised: the whole recording is silence as far as the model can tell.
    PhonemeSegment sil{"SIL", {0}, 0, duration};
    return PhonemeTimeline{sil};
  }
  PhonemeTimeline out = segments(first, duration);
  release_allphone_segments(ps->get());
  gate_silence(samples, out);
  return out;
}

Result<TranscriptGrammar> transcript_grammar(std::string_view transcript,
                                             const RecognizerSettings& settings) {
  const std::vector<std::string> words = split_words(transcript);
  if (words.empty()) return make_error(ErrorKind::kInvalid, "the transcript has no word to align");
  const std::string dict_path = resolve_model_dir(settings) + "/cmudict-en-us.dict";
  if (!std::filesystem::exists(dict_path))
    return make_error(ErrorKind::kMissing,
                      dict_path + ": cannot read the pronunciation dictionary");
  auto dict = read_whole_file(dict_path, settings.max_dictionary_bytes, "pronunciation dictionary");
  if (!dict.ok()) return dict.error();
  const std::set<std::string> wanted(words.begin(), words.end());
  std::map<std::string, std::vector<std::string>> prons;
  if (Status s = read_dictionary(*dict, dict_path, wanted, prons); !s.ok()) return s.error();
  std::string any = "(";
  for (const char* p : kPhones) any += std::string(any.size() > 1 ? " | " : " ") + p;
  any += " )+";
  TranscriptGrammar g;
  g.words = static_cast<int>(words.size());
  g.jsgf = "#JSGF V1.0;\ngrammar m4face_align;\npublic <utterance> =";
  for (const std::string& w : words) {
    auto it = prons.find(w);
    if (it == prons.end()) {
      if (std::find(g.unknown_words.begin(), g.unknown_words.end(), w) == g.unknown_words.end())
        g.unknown_words.push_back(w);
      g.jsgf += " " + any;
      continue;
    }
    g.jsgf += " (";
    for (size_t i = 0; i < it->second.size(); ++i) g.jsgf += (i ? " | " : " ") + it->second[i];
    g.jsgf += " )";
  }
  g.jsgf += ";\n";
  return g;
}

Result<PhonemeTimeline> align_transcript(std::span<const int16_t> samples,
                                         std::string_view transcript,
                                         const RecognizerSettings& settings) {
  if (Status st = check_audio(samples); !st.ok()) return st.error();
  const std::string dir = resolve_model_dir(settings);
  if (Status st = check_model(dir); !st.ok()) return st.error();
  auto grammar = transcript_grammar(transcript, settings);
  if (!grammar.ok()) return grammar.error();
  if (!grammar->unknown_words.empty() && settings.warn) {
    std::string list;
    for (const std::string& w : grammar->unknown_words) list += (list.empty() ? "" : ", ") + w;
    settings.warn("not in the pronunciation dictionary, aligned as free phone sequences: " + list);
  }
  std::string dict_text;
  for (const char* p : kPhones) dict_text += std::string(p) + " " + p + "\n";
  auto dict = TempFile::create(dict_text);
  if (!dict.ok()) return dict.error();
  auto jsgf = TempFile::create(grammar->jsgf);
  if (!jsgf.ok()) return jsgf.error();
  const double duration = static_cast<double>(samples.size()) / kRecognizerRate;
  // Wide beams: a forced alignment must not prune the one path the grammar allows. When
  // even these lose it, a wider one is tried before giving up.
  for (const char* beam : {"1e-80", "1e-150"}) {
    auto ps = make_decoder(
        {"-hmm",    dir + "/en-us", "-dict", dict->path(), "-jsgf",  jsgf->path(),      "-beam",
         beam,      "-pbeam",       beam,    "-wbeam",     beam,     "-remove_silence", "no",
         "-dither", "yes",          "-seed", "1",          "-logfn", "/dev/null"});
    if (!ps.ok()) return ps.error();
    if (ps_seg_t* first = decode(ps->get(), samples)) {
      PhonemeTimeline out = segments(first, duration);
      gate_silence(samples, out);
      return out;
    }
  }
  if (settings.warn)
    settings.warn(
        "the transcript could not be aligned to the audio (does it match the speech?); "
        "recognising phonemes without it");
  return recognize_phonemes(samples, settings);
}

}  // namespace m4face::speech
