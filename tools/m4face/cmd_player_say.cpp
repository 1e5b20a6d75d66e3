// m4face say "TEXT" [-o out.mp4] [--voice NAME] [--rate WPM] [--text-file F] [--still]
//                   [--expression NAME:W] [--fap out.fap] [--wav out.wav] [render options]
// Speaks a text with espeak-ng and renders the talking head with the speech, exactly as
// `m4face render` renders a stream with --audio: the FAP stream and the WAV are made in a
// temporary folder and rendered from there. --fap and --wav keep them; they are written
// only once everything else has succeeded, so a failed run leaves no file.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <string>

#include "cmd_player_common.h"
#include "cmd_player_render.h"
#include "cmd_player_speech.h"
#include "command.h"
#include "m4face/speech/audio_io.h"

namespace m4face::cli {
namespace {

constexpr const char* kCmd = "say";
constexpr double kDefaultFps = 25;

struct Options {
  std::string text;
  bool text_given = false;  // an empty "" is given text (and an error), not a missing one
  std::string text_file;
  std::string fap;
  std::string wav;
  std::string phonemes;
  bool list_voices = false;
  VoiceOptions voice;
  AnimateOptions animate;
  RenderOptions render;
};

int usage(const std::string& message) {
  fail(kCmd, message);
  return kExitUsage;
}

int run(Options o) {
  if (o.list_voices) {
    for (const std::string& v : speech::list_voices()) std::printf("%s\n", v.c_str());
    return kExitOk;
  }
  if (o.text_given && !o.text_file.empty()) return usage("give the text or --text-file, not both");
  if (!o.text_given && o.text_file.empty()) return usage("give the text to say (or --text-file F)");
  if (o.render.out.empty() && o.render.png_dir.empty() && o.fap.empty() && o.wav.empty())
    return usage("give -o out.mp4, --png-dir DIR, --fap out.fap or --wav out.wav");
  if (!o.phonemes.empty() && o.render.out.empty() && o.render.png_dir.empty() && o.fap.empty() &&
      o.wav.empty())
    return usage("--phonemes goes with an output");
  if ((o.render.fps_given || o.render.fps != 0) &&
      !(o.render.fps > 0 && o.render.fps <= kMaxOutputFps))  // as render's
    return usage("--fps must be a frame rate above 0 and up to " +
                 std::to_string(int(kMaxOutputFps)));
  const double fps = o.render.fps > 0 ? o.render.fps : kDefaultFps;
  std::string text = o.text;
  if (!o.text_file.empty()) {
    auto t = read_text_file(o.text_file, "text file");
    if (!t.ok()) return fail_with(kCmd, t.error());
    text = std::move(*t);
  }
  auto settings = animation_settings(o.animate, fps);
  if (!settings.ok()) return fail_with(kCmd, settings.error());
  auto spoken = speak(text, o.voice, *settings);
  if (!spoken.ok()) return fail_with(kCmd, spoken.error());
  const speech::Speech& sp = spoken->speech;

  if (!o.render.out.empty() || !o.render.png_dir.empty()) {
    auto tmp = TempDir::create();
    if (!tmp.ok()) return fail_with(kCmd, tmp.error());
    RenderOptions r = o.render;
    r.stream = tmp->file("say.fap");
    r.fps = fps;
    if (Status st = speech::write_fap_file(r.stream, spoken->frames, fps, "m4face_say"); !st.ok())
      return fail_with(kCmd, st.error());
    if (!r.out.empty()) {
      r.audio = tmp->file("say.wav");
      if (Status st = speech::write_wav(r.audio, sp.samples, sp.sample_rate); !st.ok())
        return fail_with(kCmd, st.error());
    }
    if (const int code = run_render(r, kCmd); code != kExitOk) return code;
  }
  if (!o.fap.empty())
    if (Status st = speech::write_fap_file(o.fap, spoken->frames, fps, "m4face_say"); !st.ok())
      return fail_with(kCmd, st.error());
  if (!o.wav.empty())
    if (Status st = speech::write_wav(o.wav, sp.samples, sp.sample_rate); !st.ok())
      return fail_with(kCmd, st.error());
  if (!o.phonemes.empty())
    if (Status st = write_phonemes(o.phonemes, sp.phonemes); !st.ok())
      return fail_with(kCmd, st.error());
  if (!o.render.quiet)
    std::fprintf(stderr, "m4face say: %.2f s of speech, %zu phonemes, %zu frames at %g fps\n",
                 sp.duration_s(), sp.phonemes.size(), spoken->frames.size(), fps);
  return kExitOk;
}

RunFn add_say(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  CLI::Option* text = sub.add_option("text", o->text, "The text to say (UTF-8)");
  sub.add_option("--text-file", o->text_file, "Read the text from this file (- for stdin)");
  sub.add_option("-o,--output", o->render.out,
                 "Output MP4 file (H.264 + AAC), written via a temporary file");
  sub.add_option("--fap", o->fap, "Also (or only) write the FAP stream (.fap text; - for stdout)");
  sub.add_option("--wav", o->wav, "Also (or only) write the speech (16-bit PCM WAV)");
  sub.add_option(
      "--phonemes", o->phonemes,
      "Also write espeak-ng's phonemes, one \"START END PHONEME VISEME\" line each (seconds)");
  sub.add_flag("--list-voices", o->list_voices, "List espeak-ng's voices and exit");
  add_voice_options(sub, o->voice);
  add_animate_options(sub, o->animate);
  add_render_options(sub, o->render);
  return [o, text]() -> int {
    o->text_given = text->count() > 0;
    return run(*o);
  };
}

}  // namespace

M4FACE_COMMAND(say, 72, "Say a text (espeak-ng) with a talking head: MP4, FAP stream and WAV",
               add_say)

}  // namespace m4face::cli
