// The speech module's entry point (see module_api.h), the one symbol libm4face_speech.so
// exports (module.map).
#include "module_api.h"

extern "C" __attribute__((visibility("default"))) const m4face::speech::module::SpeechModuleApi*
m4face_speech_module_api() {
  using namespace m4face::speech;
  static const module::SpeechModuleApi api{
      module::kSpeechModuleAbi,
      module::kSpeechModuleLayout,
      M4FACE_VERSION,
      &synthesize,
      &list_voices,
      &espeak_data_path,
      &recognize_phonemes,
      &align_transcript,
      &transcript_grammar,
      &resolve_model_dir,
  };
  return &api;
}
