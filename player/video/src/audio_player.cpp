#include "m4face/video/audio_player.h"

#include <SDL.h>
#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <utility>
#include <vector>

#include "file_location.h"
#include "m4face/video/audio_reader.h"

namespace m4face::video {

using detail::file_location;

namespace {

// SDL2 is opened when a player is, not linked: only `m4face play --audio` plays sound, and
// linked, libSDL2 and the ~23 libraries it needs (PulseAudio, ALSA, Wayland, X11 input,
// libsndfile, ...) were loaded with the video module by every command that writes video
// (about 5 ms of the one-frame render's start-up). SDL.h still gives the types and
// constants; the handle is never closed (SDL's threads may outlive a player).
constexpr const char* kSdlLibrary = "libSDL2-2.0.so.0";

struct Sdl {
  decltype(&SDL_InitSubSystem) init_subsystem = nullptr;
  decltype(&SDL_QuitSubSystem) quit_subsystem = nullptr;
  decltype(&SDL_GetError) get_error = nullptr;
  decltype(&SDL_OpenAudioDevice) open_audio_device = nullptr;
  decltype(&SDL_CloseAudioDevice) close_audio_device = nullptr;
  decltype(&SDL_PauseAudioDevice) pause_audio_device = nullptr;
  decltype(&SDL_LockAudioDevice) lock_audio_device = nullptr;
  decltype(&SDL_UnlockAudioDevice) unlock_audio_device = nullptr;
  std::string error;  // why it could not be opened; empty when it was
};

template <typename Fn>
bool bind(void* handle, const char* name, Fn& fn, std::string& error) {
  fn = reinterpret_cast<Fn>(dlsym(handle, name));
  if (fn == nullptr && error.empty()) error = std::string(kSdlLibrary) + " has no " + name;
  return fn != nullptr;
}

const Sdl& sdl() {
  static std::once_flag once;
  static Sdl s;
  std::call_once(once, [] {
    void* h = dlopen(kSdlLibrary, RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) {
      const char* e = dlerror();
      s.error = e != nullptr ? e : std::string("cannot open ") + kSdlLibrary;
      return;
    }
    bool ok = bind(h, "SDL_InitSubSystem", s.init_subsystem, s.error);
    ok = bind(h, "SDL_QuitSubSystem", s.quit_subsystem, s.error) && ok;
    ok = bind(h, "SDL_GetError", s.get_error, s.error) && ok;
    ok = bind(h, "SDL_OpenAudioDevice", s.open_audio_device, s.error) && ok;
    ok = bind(h, "SDL_CloseAudioDevice", s.close_audio_device, s.error) && ok;
    ok = bind(h, "SDL_PauseAudioDevice", s.pause_audio_device, s.error) && ok;
    ok = bind(h, "SDL_LockAudioDevice", s.lock_audio_device, s.error) && ok;
    ok = bind(h, "SDL_UnlockAudioDevice", s.unlock_audio_device, s.error) && ok;
    if (!ok) s.init_subsystem = nullptr;  // marks it unusable; error says why
  });
  return s;
}

}  // namespace

struct AudioPlayer::Impl {
  SDL_AudioDeviceID device = 0;
  bool sdl_audio = false;
  int rate = 0;
  int channels = 0;
  int buffer_frames = 0;
  std::vector<float> samples;  // interleaved, frames * channels
  int64_t total_frames = 0;
  // Written by the audio callback, read by the player's thread.
  std::atomic<int64_t> position{0};      // frames handed to the device
  std::atomic<int64_t> callback_ns{0};   // steady-clock time of the last callback with samples
  std::atomic<double> floor_seconds{0};  // the clock never reads less (the last seek target)
  std::atomic<bool> playing{false};

  ~Impl() {
    if (device) sdl().close_audio_device(device);
    if (sdl_audio) sdl().quit_subsystem(SDL_INIT_AUDIO);
  }

  static int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

  static void callback(void* user, Uint8* stream, int len) {
    auto* self = static_cast<Impl*>(user);
    const int64_t frames =
        len / static_cast<int>(sizeof(float) * static_cast<size_t>(self->channels));
    const int64_t pos = self->position.load(std::memory_order_relaxed);
    const int64_t n = std::clamp<int64_t>(self->total_frames - pos, 0, frames);
    const size_t copy = static_cast<size_t>(n * self->channels) * sizeof(float);
    if (n > 0) std::memcpy(stream, self->samples.data() + pos * self->channels, copy);
    std::memset(stream + copy, 0, static_cast<size_t>(len) - copy);
    self->position.store(pos + n, std::memory_order_relaxed);
    // Past the end only silence goes out: keep the time of the last real samples so the
    // clock runs on to the end of the file.
    if (n > 0) self->callback_ns.store(now_ns(), std::memory_order_release);
  }
};

AudioPlayer::AudioPlayer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
AudioPlayer::~AudioPlayer() = default;

Result<std::unique_ptr<AudioPlayer>> AudioPlayer::open(const std::string& path,
                                                       const AudioPlayerSettings& settings) {
  if (settings.max_seconds <= 0 || settings.device_buffer < 64 || settings.device_buffer > 65536) {
    return make_error(ErrorKind::kUsage, "bad audio player settings", file_location(path));
  }
  Result<AudioInfo> info = probe_audio(path);
  if (!info) return info.error();
  if (info->duration > settings.max_seconds) {
    return make_error(ErrorKind::kLimitExceeded,
                      "the audio lasts " + std::to_string(info->duration) + " s, more than the " +
                          std::to_string(settings.max_seconds) + " s the player keeps in memory",
                      file_location(path));
  }
  const Sdl& api = sdl();
  if (api.init_subsystem == nullptr) {
    return make_error(ErrorKind::kIo,
                      "no audio device: cannot load SDL2 (" + api.error +
                          "); play without --audio, or install SDL2 (Debian: libsdl2-2.0-0)",
                      file_location(path));
  }
  auto impl = std::make_unique<Impl>();
  if (api.init_subsystem(SDL_INIT_AUDIO) != 0) {
    return make_error(ErrorKind::kIo,
                      std::string("no audio device: SDL cannot start audio (") + api.get_error() +
                          "); play without --audio, or set SDL_AUDIODRIVER=dummy to play silently",
                      file_location(path));
  }
  impl->sdl_audio = true;
  SDL_AudioSpec want = {};
  want.freq = info->sample_rate;
  want.format = AUDIO_F32SYS;
  want.channels = static_cast<Uint8>(std::min(info->channels, 8));
  want.samples = static_cast<Uint16>(std::min(settings.device_buffer, 65535));
  want.callback = &Impl::callback;
  want.userdata = impl.get();
  SDL_AudioSpec have = {};
  impl->device = api.open_audio_device(
      nullptr, 0, &want, &have, SDL_AUDIO_ALLOW_FREQUENCY_CHANGE | SDL_AUDIO_ALLOW_CHANNELS_CHANGE);
  if (impl->device == 0) {
    return make_error(ErrorKind::kIo,
                      std::string("no audio device: ") + api.get_error() +
                          "; play without --audio, or set SDL_AUDIODRIVER=dummy to play silently",
                      file_location(path));
  }
  impl->rate = have.freq;
  impl->channels = have.channels;
  impl->buffer_frames = have.samples;

  AudioReaderSettings rs;
  rs.sample_rate = have.freq;
  rs.channels = have.channels;
  rs.format = SampleFormat::kFloatInterleaved;
  Result<std::unique_ptr<AudioReader>> reader = AudioReader::open(path, rs);
  if (!reader) return reader.error();
  const auto limit = static_cast<int64_t>(settings.max_seconds * have.freq);
  constexpr int kChunk = 4096;
  for (;;) {
    const size_t at = impl->samples.size();
    impl->samples.resize(at + static_cast<size_t>(kChunk * have.channels));
    Result<int> got = (*reader)->read(impl->samples.data() + at, kChunk);
    if (!got) return got.error();
    impl->samples.resize(at + static_cast<size_t>(*got * have.channels));
    if (*got < kChunk) break;
    if (static_cast<int64_t>(impl->samples.size()) / have.channels > limit) {
      return make_error(ErrorKind::kLimitExceeded,
                        "the audio lasts more than the " + std::to_string(settings.max_seconds) +
                            " s the player keeps in memory",
                        file_location(path));
    }
  }
  impl->samples.shrink_to_fit();
  impl->total_frames = static_cast<int64_t>(impl->samples.size()) / have.channels;
  return std::unique_ptr<AudioPlayer>(new AudioPlayer(std::move(impl)));
}

void AudioPlayer::play() {
  impl_->callback_ns.store(Impl::now_ns());
  impl_->playing = true;
  sdl().pause_audio_device(impl_->device, 0);
}

void AudioPlayer::pause() {
  sdl().pause_audio_device(impl_->device, 1);
  impl_->playing = false;
}

bool AudioPlayer::playing() const {
  return impl_->playing;
}

void AudioPlayer::seek(double seconds) {
  const double t = std::clamp(seconds, 0.0, duration());
  // The callback holds the device lock; taking it makes the jump atomic for the callback.
  sdl().lock_audio_device(impl_->device);
  const auto frame =
      std::min(impl_->total_frames, static_cast<int64_t>(std::llround(t * impl_->rate)));
  impl_->position.store(frame);
  impl_->floor_seconds.store(static_cast<double>(frame) / impl_->rate);
  impl_->callback_ns.store(Impl::now_ns());
  sdl().unlock_audio_device(impl_->device);
}

double AudioPlayer::clock() const {
  const Impl& m = *impl_;
  const int64_t pos = m.position.load(std::memory_order_relaxed);
  const double handed = static_cast<double>(pos) / m.rate;
  double t = static_cast<double>(pos - m.buffer_frames) / m.rate;
  if (m.playing) {
    const int64_t since = Impl::now_ns() - m.callback_ns.load(std::memory_order_acquire);
    t += static_cast<double>(std::max<int64_t>(since, 0)) * 1e-9;
  }
  return std::clamp(t, m.floor_seconds.load(), std::min(handed, duration()));
}

double AudioPlayer::duration() const {
  return static_cast<double>(impl_->total_frames) / impl_->rate;
}

bool AudioPlayer::finished() const {
  return impl_->position.load() >= impl_->total_frames;
}

int AudioPlayer::sample_rate() const {
  return impl_->rate;
}
int AudioPlayer::channels() const {
  return impl_->channels;
}

}  // namespace m4face::video
