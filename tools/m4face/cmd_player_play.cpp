// m4face play STREAM [--face F] [--audio A] [--size WxH] [--loop]
// Shows a FAP stream on a face in a GLFW window, in real time: the animation time follows
// the wall clock, or with --audio the clock of the audio heard (SDL2). Keys: space pause,
// left/right seek 2 s (shift: 10 s), L loop on/off, R reset the camera, Q/Esc quit; left
// mouse drag orbits, the wheel zooms. The same Renderer as `m4face render` draws the
// frames. With no X display it fails and points at `m4face render`.
//
// With --say "TEXT" (and --voice, --rate, --still, --expression) the stream and its audio
// come from `m4face say`'s synthesis instead of a file.
// With --muscles ANIM and/or --expression NAME:W the muscle driver adds its motion to the
// stream's (or drives the face alone, for the animation's length or a still's 1 s).
//
// Hidden test options: --frames N quits after N frames; --screenshot out.png saves the
// last of them (read back before the swap).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cmd_player_camera_options.h"
#include "cmd_player_common.h"
#include "cmd_player_face_options.h"
#include "cmd_player_muscle_options.h"
#include "cmd_player_speech.h"
#include "command.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/muscles.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/interop/capture_stream.h"  // ARKit captures open as streams too
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"
#include "m4face/render/window.h"
#include "m4face/speech/audio_io.h"
#include "m4face/video/audio_player.h"
#include "m4face/video/frame_sink.h"

namespace m4face::cli {
namespace {

constexpr const char* kCmd = "play";
using Clock = std::chrono::steady_clock;

struct Options {
  std::string stream;
  std::string face;
  std::string audio;
  std::string size = "640x480";
  bool loop = false;
  bool quiet = false;
  bool no_fold_guard = false;
  bool no_complete = false;
  int64_t frames = 0;
  std::string screenshot;
  std::string say;
  bool say_given = false;  // --say "" is an (empty) text to say
  VoiceOptions voice;
  AnimateOptions animate;
  MuscleOptions muscles;
  CameraOptions camera;
};

int usage(const std::string& message) {
  fail(kCmd, message);
  return kExitUsage;
}

// The stream sampled at non-decreasing times; a time before the last one re-reads the
// stream from its start (seek back, loop).
class StreamCursor {
 public:
  StreamCursor(const StreamInput& input, const drive::SamplerSettings& settings)
      : input_(input), settings_(settings) {}

  Status sample(double t, drive::FapValues& out) {
    if (!sampler_ || t < last_) {
      auto s = interop::open_any_stream(input_.path());
      if (!s.ok()) return input_.rename(s.error());
      sampler_.reset();
      stream_ = std::move(*s);
      sampler_ = std::make_unique<drive::FapSampler>(*stream_, settings_);
    }
    last_ = t;
    auto more = sampler_->sample(t, out);
    if (!more.ok()) return input_.rename(more.error());
    return {};
  }

 private:
  const StreamInput& input_;
  drive::SamplerSettings settings_;
  std::unique_ptr<codec::FapStream> stream_;
  std::unique_ptr<drive::FapSampler> sampler_;
  double last_ = 0;
};

// Media time: the audio clock when there is audio, else the wall clock since the last
// play/seek.
class MediaClock {
 public:
  MediaClock(video::AudioPlayer* audio, double length) : audio_(audio), length_(length) {}
  double now() const {
    if (!playing_) return base_;
    double t = base_ + std::chrono::duration<double>(Clock::now() - wall_).count();
    if (audio_ && base_ < audio_->duration()) {
      // The audio clock while it runs; past the audio's end, the wall clock goes on.
      const double heard = audio_->clock();
      t = heard < audio_->duration() - 1e-3 ? heard : std::max(heard, t);
    }
    return std::min(t, length_);
  }
  bool playing() const { return playing_; }
  bool at_end() const { return now() >= length_; }
  void play() {
    wall_ = Clock::now();
    playing_ = true;
    if (audio_ && base_ < audio_->duration()) audio_->play();
  }
  void pause() {
    base_ = now();
    playing_ = false;
    if (audio_) audio_->pause();
  }
  void seek(double t) {
    const bool was = playing_;
    if (was) pause();
    base_ = std::clamp(t, 0.0, length_);
    if (audio_) audio_->seek(base_);
    if (was) play();
  }

 private:
  video::AudioPlayer* audio_;
  double length_;
  double base_ = 0;
  Clock::time_point wall_ = Clock::now();
  bool playing_ = false;
};

int run(Options o) {
  if (!o.stream.empty() && o.say_given) return usage("give a stream or --say \"TEXT\", not both");
  if (o.stream.empty() && !o.say_given && !o.muscles.active())
    return usage("give a FAP stream, --say \"TEXT\", or --muscles / --expression");
  std::optional<TempDir> said;
  if (o.say_given) {
    if (!o.audio.empty()) return usage("--say makes its own audio: no --audio with it");
    auto settings = animation_settings(o.animate, 25);
    if (!settings.ok()) return fail_with(kCmd, settings.error());
    auto spoken = speak(o.say, o.voice, *settings);
    if (!spoken.ok()) return fail_with(kCmd, spoken.error());
    auto tmp = TempDir::create();
    if (!tmp.ok()) return fail_with(kCmd, tmp.error());
    said.emplace(std::move(*tmp));
    o.stream = said->file("say.fap");
    o.audio = said->file("say.wav");
    if (Status st = speech::write_fap_file(o.stream, spoken->frames, 25, "m4face_say"); !st.ok())
      return fail_with(kCmd, st.error());
    if (Status st = speech::write_wav(o.audio, spoken->speech.samples, spoken->speech.sample_rate);
        !st.ok())
      return fail_with(kCmd, st.error());
  }
  auto size = video::parse_frame_size(o.size);
  if (!size.ok()) return usage("--size: " + size.error().to_string());
  if (o.frames < 0) return usage("--frames must be positive");
  if (!o.screenshot.empty() && o.frames == 0) return usage("--screenshot goes with --frames");
  render::DrawOptions draw;
  render::Image background;  // a --background picture, which `draw` points at
  if (Status st = apply_camera_options(o.camera, draw, background); !st.ok()) {
    if (st.error().kind == ErrorKind::kUsage) return usage(st.error().message);
    return fail(kCmd, st.error().to_string());
  }

  if (o.stream.empty() && !o.muscles.active())
    return usage("give a FAP stream, or --muscles / --expression");
  std::optional<StreamInput> input;
  StreamLength length_value;
  if (!o.stream.empty()) {
    auto in = StreamInput::open(o.stream);
    if (!in.ok()) return fail(kCmd, in.error().to_string());
    input.emplace(std::move(*in));
    auto l = measure_stream(input->path());
    if (!l.ok()) return fail(kCmd, input->rename(l.error()).to_string());
    length_value = *l;
  }
  StreamLength* length = &length_value;

  face::LoadOptions lo;
  lo.warn = [](const std::string& w) {
    std::fprintf(stderr, "m4face play: warning: %s\n", w.c_str());
  };
  auto face = load_command_face(o.face, lo, !o.no_complete);
  if (!face.ok()) return fail(kCmd, face.error().to_string());
  std::optional<MuscleInputs> muscles;
  if (o.muscles.active()) {
    auto m = load_muscle_inputs(o.muscles, *face, length->stream_fps);
    if (!m.ok() && m.error().kind == ErrorKind::kUsage) return usage(m.error().message);
    if (!m.ok()) return fail(kCmd, m.error().to_string());
    muscles.emplace(std::move(*m));
    length->duration_s = std::max(input ? length->duration_s : 0.0,
                                  muscles->duration(length->stream_fps, input ? 0.0 : 1.0));
  }

  std::unique_ptr<video::AudioPlayer> audio;
  if (!o.audio.empty()) {
    auto a = video::AudioPlayer::open(o.audio);
    if (!a.ok()) {
      if (a.error().kind != ErrorKind::kIo ||
          a.error().message.find("audio device") == std::string::npos)
        return fail(kCmd, a.error().to_string());
      std::fprintf(stderr, "m4face play: warning: %s; playing without sound on the wall clock\n",
                   a.error().to_string().c_str());
    } else {
      audio = std::move(*a);
    }
  }

  render::WindowOptions wo;
  wo.vsync = o.frames == 0;
  auto win = render::Window::create(
      size->width, size->height,
      "m4face play: " + (o.stream.empty() ? std::string("muscles") : o.stream), wo);
  if (!win.ok()) {
    return fail(kCmd, win.error().to_string() +
                          "\nm4face play needs a window on an X display; without one, render to a "
                          "file instead: m4face render " +
                          o.stream + " -o out.mp4");
  }
  auto renderer = render::Renderer::create(win->get_proc_address());
  if (!renderer.ok()) return fail(kCmd, renderer.error().to_string());
  if (Status st = renderer->set_face(*face); !st.ok()) return fail(kCmd, st.error().to_string());

  drive::DriverSettings settings;
  settings.deform.fold_guard = !o.no_fold_guard;
  settings.deform.cache_dir = coefficient_cache_dir("");  // the user's cache folder
  settings.warn = lo.warn;
  std::unique_ptr<drive::Driver> driver;
  std::unique_ptr<drive::MuscleDriver> muscle_driver;
  if (muscles) {
    auto d = drive::MuscleDriver::create(*face, muscles->set, settings, muscles->mode);
    if (!d.ok()) return fail(kCmd, d.error().to_string());
    muscle_driver = std::move(*d);
  } else {
    auto d = drive::Driver::create(*face, settings);
    if (!d.ok()) return fail(kCmd, d.error().to_string());
    driver = std::move(*d);
  }
  drive::SamplerSettings ss;
  ss.resolve = settings.resolve;
  std::optional<StreamCursor> cursor;
  if (input) cursor.emplace(*input, ss);
  std::vector<double> contractions(muscles ? muscles->set.size() : 0);

  const double media_length = std::max(length->duration_s, audio ? audio->duration() : 0.0);
  const double last_frame_t = std::max(0.0, length->duration_s - 0.5 / length->stream_fps);
  MediaClock clock(audio.get(), media_length);
  bool loop = o.loop;
  const render::Camera home = draw.camera;
  bool dragging = false;
  double drag_x = 0, drag_y = 0;

  if (!o.quiet && o.frames == 0) {
    std::fprintf(stderr,
                 "m4face play: %.2f s at %g fps. space pause, left/right seek, L loop, R reset "
                 "camera, Q/Esc quit; drag to orbit, wheel to zoom\n",
                 length->duration_s, length->stream_fps);
  }

  std::vector<float> positions(face->positions.size());
  drive::FapValues values;
  const auto period = std::chrono::duration<double>(1 / length->stream_fps);
  clock.play();
  for (int64_t frame = 0; !win->should_close(); ++frame) {
    const auto tick = Clock::now();
    win->poll_events();
    for (render::WindowEvent e; win->next_event(e);) {
      using T = render::WindowEvent::Type;
      if (e.type == T::kClose) win->request_close();
      if (e.type == T::kKey && e.action != 0) {
        const double step = (e.mods & 1) ? 10 : 2;
        if (e.key == 'Q' || e.key == render::kKeyEscape) win->request_close();
        if (e.key == render::kKeySpace && e.action == 1) {
          if (clock.playing()) {
            clock.pause();
          } else {
            if (clock.at_end()) clock.seek(0);
            clock.play();
          }
        }
        if (e.key == render::kKeyLeft) clock.seek(clock.now() - step);
        if (e.key == render::kKeyRight) clock.seek(clock.now() + step);
        if (e.key == 'L' && e.action == 1) loop = !loop;
        if (e.key == 'R' && e.action == 1) draw.camera = home;
      }
      if (e.type == T::kMouseButton && e.button == 0) {
        dragging = e.action == 1;
        drag_x = e.x;
        drag_y = e.y;
      }
      if (e.type == T::kCursor && dragging) {
        draw.camera.yaw_deg += static_cast<float>(e.x - drag_x) * 0.4f;
        draw.camera.pitch_deg = std::clamp(
            draw.camera.pitch_deg + static_cast<float>(e.y - drag_y) * 0.4f, -89.f, 89.f);
        drag_x = e.x;
        drag_y = e.y;
      }
      if (e.type == T::kScroll) {
        draw.camera.zoom =
            std::clamp(draw.camera.zoom * std::pow(1.1f, static_cast<float>(e.y)), 0.2f, 20.f);
      }
    }
    if (clock.playing() && clock.at_end()) {
      if (loop) {
        clock.seek(0);
      } else {
        clock.pause();
      }
    }
    const double t = std::min(clock.now(), last_frame_t);
    if (cursor) {
      if (Status st = cursor->sample(t, values); !st.ok())
        return fail(kCmd, st.error().to_string());
    }
    if (muscle_driver) {
      muscles->at(t, contractions);
      muscle_driver->apply(contractions, values, positions, {});
    } else {
      driver->apply(values, positions, {});
    }
    if (Status st = renderer->draw(positions, {}, draw, win->target()); !st.ok())
      return fail(kCmd, st.error().to_string());
    if (o.frames > 0 && frame + 1 >= o.frames) {
      if (!o.screenshot.empty()) {
        auto shot = win->read_pixels();
        if (!shot.ok()) return fail(kCmd, shot.error().to_string());
        if (Status st = render::write_png(o.screenshot, *shot); !st.ok())
          return fail(kCmd, st.error().to_string());
      }
      win->swap_buffers();
      break;
    }
    win->swap_buffers();
    std::this_thread::sleep_until(tick + std::chrono::duration_cast<Clock::duration>(period));
  }
  return kExitOk;
}

RunFn add_play(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("stream", o->stream,
                 "FAP stream (.fap or .fba, told apart by content; - for stdin); optional with "
                 "--say or muscles");
  add_muscle_options(sub, o->muscles);
  sub.add_option("--face", o->face, "Face description (.json) or mesh; default: the default head");
  sub.add_option("--audio", o->audio,
                 "Audio file played with the animation (SDL2); the animation follows its clock");
  CLI::Option* say = sub.add_option(
      "--say", o->say, "Say this text (espeak-ng, as `m4face say`) instead of a stream");
  add_voice_options(sub, o->voice);
  add_animate_options(sub, o->animate, /*expression=*/false);
  sub.add_option("--size", o->size, "Window size WxH")->capture_default_str();
  add_camera_options(sub, o->camera);
  sub.add_flag("--loop", o->loop, "Start with looping on (L toggles it)");
  sub.add_flag("-q,--quiet", o->quiet, "No key help line");
  sub.add_flag("--no-fold-guard", o->no_fold_guard,
               "Leave the skin as the DFFD alone deforms it: no fold guard (to compare, or for a "
               "face where it misbehaves)");
  add_complete_flag(sub, o->no_complete);
  sub.add_option("--frames", o->frames, "Quit after N frames (tests)")->group("");
  sub.add_option("--screenshot", o->screenshot, "With --frames: save the last frame as PNG")
      ->group("");
  return [o, say]() -> int {
    o->say_given = say->count() > 0;
    return run(*o);
  };
}

}  // namespace

M4FACE_COMMAND(play, 80, "Play a FAP stream on a face in a window, in real time (with audio)",
               add_play)

}  // namespace m4face::cli
