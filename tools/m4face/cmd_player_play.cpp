// m4face play STREAM [--face F] [--audio A] [--size WxH] [--loop]
// Shows a FAP stream on a face in a GLFW window, in real time: the animation time follows
// the wall clock, or with --audio the clock of the audio heard (SDL2). The keys are
// render::player_key_bindings() (space pause, left/right seek 2 s, shift 10 s, ',' '.' a
// frame, Home/End, L loop, R reset the camera, H the overlay, ? the key help, Q/Esc quit);
// left mouse drag orbits, the wheel zooms. An overlay (render/overlay.h, on unless
// --no-overlay; H toggles it) shows time, frame of total, fps, paused/looping and a scrub
// bar that seeks when clicked or dragged. The same Renderer as `m4face render` draws the
// face; the overlay is drawn over it in the window only. With no X display it fails and
// points at `m4face render`.
//
// With --say "TEXT" (and --voice, --rate, --still, --expression) the stream and its audio
// come from `m4face say`'s synthesis instead of a file.
// With --muscles ANIM and/or --expression NAME:W the muscle driver adds its motion to the
// stream's (or drives the face alone, for the animation's length or a still's 1 s).
//
// Hidden test options: --frames N quits after N frames and prints the status line of the
// last; --screenshot out.png saves that frame (read back before the swap, overlay
// included); --events "F:WHAT;..." queues input events before frame F is drawn (see
// parse_events).
#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
#include "m4face/render/overlay.h"
#include "m4face/render/renderer.h"
#include "m4face/render/window.h"
#include "m4face/speech/audio_io.h"
#include "m4face/video/audio_player.h"
#include "m4face/video/frame_sink.h"

namespace m4face::cli {
namespace {

constexpr const char* kCmd = "play";
using Clock = std::chrono::steady_clock;

// An input event queued before a given frame (--events).
struct ScriptedEvent {
  int64_t frame = 0;
  render::WindowEvent event;
};

// --events: items "F:key:NAME" (NAME a letter, digit, space, left, right, home, end, esc,
// comma, period, with an optional "shift+"), "F:char:C", "F:press:X,Y", "F:move:X,Y",
// "F:release:X,Y" (left button, window coordinates), separated by ';'.
Result<std::vector<ScriptedEvent>> parse_events(const std::string& spec) {
  std::vector<ScriptedEvent> out;
  size_t start = 0;
  while (start <= spec.size()) {
    size_t end = spec.find(';', start);
    if (end == std::string::npos) end = spec.size();
    const std::string item = spec.substr(start, end - start);
    start = end + 1;
    if (item.empty()) continue;
    const auto bad = [&](const std::string& why) {
      return make_error(ErrorKind::kUsage, "--events: \"" + item + "\": " + why);
    };
    const size_t c1 = item.find(':');
    const size_t c2 = c1 == std::string::npos ? c1 : item.find(':', c1 + 1);
    if (c2 == std::string::npos) return bad("expected FRAME:KIND:ARGS");
    ScriptedEvent se;
    char* stop = nullptr;
    se.frame = std::strtoll(item.c_str(), &stop, 10);
    if (stop != item.c_str() + c1 || se.frame < 0) return bad("the frame is not a number >= 0");
    const std::string kind = item.substr(c1 + 1, c2 - c1 - 1), arg = item.substr(c2 + 1);
    using T = render::WindowEvent::Type;
    if (kind == "key") {
      std::string name = arg;
      if (name.rfind("shift+", 0) == 0) {
        se.event.mods = 1;
        name = name.substr(6);
      }
      static const std::pair<const char*, int> kNames[] = {{"space", render::kKeySpace},
                                                           {"left", render::kKeyLeft},
                                                           {"right", render::kKeyRight},
                                                           {"home", render::kKeyHome},
                                                           {"end", render::kKeyEnd},
                                                           {"esc", render::kKeyEscape},
                                                           {"comma", 44},
                                                           {"period", 46}};
      int key = 0;
      for (const auto& [n, k] : kNames)
        if (name == n) key = k;
      if (key == 0 && name.size() == 1 && std::isalnum(static_cast<unsigned char>(name[0])))
        key = std::toupper(static_cast<unsigned char>(name[0]));
      if (key == 0) return bad("unknown key name");
      se.event.type = T::kKey;
      se.event.key = key;
      se.event.action = 1;
      out.push_back(se);
      se.event.action = 0;  // and its release
    } else if (kind == "char") {
      if (arg.size() != 1) return bad("expected one ASCII character");
      se.event.type = T::kChar;
      se.event.codepoint = static_cast<unsigned char>(arg[0]);
    } else if (kind == "press" || kind == "release" || kind == "move") {
      double x = 0, y = 0;
      int n = 0;
      if (std::sscanf(arg.c_str(), "%lf,%lf%n", &x, &y, &n) != 2 ||
          n != static_cast<int>(arg.size()))
        return bad("expected X,Y");
      se.event.type = kind == "move" ? T::kCursor : T::kMouseButton;
      se.event.action = kind == "press" ? 1 : 0;
      se.event.x = x;
      se.event.y = y;
    } else {
      return bad("KIND is key, char, press, move or release");
    }
    out.push_back(se);
  }
  return out;
}

struct Options {
  std::string stream;
  std::string face;
  std::string audio;
  std::string size = "640x480";
  bool loop = false;
  bool quiet = false;
  bool no_fold_guard = false;
  std::string cache_dir;  // --cache-dir DIR
  bool no_complete = false;
  int64_t frames = 0;
  std::string screenshot;
  std::string events_spec;
  std::vector<ScriptedEvent> events;
  bool no_overlay = false;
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
  if (const std::string u = o.muscles.unused(); !u.empty()) return usage(u);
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
  if (!o.events_spec.empty()) {
    auto ev = parse_events(o.events_spec);
    if (!ev.ok()) return usage(ev.error().message);
    o.events = std::move(*ev);
  }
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
  settings.deform.cache_dir = coefficient_cache_dir(o.cache_dir);  // --cache-dir, else the user's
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
  const double fps = length->stream_fps;
  const double last_frame_t = std::max(0.0, length->duration_s - 0.5 / fps);
  // Frames k = 0 .. total_frames - 1 at k / fps, as `m4face render` draws them.
  const int64_t total_frames =
      std::max<int64_t>(1, static_cast<int64_t>(std::ceil(length->duration_s * fps - 1e-6)));
  const auto frame_of = [&](double t) {
    return std::clamp<int64_t>(static_cast<int64_t>(std::floor(t * fps + 1e-6)), 0,
                               total_frames - 1);
  };
  MediaClock clock(audio.get(), media_length);
  bool loop = o.loop;
  const render::Camera home = draw.camera;
  bool dragging = false, scrubbing = false;
  double drag_x = 0, drag_y = 0;

  auto overlay = render::Overlay::create(win->get_proc_address());
  if (!overlay.ok()) return fail(kCmd, overlay.error().to_string());
  render::OverlayContent hud;
  hud.show_status = !o.no_overlay;

  if (!o.quiet && o.frames == 0) {
    std::fprintf(stderr,
                 "m4face play: %.2f s at %g fps. space pause, left/right seek, L loop, R reset "
                 "camera, H overlay, ? keys, Q/Esc quit; drag to orbit, wheel to zoom, click "
                 "the bar to seek\n",
                 length->duration_s, fps);
  }

  std::vector<float> positions(face->positions.size());
  drive::FapValues values;
  const auto period = std::chrono::duration<double>(1 / fps);
  auto last_tick = Clock::now();
  clock.play();
  const auto seek_frame = [&](int64_t k) {
    clock.seek(static_cast<double>(std::clamp<int64_t>(k, 0, total_frames - 1)) / fps);
  };
  for (int64_t frame = 0; !win->should_close(); ++frame) {
    const auto tick = Clock::now();
    if (frame > 0) {
      const double dt = std::chrono::duration<double>(tick - last_tick).count();
      if (dt > 0) {
        hud.status.draw_fps =
            hud.status.draw_fps > 0 ? 0.9 * hud.status.draw_fps + 0.1 / dt : 1 / dt;
      }
    }
    last_tick = tick;
    win->poll_events();
    for (const ScriptedEvent& s : o.events) {
      if (s.frame == frame) win->push_event(s.event);
    }
    const render::Target target = win->target();
    const render::OverlayLayout layout = render::overlay_layout(target.width, target.height);
    const std::array<double, 2> scale = win->pixels_per_coordinate();
    const int64_t shown = frame_of(std::min(clock.now(), last_frame_t));
    for (render::WindowEvent e; win->next_event(e);) {
      using T = render::WindowEvent::Type;
      using A = render::PlayerAction;
      if (e.type == T::kClose) win->request_close();
      std::optional<A> action;
      if (e.type == T::kKey && e.action != 0) {
        action = render::action_for_key(e.key, e.mods);
        // Toggles act on the press only, not on the key's repeats.
        if (action && e.action == 2 &&
            (*action == A::kPlayPause || *action == A::kToggleLoop || *action == A::kResetCamera ||
             *action == A::kToggleOverlay || *action == A::kQuit))
          action.reset();
      }
      if (e.type == T::kChar) action = render::action_for_char(e.codepoint);
      if (action) {
        switch (*action) {
          case A::kQuit:
            win->request_close();
            break;
          case A::kPlayPause:
            if (clock.playing()) {
              clock.pause();
            } else {
              if (clock.at_end()) clock.seek(0);
              clock.play();
            }
            break;
          case A::kSeekBack:
            clock.seek(clock.now() - 2);
            break;
          case A::kSeekForward:
            clock.seek(clock.now() + 2);
            break;
          case A::kSeekBackFar:
            clock.seek(clock.now() - 10);
            break;
          case A::kSeekForwardFar:
            clock.seek(clock.now() + 10);
            break;
          case A::kFrameBack:
          case A::kFrameForward:
            if (clock.playing()) clock.pause();
            seek_frame(shown + (*action == A::kFrameBack ? -1 : 1));
            break;
          case A::kToStart:
            clock.seek(0);
            break;
          case A::kToEnd:
            seek_frame(total_frames - 1);
            break;
          case A::kToggleLoop:
            loop = !loop;
            break;
          case A::kResetCamera:
            draw.camera = home;
            break;
          case A::kToggleOverlay:
            hud.show_status = !hud.show_status;
            break;
          case A::kToggleHelp:
            hud.show_help = !hud.show_help;
            break;
        }
      }
      if (e.type == T::kMouseButton && e.button == 0) {
        const double px = e.x * scale[0], py = e.y * scale[1];
        if (e.action == 1 && hud.show_status && layout.bar_hit.contains(px, py)) {
          scrubbing = true;
          seek_frame(render::frame_at_x(layout, px, total_frames));
        } else if (e.action == 1) {
          dragging = true;
        } else {
          dragging = scrubbing = false;
        }
        drag_x = e.x;
        drag_y = e.y;
      }
      if (e.type == T::kCursor && scrubbing) {
        seek_frame(render::frame_at_x(layout, e.x * scale[0], total_frames));
      } else if (e.type == T::kCursor && dragging) {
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
    if (Status st = renderer->draw(positions, {}, draw, target); !st.ok())
      return fail(kCmd, st.error().to_string());
    hud.status.time_s = t;
    hud.status.duration_s = length->duration_s;
    hud.status.frame = frame_of(t);
    hud.status.frames = total_frames;
    hud.status.paused = !clock.playing();
    hud.status.looping = loop;
    if (hud.show_status || hud.show_help) {
      if (Status st = overlay->draw(hud, target); !st.ok())
        return fail(kCmd, st.error().to_string());
    }
    if (o.frames > 0 && frame + 1 >= o.frames) {
      if (!o.screenshot.empty()) {
        auto shot = win->read_pixels();
        if (!shot.ok()) return fail(kCmd, shot.error().to_string());
        if (Status st = render::write_png(o.screenshot, *shot); !st.ok())
          return fail(kCmd, st.error().to_string());
      }
      // For tests: what the last frame showed.
      std::string line;
      render::format_status_line(hud.status, line);
      std::printf("%s\n", line.c_str());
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
  sub.add_option("--cache-dir", o->cache_dir, kCacheDirHelp)
      ->check(CLI::Validator([](std::string& v) { return cache_dir_problem(v); }, "FOLDER"));
  add_complete_flag(sub, o->no_complete);
  sub.add_option("--frames", o->frames, "Quit after N frames (tests)")->group("");
  sub.add_option("--screenshot", o->screenshot, "With --frames: save the last frame as PNG")
      ->group("");
  sub.add_option("--events", o->events_spec, "Queue input events: F:key:H;F:press:X,Y;... (tests)")
      ->group("");
  sub.add_flag("--no-overlay", o->no_overlay,
               "Start with the overlay (time, frame, fps, scrub bar) hidden; H shows it");
  return [o, say]() -> int {
    o->say_given = say->count() > 0;
    return run(*o);
  };
}

}  // namespace

M4FACE_COMMAND(play, 80, "Play a FAP stream on a face in a window, in real time (with audio)",
               add_play)

}  // namespace m4face::cli
