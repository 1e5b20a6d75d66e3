// Audio input for `m4face render --audio` and `m4face play --audio`: anything the FFmpeg
// libraries decode (WAV, MP3, AAC/M4A, FLAC, Ogg Vorbis/Opus, ...), probed up front and
// then read as a stream of resampled PCM.
//
// Both entry points read untrusted files: they are safe on any input and report bad input
// as an Error naming the file (kIo: cannot open; kBadHeader: not a media file FFmpeg
// recognises; kMissing: no audio stream; kUnsupported: no decoder; kSyntax: the stream
// does not decode). Nothing here throws.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "m4face/fapu/result.h"

namespace m4face::video {

struct AudioInfo {
  std::string path;
  std::string container;  // FFmpeg demuxer name, e.g. "wav", "mp3", "flac"
  std::string codec;      // FFmpeg codec name, e.g. "pcm_s16le", "mp3float", "flac"
  int sample_rate = 0;    // Hz
  int channels = 0;
  // Seconds, from the container (exact for WAV/FLAC, an estimate for some MP3/ADTS
  // files); -1 when the container does not say.
  double duration = -1;
};

// Opens the file, finds its best audio stream, opens a decoder and decodes the first
// frame, so a file that passes will decode. Cost: one demuxer probe and one frame.
Result<AudioInfo> probe_audio(const std::string& path);

// PCM sample layouts the reader produces. Interleaved layouts use one buffer of
// frames * channels samples; planar uses one buffer per channel of frames samples.
enum class SampleFormat : uint8_t {
  kFloatInterleaved,  // float32 in [-1, 1], interleaved (SDL2, analysis)
  kFloatPlanar,       // float32 in [-1, 1], one plane per channel (FFmpeg's AAC encoder)
  kS16Interleaved,    // int16, interleaved
};

struct AudioReaderSettings {
  int sample_rate = 0;  // output rate in Hz; 0 keeps the file's rate
  int channels = 0;     // output channels (1..8); 0 keeps the file's (mixed per FFmpeg's rules)
  SampleFormat format = SampleFormat::kFloatInterleaved;
  // Packets the decoder rejects (a damaged MP3 frame, say) are skipped, as players do,
  // up to this many; one more is an Error. 0 makes the reader strict.
  int max_corrupt_packets = 100;
  // Optional: called once the file is probed, before the output is set up, to choose the
  // output (rate, channels, format) from the file's own parameters: one probe where
  // probe_audio followed by open would make two (each one a demuxer probe and a frame).
  std::function<void(const AudioInfo& file, AudioReaderSettings& output)> choose;
};

// Streams a file's first audio stream as PCM in the requested rate, channel count and
// layout (libswresample). Not thread-safe; one reader per thread.
// Its members are virtual so that a program that opens this module with dlopen (the m4face
// program: player/video/module/README.md) reaches them through the object alone.
class AudioReader {
 public:
  // Fails like probe_audio, or with kUsage for settings out of range.
  static Result<std::unique_ptr<AudioReader>> open(const std::string& path,
                                                   const AudioReaderSettings& settings = {});
  virtual ~AudioReader();
  AudioReader(const AudioReader&) = delete;
  AudioReader& operator=(const AudioReader&) = delete;

  virtual const AudioInfo& info() const;  // the file as probed
  virtual int sample_rate() const;        // output rate, Hz
  virtual int channels() const;           // output channels
  virtual SampleFormat format() const;

  // Reads up to max_frames sample frames (one sample per channel each). planes[0] is the
  // interleaved buffer (frames * channels samples), or planes[0..channels-1] the planar
  // ones (frames samples each); the caller owns them. Returns the frames written: fewer
  // than max_frames only at the end of the stream, then 0. Corrupt packets beyond
  // max_corrupt_packets are an Error (kSyntax) with the byte position of the last one.
  virtual Result<int> read(void* const* planes, int max_frames);

  // Convenience for interleaved formats: read(&out, max_frames).
  virtual Result<int> read(void* interleaved, int max_frames);

  // Corrupt packets skipped so far (see max_corrupt_packets), for a warning.
  virtual int corrupt_packets() const;

 private:
  struct Impl;
  friend Result<AudioInfo> probe_audio(const std::string& path);
  explicit AudioReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace m4face::video
