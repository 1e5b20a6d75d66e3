// m4face lipsync SPEECH [--text TRANSCRIPT | --text-file F] -o out.fap|out.mp4
//                       [--still] [--expression NAME:W] [render options]
// Finds the phonemes in a recording with PocketSphinx (aligned to the transcript when one
// is given, recognised otherwise), turns them into a FAP stream through the same viseme
// table and coarticulation as `m4face say`, and writes the stream (-o x.fap, or - for
// stdout) or renders it with the recording as `m4face render --audio` does (-o x.mp4).
// The recording may be anything FFmpeg decodes; it is resampled to 16 kHz mono for the
// recogniser. On a terminal, the steps report their progress on stderr.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include "cmd_player_common.h"
#include "cmd_player_render.h"
#include "cmd_player_speech.h"
#include "command.h"
#include "m4face/speech/audio_io.h"
#include "m4face/speech/recognizer.h"

namespace m4face::cli {
namespace {

constexpr const char* kCmd = "lipsync";
constexpr double kDefaultFps = 25;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string audio;
  std::string text;
  std::string text_file;
  std::string phonemes_out;
  AnimateOptions animate;
  RenderOptions render;
};

int usage(const std::string& message) {
  fail(kCmd, message);
  return kExitUsage;
}

bool ends_with_fap(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s == "-" || (s.size() > 4 && s.compare(s.size() - 4, 4, ".fap") == 0);
}

// One status line on a terminal, redrawn in place.
class StatusLine {
 public:
  explicit StatusLine(bool quiet) : on_(!quiet && isatty(fileno(stderr))) {}
  void show(const std::string& s) {
    if (!on_) return;
    std::fprintf(stderr, "\rm4face lipsync: %-60s", s.c_str());
    drawn_ = true;
  }
  // Ends the line if one is drawn (before a warning, and at the end).
  void done() {
    if (drawn_) std::fprintf(stderr, "\n");
    drawn_ = false;
  }

 private:
  bool on_;
  bool drawn_ = false;
};

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f s", s);
  return b;
}

int run(const Options& o) {
  if (o.render.out.empty()) return usage("give -o out.fap (the stream) or -o out.mp4 (the video)");
  if (!o.text.empty() && !o.text_file.empty()) return usage("give --text or --text-file, not both");
  if ((o.render.fps_given || o.render.fps != 0) &&
      !(o.render.fps > 0 && o.render.fps <= kMaxOutputFps))  // as render's
    return usage("--fps must be a frame rate above 0 and up to " +
                 std::to_string(int(kMaxOutputFps)));
  const bool fap_out = ends_with_fap(o.render.out);
  if (fap_out && !o.render.png_dir.empty())
    return usage("--png-dir needs a video output (-o out.mp4)");
  const double fps = o.render.fps > 0 ? o.render.fps : kDefaultFps;
  auto settings = animation_settings(o.animate, fps);
  if (!settings.ok()) return fail_with(kCmd, settings.error());
  std::string transcript = o.text;
  if (!o.text_file.empty()) {
    auto t = read_text_file(o.text_file, "transcript");
    if (!t.ok()) return fail_with(kCmd, t.error());
    transcript = std::move(*t);
  }
  const bool aligned = !o.text.empty() || !o.text_file.empty();

  StatusLine status(o.render.quiet);
  auto samples = speech::read_audio_mono(o.audio, speech::kRecognizerRate, [&](double s) {
    status.show("reading " + o.audio + ": " + seconds(s));
  });
  if (!samples.ok()) {
    status.done();
    return fail_with(kCmd, samples.error());
  }
  const double duration = static_cast<double>(samples->size()) / speech::kRecognizerRate;
  speech::RecognizerSettings rs;
  rs.warn = [&status](const std::string& w) {
    status.done();
    std::fprintf(stderr, "m4face lipsync: warning: %s\n", w.c_str());
  };
  status.show(std::string(aligned ? "aligning the transcript to " : "recognising phonemes in ") +
              seconds(duration) + " of audio...");
  const auto t0 = Clock::now();
  auto phonemes = aligned ? speech::align_transcript(*samples, transcript, rs)
                          : speech::recognize_phonemes(*samples, rs);
  if (!phonemes.ok()) {
    status.done();
    return fail_with(kCmd, phonemes.error());
  }
  status.show(std::to_string(phonemes->size()) + " phonemes in " +
              seconds(std::chrono::duration<double>(Clock::now() - t0).count()));
  status.done();
  auto frames = speech::animate(*phonemes, duration, *settings);
  if (!frames.ok()) return fail_with(kCmd, frames.error());

  if (!o.phonemes_out.empty())
    if (Status st = write_phonemes(o.phonemes_out, *phonemes); !st.ok())
      return fail_with(kCmd, st.error());
  if (fap_out) {
    if (Status st = speech::write_fap_file(o.render.out, *frames, fps, "m4face_lipsync"); !st.ok())
      return fail_with(kCmd, st.error());
    if (!o.render.quiet)
      std::fprintf(stderr, "m4face lipsync: %zu frames at %g fps (%.2f s) -> %s\n", frames->size(),
                   fps, duration, o.render.out.c_str());
    return kExitOk;
  }
  auto tmp = TempDir::create();
  if (!tmp.ok()) return fail_with(kCmd, tmp.error());
  RenderOptions r = o.render;
  r.stream = tmp->file("lipsync.fap");
  r.fps = fps;
  r.audio = o.audio;
  if (Status st = speech::write_fap_file(r.stream, *frames, fps, "m4face_lipsync"); !st.ok())
    return fail_with(kCmd, st.error());
  return run_render(r, kCmd);
}

RunFn add_lipsync(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("speech", o->audio,
                 "Recorded speech (anything FFmpeg decodes: WAV, MP3, FLAC, M4A, ...)")
      ->required();
  sub.add_option("--text", o->text, "The transcript: the phonemes are aligned to it");
  sub.add_option("--text-file", o->text_file, "Read the transcript from this file");
  sub.add_option("-o,--output", o->render.out,
                 "out.fap (the FAP stream; - for stdout) or out.mp4 (the video with the speech)")
      ->required();
  sub.add_option(
      "--phonemes", o->phonemes_out,
      "Also write the phonemes found, one \"START END PHONE VISEME\" line each (seconds)");
  add_animate_options(sub, o->animate);
  add_render_options(sub, o->render);
  return [o]() -> int { return run(*o); };
}

}  // namespace

M4FACE_COMMAND(lipsync, 74,
               "Lip-sync recorded speech (PocketSphinx): a FAP stream or a talking-head MP4",
               add_lipsync)

}  // namespace m4face::cli
