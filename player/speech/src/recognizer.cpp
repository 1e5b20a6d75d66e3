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
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>

namespace m4face::speech {
namespace {

constexpr double kFrameSeconds = 0.01;  // -frate 100

// The 39 ARPAbet phones of the en-us model.
constexpr const char* kPhones[] = {"AA", "AE", "AH", "AO", "AW", "AY", "B",  "CH", "D",  "DH",
                                   "EH", "ER", "EY", "F",  "G",  "HH", "IH", "IY", "JH", "K",
                                   "L",  "M",  "N",  "NG", "OW", "OY", "P",  "R",  "S",  "SH",
                                   "T",  "TH", "UH", "UW", "V",  "W",  "Y",  "Z",  "ZH"};

bool is_phone(std::string_view w) {
  return std::find(std::begin(kPhones), std::end(kPhones), w) != std::end(kPhones);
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
// on each call and drops the previous one unfreed (720 bytes per recording, seen by
// LeakSanitizer in `m4face lipsync`).
ps_seg_t* decode(ps_decoder_t* ps, std::span<const int16_t> samples) {
  if (ps_start_utt(ps) < 0) return nullptr;
  ps_process_raw(ps, samples.data(), samples.size(), FALSE, TRUE);
  ps_end_utt(ps);
  int32 score = 0;
  if (ps_get_hyp(ps, &score) == nullptr) return nullptr;
  return ps_seg_iter(ps);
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
  gate_silence(samples, out);
  return out;
}

Result<TranscriptGrammar> transcript_grammar(std::string_view transcript,
                                             const RecognizerSettings& settings) {
  const std::vector<std::string> words = split_words(transcript);
  if (words.empty()) return make_error(ErrorKind::kInvalid, "the transcript has no word to align");
  const std::string dict_path = resolve_model_dir(settings) + "/cmudict-en-us.dict";
  std::ifstream dict(dict_path);
  if (!dict)
    return make_error(ErrorKind::kMissing,
                      dict_path + ": cannot read the pronunciation dictionary");
  const std::set<std::string> wanted(words.begin(), words.end());
  std::map<std::string, std::vector<std::string>> prons;
  std::string line;
  while (std::getline(dict, line)) {
    const size_t sp = line.find(' ');
    if (sp == std::string::npos) continue;
    std::string word = line.substr(0, sp);
    if (const size_t paren = word.find('('); paren != std::string::npos) word.resize(paren);
    if (!wanted.count(word)) continue;
    std::string pron;
    for (char c : line.substr(sp + 1))  // keep phones and single spaces
      if (c != '\r' && c != '\t') pron += c;
    if (!pron.empty()) prons[word].push_back(pron);
  }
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
