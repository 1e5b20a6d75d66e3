// `m4face play --audio`: plays an audio file through SDL2 and exposes the audio clock
// that drives the animation.
//
// The file is decoded in full at open (AudioReader, float, at the device's rate and
// channel count) and kept in memory, which makes seeking exact and the audio callback
// trivial: at most max_seconds of audio (stereo 48 kHz float: 23 MB per minute).
#pragma once

#include <memory>
#include <string>

#include "m4face/fapu/result.h"

namespace m4face::video {

struct AudioPlayerSettings {
  double max_seconds = 1800;  // longer files fail with kLimitExceeded
  int device_buffer = 1024;   // sample frames per SDL callback (latency: about 21 ms at 48 kHz)
};

// Its members are virtual so that a program that opens this module with dlopen (the m4face
// program: player/video/module/README.md) reaches them through the object alone.
class AudioPlayer {
 public:
  // Decodes the file and opens the default output device, paused at t = 0. Errors: the
  // AudioReader's for the file (safe on untrusted files); kIo "no audio device" when SDL
  // has no working audio driver or device (SDL's reason included). On machines without
  // sound hardware, SDL_AUDIODRIVER=dummy gives a device that consumes audio in real
  // time without playing it.
  static Result<std::unique_ptr<AudioPlayer>> open(const std::string& path,
                                                   const AudioPlayerSettings& settings = {});
  virtual ~AudioPlayer();  // stops playback and closes the device

  virtual void play();
  virtual void pause();
  virtual bool playing() const;
  // Moves the playback position to `seconds` (clamped to 0..duration()).
  virtual void seek(double seconds);
  // Seconds of the file heard so far: the position handed to the device minus the
  // device's buffer, smoothed with the wall clock between callbacks; never decreases
  // while playing, stops at duration().
  virtual double clock() const;
  virtual double duration() const;  // seconds
  virtual bool finished() const;    // the whole file has been handed to the device
  virtual int sample_rate() const;  // the device's, Hz
  virtual int channels() const;     // the device's

  AudioPlayer(const AudioPlayer&) = delete;
  AudioPlayer& operator=(const AudioPlayer&) = delete;

 private:
  struct Impl;
  explicit AudioPlayer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace m4face::video
