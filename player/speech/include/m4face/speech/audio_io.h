// Audio in and out for the speech commands: recordings of any format FFmpeg decodes, read
// as the recogniser's 16 kHz mono, and 16-bit PCM WAV files written safely.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "m4face/fapu/result.h"

namespace m4face::speech {

// Reads the first audio stream of `path` (untrusted) resampled to `rate` Hz mono.
// `progress` (may be empty) receives the seconds read so far. Errors: those of
// video::AudioReader (kIo, kBadHeader, kMissing, kUnsupported, kSyntax) naming the file,
// kLimitExceeded beyond `max_seconds`.
Result<std::vector<int16_t>> read_audio_mono(const std::string& path, int rate,
                                             const std::function<void(double)>& progress = {},
                                             double max_seconds = 4 * 3600);

// Writes mono 16-bit PCM as a RIFF/WAVE file through a temporary file beside `path` that
// is renamed over it, so a failure leaves nothing. Errors: kIo.
Status write_wav(const std::string& path, std::span<const int16_t> samples, int rate);

}  // namespace m4face::speech
