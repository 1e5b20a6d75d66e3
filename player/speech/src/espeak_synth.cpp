// espeak-ng in synchronous mode: espeak_Synth() returns when the whole text is spoken,
// having called the synth callback with the audio and the events (phoneme events carry
// the phoneme's mnemonic and its sample position from the start of the text).
#include "m4face/speech/espeak_synth.h"

#include <espeak-ng/speak_lib.h>

#include <algorithm>
#include <cctype>
#include <mutex>

namespace m4face::speech {
namespace {

std::mutex& espeak_lock() {
  static std::mutex m;
  return m;
}

// espeak-ng's sample rate once initialised, or <= 0 when it cannot start (no data).
int espeak_rate_locked() {
  static const int rate =
      espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr,
                        espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_DONT_EXIT);
  return rate;
}

struct Capture {
  std::vector<int16_t> samples;
  struct Event {
    std::string phoneme;
    int64_t sample;
  };
  std::vector<Event> events;
  size_t max_samples = 0;
  bool too_long = false;
};

int synth_callback(short* wav, int count, espeak_EVENT* events) {
  auto* cap = static_cast<Capture*>(events ? events->user_data : nullptr);
  if (!cap) return 0;
  if (wav && count > 0) cap->samples.insert(cap->samples.end(), wav, wav + count);
  for (espeak_EVENT* e = events; e->type != espeakEVENT_LIST_TERMINATED; ++e) {
    if (e->type != espeakEVENT_PHONEME) continue;
    // id.string holds up to 8 bytes, zero-terminated unless all 8 are used.
    const char* s = e->id.string;
    std::string name(s, std::find(s, s + sizeof(e->id.string), '\0'));
    cap->events.push_back({std::move(name), e->sample});
  }
  if (cap->samples.size() > cap->max_samples) {
    cap->too_long = true;
    return 1;  // abort the synthesis
  }
  return 0;
}

std::string english_voices() {
  std::string names;
  for (const std::string& v : list_voices()) {
    if (v.rfind("en", 0) != 0 && v.find("English") == std::string::npos) continue;
    names += (names.empty() ? "" : ", ") + v;
  }
  return names;
}

}  // namespace

std::vector<std::string> list_voices() {
  std::lock_guard lock(espeak_lock());
  std::vector<std::string> out;
  if (espeak_rate_locked() <= 0) return out;
  const espeak_VOICE** voices = espeak_ListVoices(nullptr);
  for (int i = 0; voices && voices[i]; ++i) {
    // languages: a priority byte, then a zero-terminated language name, repeated.
    const char* lang = voices[i]->languages;
    if (lang && lang[0]) out.emplace_back(lang + 1);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::string espeak_data_path() {
  std::lock_guard lock(espeak_lock());
  if (espeak_rate_locked() <= 0) return "";
  const char* path = nullptr;
  espeak_Info(&path);
  return path ? path : "";
}

Result<Speech> synthesize(std::string_view text, const SynthSettings& settings,
                          double max_seconds) {
  if (std::all_of(text.begin(), text.end(),
                  [](char c) { return std::isspace(static_cast<unsigned char>(c)); }))
    return make_error(ErrorKind::kInvalid, "there is no text to say (it is empty or only blanks)");
  if (settings.rate_wpm < 80 || settings.rate_wpm > 450)
    return make_error(ErrorKind::kUsage, "the speech rate must be 80..450 words per minute, not " +
                                             std::to_string(settings.rate_wpm));
  if (!(settings.lead_s >= 0) || !(settings.tail_s >= 0))
    return make_error(ErrorKind::kUsage, "the lead and tail silences cannot be negative");
  const bool unknown_voice =
      settings.voice.empty() || settings.voice.find_first_of(" \t\n/") != std::string::npos;
  std::string voices_hint;
  {
    std::unique_lock lock(espeak_lock());
    const int rate = espeak_rate_locked();
    if (rate <= 0)
      return make_error(ErrorKind::kMissing,
                        "espeak-ng cannot start: its data (espeak-ng-data) is not installed");
    if (unknown_voice || espeak_SetVoiceByName(settings.voice.c_str()) != EE_OK) {
      lock.unlock();
      return make_error(ErrorKind::kInvalid, "unknown espeak-ng voice \"" + settings.voice +
                                                 "\" (English voices: " + english_voices() +
                                                 "; others by language code: de, fr, es, ...)");
    }
    espeak_SetParameter(espeakRATE, settings.rate_wpm, 0);
    espeak_SetSynthCallback(synth_callback);

    Capture cap;
    cap.max_samples = static_cast<size_t>(std::max(0.0, max_seconds) * rate);
    const std::string copy(text);  // espeak_Synth wants a zero-terminated string
    const espeak_ERROR err = espeak_Synth(copy.c_str(), copy.size() + 1, 0, POS_CHARACTER, 0,
                                          espeakCHARS_UTF8, nullptr, &cap);
    espeak_Synchronize();
    espeak_SetSynthCallback(nullptr);
    if (cap.too_long)
      return make_error(ErrorKind::kLimitExceeded,
                        "the speech is longer than " + std::to_string(max_seconds) + " s");
    if (err != EE_OK)
      return make_error(ErrorKind::kInvalid, "espeak-ng could not speak the text (error " +
                                                 std::to_string(static_cast<int>(err)) + ")");

    Speech speech;
    speech.sample_rate = rate;
    const auto lead = static_cast<size_t>(settings.lead_s * rate + 0.5);
    const auto tail = static_cast<size_t>(settings.tail_s * rate + 0.5);
    speech.samples.assign(lead, 0);
    speech.samples.insert(speech.samples.end(), cap.samples.begin(), cap.samples.end());
    speech.samples.insert(speech.samples.end(), tail, 0);
    const auto spoken = static_cast<int64_t>(cap.samples.size());
    bool any_sound = false;
    for (size_t i = 0; i < cap.events.size(); ++i) {
      const int64_t start = std::clamp<int64_t>(cap.events[i].sample, 0, spoken);
      const int64_t end = i + 1 < cap.events.size()
                              ? std::clamp<int64_t>(cap.events[i + 1].sample, 0, spoken)
                              : spoken;
      if (end <= start) continue;  // espeak-ng marks some phonemes at the same sample
      PhonemeSegment seg;
      seg.phoneme = cap.events[i].phoneme;
      seg.visemes = espeak_viseme(seg.phoneme);
      seg.start_s = static_cast<double>(start) / rate + static_cast<double>(lead) / rate;
      seg.end_s = static_cast<double>(end) / rate + static_cast<double>(lead) / rate;
      any_sound = any_sound || seg.visemes.first > 0;
      speech.phonemes.push_back(std::move(seg));
    }
    if (!any_sound)
      return make_error(ErrorKind::kInvalid,
                        "there is nothing to say in the text (espeak-ng spoke no phoneme)");
    return speech;
  }
}

}  // namespace m4face::speech
