// player/speech without a face: the phoneme -> viseme tables against espeak-ng's own
// phoneme tables, synthesis, coarticulation, the animation's life signs, and PocketSphinx
// on speech whose phonemes are known (espeak-ng's).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "m4face/speech/animation.h"
#include "m4face/speech/audio_io.h"
#include "m4face/speech/coarticulation.h"
#include "m4face/speech/espeak_synth.h"
#include "m4face/speech/phoneme_visemes.h"
#include "m4face/speech/recognizer.h"
#include "phontab.h"

namespace m4face::speech {
namespace {

using speech_test::full_table;
using speech_test::read_phontab;
using speech_test::spoken_type;

constexpr int kPP = 1, kAA = 10;

std::vector<speech_test::PhonemeTable> phontab() {
  const std::string dir = espeak_data_path();
  EXPECT_FALSE(dir.empty()) << "espeak-ng does not start";
  return read_phontab(dir + "/phontab");
}

int table_index(const std::vector<speech_test::PhonemeTable>& t, const std::string& name) {
  for (size_t i = 0; i < t.size(); ++i)
    if (t[i].name == name) return static_cast<int>(i);
  return -1;
}

TEST(PhonemeVisemes, EnglishTableCoversEveryPhonemeOfEspeakNgsEnglishTables) {
  const auto tables = phontab();
  ASSERT_GT(tables.size(), 50u);
  size_t checked = 0;
  for (const char* name : {"en", "en-us"}) {
    const int index = table_index(tables, name);
    ASSERT_GE(index, 0) << name;
    for (const auto& [code, tv] : full_table(tables, index)) {
      const auto& [type, mnemonic] = tv;
      if (!spoken_type(type, mnemonic)) continue;
      ++checked;
      EXPECT_TRUE(find_espeak_english(mnemonic).has_value())
          << "espeak-ng's " << name << " phoneme \"" << mnemonic << "\" (type " << int(type)
          << ") is not in the English table";
    }
  }
  EXPECT_GT(checked, 200u);  // en and en-us with their base tables: about 130 each
}

TEST(PhonemeVisemes, EnglishTableAgreesWithEspeakNgsPhonemeTypes) {
  // Vowels map to vowel visemes (or r-coloured RR, syllabic consonants), pauses to sil,
  // nasals and stops never to a vowel.
  const auto tables = phontab();
  const auto en = full_table(tables, table_index(tables, "en-us"));
  for (const auto& [code, tv] : en) {
    const auto& [type, m] = tv;
    if (!spoken_type(type, m)) continue;
    const VisemePair v = *find_espeak_english(m);
    if (type == speech_test::kPause) {
      EXPECT_EQ(v.first, 0) << m;
    }
    if (type == speech_test::kStop || type == speech_test::kVStop || type == speech_test::kNasal) {
      EXPECT_LT(v.first, kAA) << m;
      EXPECT_NE(v.first, 0) << m;
    }
  }
  for (const char* m : {"p", "b", "m"}) EXPECT_EQ(find_espeak_english(m)->first, kPP) << m;
  EXPECT_EQ(find_espeak_english("A:")->first, kAA);
  EXPECT_EQ(find_espeak_english("aI")->second, 12);  // price: aa then ih
}

TEST(PhonemeVisemes, EveryPhonemeSpokenInEnglishTextIsInTheTable) {
  // What espeak-ng really emits for a text using every English sound, in both accents.
  const std::string text =
      "The quick brown fox jumps over the lazy dog. She sells sea shells by the sea shore; "
      "the thirty-three thieves thought that they thrilled the throne throughout Thursday. "
      "Hurry, the pure azure measure of the huge church judge was a beautiful vision. "
      "Our cowboy boiled hot oily cod near the square; father's bath, the poor tour, "
      "fire, hour, bird, butter, button, little, rhythm, bottle, sing, singer.";
  std::set<std::string> missing;
  for (const char* voice : {"en-us", "en", "en-gb-scotland", "en-029"}) {
    SynthSettings s;
    s.voice = voice;
    auto sp = synthesize(text, s);
    ASSERT_TRUE(sp.ok()) << voice << ": " << sp.error().to_string();
    EXPECT_GT(sp->phonemes.size(), 150u);
    for (const PhonemeSegment& p : sp->phonemes)
      if (!find_espeak_english(p.phoneme)) missing.insert(std::string(voice) + ":" + p.phoneme);
  }
  std::string list;
  for (const std::string& m : missing) list += m + " ";
  EXPECT_TRUE(missing.empty()) << list;
}

TEST(PhonemeVisemes, RuleGivesOtherLanguagesPhonemesAViseme) {
  // Every phoneme of every espeak-ng language: vowels get a vowel viseme, pauses sil,
  // and the consonants named like the English ones map like them.
  const auto tables = phontab();
  size_t vowels = 0, vowel_misses = 0;
  std::string misses;
  for (size_t i = 0; i < tables.size(); ++i) {
    if (tables[i].name == "base") continue;  // placeholders only (see full_table)
    for (const auto& [code, tv] : tables[i].phonemes) {
      const auto& [type, m] = tv;
      if (!spoken_type(type, m)) continue;
      const VisemePair v = rule_viseme(m);
      if (type == speech_test::kPause) {
        EXPECT_EQ(v.first, 0) << tables[i].name << " " << m;
      }
      if (type == speech_test::kVowel && m.find('-') == std::string::npos) {
        ++vowels;
        if (v.first < kAA) {
          ++vowel_misses;
          misses += tables[i].name + ":" + m + " ";
        }
      }
      if (m == "p" || m == "b" || m == "m") {
        EXPECT_EQ(v.first, kPP);
      }
    }
  }
  EXPECT_GT(vowels, 500u);
  EXPECT_LT(static_cast<double>(vowel_misses), 0.02 * static_cast<double>(vowels)) << misses;
  EXPECT_EQ(rule_viseme("tS").first, 6);
  EXPECT_EQ(rule_viseme("y").first, 14);
  EXPECT_EQ(rule_viseme("ai").second, 12);
  EXPECT_EQ(rule_viseme("h").first, kTransparent);
  EXPECT_EQ(rule_viseme("").first, kTransparent);
}

TEST(PhonemeVisemes, ArpabetCoversTheModelsPhones) {
  EXPECT_EQ(arpabet_table().size(), 40u);  // 39 phones and SIL
  EXPECT_EQ(arpabet_viseme("M").first, kPP);
  EXPECT_EQ(arpabet_viseme("ah0").first, 11);
  EXPECT_EQ(arpabet_viseme("AY1").second, 12);
  EXPECT_EQ(arpabet_viseme("HH").first, kTransparent);
  EXPECT_EQ(arpabet_viseme("+NSN+").first, 0);
  EXPECT_EQ(arpabet_viseme("<sil>").first, 0);
}

TEST(Synthesis, PhonemesAreTimedInsideTheAudio) {
  SynthSettings s;
  auto sp = synthesize("Hello, my name is Bob.", s);
  ASSERT_TRUE(sp.ok()) << sp.error().to_string();
  EXPECT_EQ(sp->sample_rate, 22050);
  ASSERT_FALSE(sp->phonemes.empty());
  EXPECT_GE(sp->phonemes.front().start_s, s.lead_s - 1e-9);
  double t = 0;
  for (const PhonemeSegment& p : sp->phonemes) {
    EXPECT_GE(p.start_s, t);
    EXPECT_GT(p.end_s, p.start_s);
    t = p.end_s;
  }
  EXPECT_LE(t, sp->duration_s() - s.tail_s + 1e-9);
  // The lead is silent.
  for (size_t i = 0; i < static_cast<size_t>(0.9 * s.lead_s * sp->sample_rate); ++i)
    ASSERT_EQ(sp->samples[i], 0);
  // Faster speech is shorter.
  s.rate_wpm = 300;
  auto fast = synthesize("Hello, my name is Bob.", s);
  ASSERT_TRUE(fast.ok());
  EXPECT_LT(fast->duration_s(), 0.8 * sp->duration_s());
}

TEST(Synthesis, BadInputFailsClearly) {
  auto e = synthesize("");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().kind, ErrorKind::kInvalid);
  EXPECT_NE(e.error().message.find("no text"), std::string::npos) << e.error().message;
  EXPECT_FALSE(synthesize(" \n\t ").ok());
  SynthSettings s;
  s.voice = "xx-nonexistent";
  auto v = synthesize("hello", s);
  ASSERT_FALSE(v.ok());
  EXPECT_EQ(v.error().kind, ErrorKind::kInvalid);
  EXPECT_NE(v.error().message.find("unknown espeak-ng voice \"xx-nonexistent\""), std::string::npos)
      << v.error().message;
  EXPECT_NE(v.error().message.find("en-us"), std::string::npos) << v.error().message;
  s.voice = "en";
  s.rate_wpm = 10;
  auto r = synthesize("hello", s);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::kUsage);
  // The voice is set again on every call: a failed call leaves no trace.
  EXPECT_TRUE(synthesize("hello").ok());
}

PhonemeTimeline timeline(std::initializer_list<std::tuple<int, double, double>> items) {
  PhonemeTimeline t;
  for (const auto& [v, a, b] : items) t.push_back({"x", {v}, a, b});
  return t;
}

TEST(Coarticulation, TargetsCoverTheTimeAndSplitDiphthongs) {
  PhonemeTimeline t = timeline({{kAA, 0.3, 0.4}, {kTransparent, 0.4, 0.45}, {kPP, 0.45, 0.5}});
  t.push_back({"aI", {kAA, 12}, 0.5, 0.7});
  const auto targets = viseme_targets(t, 1.0);
  ASSERT_EQ(targets.size(), 6u);
  EXPECT_EQ(targets.front().viseme, 0);
  EXPECT_DOUBLE_EQ(targets.front().start_s, 0);
  EXPECT_DOUBLE_EQ(targets.back().end_s, 1.0);
  EXPECT_EQ(targets.back().viseme, 0);
  for (size_t i = 1; i < targets.size(); ++i)
    EXPECT_DOUBLE_EQ(targets[i].start_s, targets[i - 1].end_s);
  // The transparent phoneme's time went half to each neighbour.
  EXPECT_NEAR(targets[1].end_s, 0.425, 1e-12);
  EXPECT_EQ(targets[3].viseme, kAA);
  EXPECT_EQ(targets[4].viseme, 12);
  EXPECT_NEAR(targets[4].start_s, 0.62, 1e-12);
}

TEST(Coarticulation, BilabialClosesBetweenOpenVowelsAndMotionIsSmooth) {
  const auto& table = drive::HighLevelTable::standard();
  const Coarticulation c(
      viseme_targets(timeline({{kAA, 0.3, 0.45}, {kPP, 0.45, 0.52}, {kAA, 0.52, 0.7}}), 1.0),
      table);
  drive::FapValues v;
  c.evaluate(0.485, v);
  const double jaw_aa = table.visemes[kAA].get(3);
  EXPECT_LT(v.get(3), 0.05 * jaw_aa);  // the jaw hardly opens at the closure
  EXPECT_NEAR(v.get(5), table.visemes[kPP].get(5), 0.1 * table.visemes[kPP].get(5) + 5);
  EXPECT_GT(c.closure(0.485), 0.9);
  c.evaluate(0.37, v);
  EXPECT_GT(v.get(3), 0.8 * jaw_aa);  // the vowel opens the jaw
  // Exactly at rest far from speech, and no jumps: per 1 ms the jaw moves < 2% of its
  // range.
  c.evaluate(0.0, v);
  for (int f = 3; f <= 68; ++f) EXPECT_EQ(v.get(f), 0) << f;
  double prev = 0, max_step = 0;
  for (int k = 0; k <= 1000; ++k) {
    c.evaluate(k / 1000.0, v);
    if (k > 0) max_step = std::max(max_step, std::abs(v.get(3) - prev));
    prev = v.get(3);
  }
  EXPECT_LT(max_step, 0.02 * jaw_aa);
}

TEST(Animation, FirstAndLastFramesAreNeutralAndTheFaceBlinks) {
  // A minute of speech-like timeline.
  PhonemeTimeline t;
  for (double s = 0.5; s < 59.5; s += 0.3) {
    t.push_back({"a", {kAA}, s, s + 0.15});
    t.push_back({"m", {kPP}, s + 0.15, s + 0.22});
  }
  AnimationSettings a;
  auto frames = animate(t, 60.0, a);
  ASSERT_TRUE(frames.ok()) << frames.error().to_string();
  ASSERT_EQ(frames->size(), 1500u);
  for (const codec::FapFrame* f : {&frames->front(), &frames->back()})
    for (int fap = 3; fap <= 68; ++fap) EXPECT_EQ(f->get(fap), 0) << fap;
  // Blinks: eyelid closure rising above half, counted once each.
  std::vector<double> blinks;
  bool closed = false;
  for (const codec::FapFrame& f : *frames) {
    const bool c = f.get(19) > 512;
    if (c && !closed) blinks.push_back(f.time_s);
    closed = c;
  }
  EXPECT_GE(blinks.size(), 13u);
  EXPECT_LE(blinks.size(), 22u);
  double mean = 0, var = 0;
  for (size_t i = 1; i < blinks.size(); ++i) mean += blinks[i] - blinks[i - 1];
  mean /= static_cast<double>(blinks.size() - 1);
  for (size_t i = 1; i < blinks.size(); ++i) var += std::pow(blinks[i] - blinks[i - 1] - mean, 2);
  EXPECT_GT(std::sqrt(var / static_cast<double>(blinks.size() - 2)), 0.5);  // irregular
  // Head and eyes move, a little.
  int head_max = 0, eye_max = 0;
  for (const codec::FapFrame& f : *frames) {
    head_max = std::max({head_max, std::abs(f.get(48)), std::abs(f.get(49)), std::abs(f.get(50))});
    eye_max = std::max(eye_max, std::abs(f.get(23)));
  }
  EXPECT_GT(head_max, 1000);  // > 0.6 degree
  EXPECT_LT(head_max, 5300);  // < 3 degrees
  EXPECT_GT(eye_max, 2000);
  // --still: none of it.
  a.alive = false;
  auto still = animate(t, 60.0, a);
  ASSERT_TRUE(still.ok());
  for (const codec::FapFrame& f : *still)
    for (int fap : {19, 20, 23, 25, 48, 49, 50}) ASSERT_FALSE(f.has(fap) && f.get(fap) != 0) << fap;
}

TEST(Animation, ExpressionIsHeldUnderTheSpeechAndYieldsToClosures) {
  PhonemeTimeline t = timeline({{kAA, 0.5, 0.7}, {kPP, 0.7, 0.78}, {kAA, 0.78, 1.0}});
  AnimationSettings a;
  a.alive = false;
  auto joy = parse_expression("joy:0.6");
  ASSERT_TRUE(joy.ok());
  a.expression = joy->expression;
  a.expression_weight = joy->weight;
  auto frames = animate(t, 2.0, a);
  ASSERT_TRUE(frames.ok());
  const double stretch = drive::HighLevelTable::standard().expressions[1].get(6);
  const codec::FapFrame& mid = (*frames)[static_cast<size_t>(1.6 * 25)];  // after the speech
  EXPECT_NEAR(mid.get(6), 0.6 * stretch, 2);
  const codec::FapFrame& closure = (*frames)[static_cast<size_t>(0.74 * 25)];
  EXPECT_LT(closure.get(3), 30);  // joy's jaw opening yields to the m
  for (int fap = 3; fap <= 68; ++fap) EXPECT_EQ(frames->front().get(fap), 0);
}

TEST(Animation, ParseExpression) {
  auto a = parse_expression("joy:0.6");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->expression, 1);
  EXPECT_DOUBLE_EQ(a->weight, 0.6);
  auto b = parse_expression("surprise");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->expression, 6);
  EXPECT_DOUBLE_EQ(b->weight, 1);
  EXPECT_EQ(parse_expression("3:0.5")->expression, 3);
  for (const char* bad : {"happy", "joy:2", "joy:", "joy:x", ""}) {
    auto e = parse_expression(bad);
    ASSERT_FALSE(e.ok()) << bad;
    EXPECT_EQ(e.error().kind, ErrorKind::kUsage);
  }
}

TEST(Animation, BadSettingsFail) {
  AnimationSettings a;
  EXPECT_FALSE(animate({}, 0, a).ok());
  a.fps = 0;
  EXPECT_FALSE(animate({}, 1, a).ok());
  a.fps = 25;
  a.expression = 9;
  EXPECT_FALSE(animate({}, 1, a).ok());
}

// Speech at 16 kHz through a WAV file and FFmpeg's resampler, as lipsync reads it.
struct Spoken16k {
  Speech speech;
  std::vector<int16_t> samples;
};
Spoken16k speak_16k(const std::string& text) {
  auto sp = synthesize(text);
  EXPECT_TRUE(sp.ok());
  const auto dir = std::filesystem::path(M4FACE_BINARY_DIR) / "tests_tmp";
  std::filesystem::create_directories(dir);
  const std::string wav = (dir / ("speech_" + std::to_string(getpid()) + ".wav")).string();
  EXPECT_TRUE(write_wav(wav, sp->samples, sp->sample_rate).ok());
  auto s16 = read_audio_mono(wav, kRecognizerRate);
  std::filesystem::remove(wav);
  EXPECT_TRUE(s16.ok());
  return {std::move(*sp), std::move(*s16)};
}

std::vector<double> bilabial_centres(const PhonemeTimeline& t) {
  std::vector<double> c;
  for (const PhonemeSegment& p : t)
    if (p.visemes.first == kPP) c.push_back(0.5 * (p.start_s + p.end_s));
  return c;
}

TEST(Recognizer, AlignmentFindsTheBilabialsWhereEspeakNgSpokeThem) {
  const std::string text = "Peter bought a big bag of apples, and my mother made a warm pie.";
  const Spoken16k s = speak_16k(text);
  EXPECT_NEAR(static_cast<double>(s.samples.size()) / kRecognizerRate, s.speech.duration_s(), 0.01);
  auto aligned = align_transcript(s.samples, text);
  ASSERT_TRUE(aligned.ok()) << aligned.error().to_string();
  const auto truth = bilabial_centres(s.speech.phonemes), found = bilabial_centres(*aligned);
  ASSERT_EQ(truth.size(), 10u);
  ASSERT_EQ(found.size(), truth.size());
  int close = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    close += std::abs(truth[i] - found[i]) < 0.06;
    std::printf("bilabial %zu: espeak-ng %.3f s, aligned %.3f s\n", i, truth[i], found[i]);
  }
  EXPECT_GE(close, 8);
  // The lead silence is silence.
  EXPECT_EQ(aligned->front().visemes.first, 0);
}

TEST(Recognizer, LongSpeechWithDigitalSilenceAlignsWithoutFallingBack) {
  // Five sentences with pauses of exact zeros: without dither this alignment fails.
  const std::string text =
      "The birch canoe slid on the smooth planks. Glue the sheet to the dark blue background. "
      "It's easy to tell the depth of a well. These days a chicken leg is a rare dish. "
      "Rice is often served in round bowls.";
  const Spoken16k s = speak_16k(text);
  RecognizerSettings rs;
  std::string warnings;
  rs.warn = [&](const std::string& w) { warnings += w + "\n"; };
  auto aligned = align_transcript(s.samples, text, rs);
  ASSERT_TRUE(aligned.ok()) << aligned.error().to_string();
  EXPECT_EQ(warnings, "");
  const auto truth = bilabial_centres(s.speech.phonemes), found = bilabial_centres(*aligned);
  ASSERT_EQ(found.size(), truth.size());
  int close = 0;
  for (size_t i = 0; i < truth.size(); ++i) close += std::abs(truth[i] - found[i]) < 0.06;
  EXPECT_GE(close, static_cast<int>(truth.size()) - 1);
}

TEST(Recognizer, RecognitionWithoutTranscriptGivesPhonesAndSilences) {
  const Spoken16k s = speak_16k("My mother made a warm apple pie.");
  auto found = recognize_phonemes(s.samples);
  ASSERT_TRUE(found.ok()) << found.error().to_string();
  ASSERT_GT(found->size(), 8u);
  EXPECT_EQ(found->front().phoneme, "SIL");
  EXPECT_EQ(found->back().phoneme, "SIL");
  // Silence only: no phones at all, or only silence.
  std::vector<int16_t> quiet(kRecognizerRate, 0);
  auto none = recognize_phonemes(quiet);
  ASSERT_TRUE(none.ok());
  for (const PhonemeSegment& p : *none) EXPECT_LE(p.visemes.first, 0) << p.phoneme;
  EXPECT_FALSE(recognize_phonemes(std::vector<int16_t>(100)).ok());
}

TEST(Recognizer, TranscriptGrammar) {
  auto g = transcript_grammar("Hello, \"world\" -- zqxjv's!");
  ASSERT_TRUE(g.ok()) << g.error().to_string();
  EXPECT_EQ(g->words, 3);
  EXPECT_NE(g->jsgf.find("( HH AH L OW | HH EH L OW )"), std::string::npos) << g->jsgf;
  EXPECT_NE(g->jsgf.find("W ER L D"), std::string::npos) << g->jsgf;
  ASSERT_EQ(g->unknown_words, std::vector<std::string>{"zqxjv's"});
  EXPECT_NE(g->jsgf.find(")+"), std::string::npos);
  EXPECT_FALSE(transcript_grammar(" ,,, ").ok());
}

// The dictionary is user input too (M4FACE_POCKETSPHINX_MODEL names its folder): read whole
// under a size limit checked first, so /dev/zero or a huge file is refused unread (it
// was read by getline without end), and a bad line is an error naming the file, line and
// column (it was skipped, or its text went into the grammar as it was).
TEST(Recognizer, DictionaryIsBoundedAndABadLineIsAnErrorWithItsLine) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::path(M4FACE_BINARY_DIR) / "tests_tmp" / ("speech_dict_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string dict = (dir / "cmudict-en-us.dict").string();
  RecognizerSettings rs;
  rs.model_dir = dir.string();
  auto with = [&](const std::string& text) {
    std::ofstream(dict, std::ios::binary | std::ios::trunc) << text;
    return transcript_grammar("hello world", rs);
  };
  auto good = with("hello HH AH L OW\r\n\nhello(2)\tHH  EH L OW\nworld W ER L D\n");
  ASSERT_TRUE(good.ok()) << good.error().to_string();
  EXPECT_NE(good->jsgf.find("( HH AH L OW | HH EH L OW )"), std::string::npos) << good->jsgf;
  EXPECT_TRUE(good->unknown_words.empty());

  auto alone = with("hello HH AH L OW\nworld\n");
  ASSERT_FALSE(alone.ok());
  EXPECT_EQ(alone.error().kind, ErrorKind::kSyntax);
  EXPECT_EQ(alone.error().to_string(),
            dict + ":2:1: expected a word and its phones, found 'world' alone");
  auto stress = with("world W ER L D\nhello HH AH0 L OW\n");
  ASSERT_FALSE(stress.ok());
  EXPECT_EQ(stress.error().to_string(),
            dict +
                ":2:10: 'AH0' is not a phone of the model (expected an ARPAbet phone, AA "
                "to ZH, without a stress digit)");
  // Grammar syntax in a pronunciation never reaches the grammar.
  auto inject = with("hello HH ) ; <x> = AH\n");
  ASSERT_FALSE(inject.ok());
  EXPECT_EQ(inject.error().where.line, 1);
  EXPECT_EQ(inject.error().where.column, 10);
  // A line of a word nobody asked for is checked too: the whole file is the input.
  EXPECT_FALSE(with("hello HH AH L OW\nzebra Z EE B R AH\n").ok());

  rs.max_dictionary_bytes = 16;
  auto big = with("hello HH AH L OW\n");
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_EQ(big.error().to_string(),
            dict + ": 17 bytes, more than the pronunciation dictionary limit of 16 bytes");
  rs.max_dictionary_bytes = RecognizerSettings{}.max_dictionary_bytes;
  fs::remove(dict);
  fs::create_symlink("/dev/zero", dict);
  auto zero = transcript_grammar("hello", rs);
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().to_string(), dict + ": not a regular file or a pipe");
  fs::remove_all(dir);
}

TEST(AudioIo, UnreadableAudioFailsWithTheFileName) {
  const auto dir = std::filesystem::path(M4FACE_BINARY_DIR) / "tests_tmp";
  std::filesystem::create_directories(dir);
  const std::string bad = (dir / ("not_audio_" + std::to_string(getpid()) + ".wav")).string();
  std::ofstream(bad) << "this is not audio at all\n";
  auto r = read_audio_mono(bad, kRecognizerRate);
  std::filesystem::remove(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().to_string().find(bad), std::string::npos) << r.error().to_string();
  EXPECT_FALSE(read_audio_mono(bad + ".missing", kRecognizerRate).ok());
}

}  // namespace
}  // namespace m4face::speech
