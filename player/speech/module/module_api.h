// The table of entry points that the speech module (libm4face_speech.so: espeak-ng and
// PocketSphinx, built from espeak_synth.cpp, recognizer.cpp and module_entry.cpp) hands to
// the m4face program, which opens it with dlopen the first time a command speaks or listens
// (module_shim.cpp). As for the video module (player/video/module/README.md), types cross
// the boundary as C++ types: module and program come from one build, which the ABI number,
// the project version and a layout check confirm.
#pragma once

#include <cstddef>
#include <cstdint>

#include "m4face/speech/espeak_synth.h"
#include "m4face/speech/recognizer.h"

namespace m4face::speech::module {

inline constexpr uint32_t kSpeechModuleAbi = 1;
inline constexpr size_t kSpeechModuleLayout = sizeof(SynthSettings) * 1000003 +
                                              sizeof(RecognizerSettings) * 10007 +
                                              sizeof(Speech) * 101 + sizeof(PhonemeSegment);

struct SpeechModuleApi {
  uint32_t abi;
  size_t layout;
  const char* project_version;
  decltype(&synthesize) synthesize_text;
  decltype(&list_voices) voices;
  decltype(&espeak_data_path) data_path;
  decltype(&recognize_phonemes) recognize;
  decltype(&align_transcript) align;
  decltype(&transcript_grammar) grammar;
  decltype(&resolve_model_dir) model_dir;
};

inline constexpr const char* kSpeechModuleEntry = "m4face_speech_module_api";

}  // namespace m4face::speech::module

extern "C" {
using M4faceSpeechModuleEntry = const m4face::speech::module::SpeechModuleApi* (*)();
}
