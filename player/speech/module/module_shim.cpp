// The m4face program's stand-ins for the speech module's functions (module_api.h): each
// opens libm4face_speech.so once (player/video/module's loader, m4face/video/module.h) and
// calls the module's own. A module that cannot be loaded is the stand-in's Error naming
// the file; the three that return no Result throw it (the command reports it).
#include <dlfcn.h>

#include <mutex>
#include <stdexcept>
#include <string>

#include "m4face/video/module.h"
#include "module_api.h"

namespace m4face::speech {
namespace {

struct Loaded {
  const module::SpeechModuleApi* api = nullptr;
  Status status;
};

Loaded open_module() {
  Loaded r;
  auto opened = video::open_program_module(M4FACE_SPEECH_MODULE_FILE,
                                           "speech module (espeak-ng, PocketSphinx)");
  if (!opened.ok()) {
    r.status = opened.error();
    return r;
  }
  Location where;
  where.file = video::program_module_path(M4FACE_SPEECH_MODULE_FILE);
  auto entry =
      reinterpret_cast<M4faceSpeechModuleEntry>(dlsym(*opened, module::kSpeechModuleEntry));
  const module::SpeechModuleApi* api = entry ? entry() : nullptr;
  if (api == nullptr || api->abi != module::kSpeechModuleAbi ||
      api->layout != module::kSpeechModuleLayout ||
      std::string(api->project_version) != M4FACE_VERSION) {
    r.status = make_error(ErrorKind::kIo,
                          "cannot load the speech module: it comes from another build of m4face "
                          "(this program is " M4FACE_VERSION "); reinstall both together",
                          std::move(where));
    return r;
  }
  r.api = api;
  return r;
}

const module::SpeechModuleApi& api_or_throw() {
  static std::once_flag once;
  static Loaded l;
  std::call_once(once, [] { l = open_module(); });
  if (!l.api) throw std::runtime_error(l.status.error().to_string());
  return *l.api;
}

// For the stand-ins that return a Result: the module's table, or its error.
Result<const module::SpeechModuleApi*> api() {
  try {
    return &api_or_throw();
  } catch (const std::runtime_error& e) {
    return make_error(ErrorKind::kIo, e.what());
  }
}

}  // namespace

Result<Speech> synthesize(std::string_view text, const SynthSettings& settings,
                          double max_seconds) {
  auto a = api();
  if (!a.ok()) return a.error();
  return (*a)->synthesize_text(text, settings, max_seconds);
}

std::vector<std::string> list_voices() {
  return api_or_throw().voices();
}

std::string espeak_data_path() {
  return api_or_throw().data_path();
}

Result<PhonemeTimeline> recognize_phonemes(std::span<const int16_t> samples_16k,
                                           const RecognizerSettings& settings) {
  auto a = api();
  if (!a.ok()) return a.error();
  return (*a)->recognize(samples_16k, settings);
}

Result<PhonemeTimeline> align_transcript(std::span<const int16_t> samples_16k,
                                         std::string_view transcript,
                                         const RecognizerSettings& settings) {
  auto a = api();
  if (!a.ok()) return a.error();
  return (*a)->align(samples_16k, transcript, settings);
}

Result<TranscriptGrammar> transcript_grammar(std::string_view transcript,
                                             const RecognizerSettings& settings) {
  auto a = api();
  if (!a.ok()) return a.error();
  return (*a)->grammar(transcript, settings);
}

std::string resolve_model_dir(const RecognizerSettings& settings) {
  return api_or_throw().model_dir(settings);
}

}  // namespace m4face::speech
