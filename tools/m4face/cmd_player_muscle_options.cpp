// The muscle options of render, play and export (cmd_player_muscle_options.h).
#include "cmd_player_muscle_options.h"

#include <algorithm>

namespace m4face::cli {

void add_muscle_options(CLI::App& sub, MuscleOptions& o) {
  sub.add_option("--muscles", o.animation,
                 "Muscle animation: CSV (time or frame, then a column per muscle or expression) or "
                 "JSON keyframes; with a stream, its FAPs and the muscles add");
  sub.add_option(
      "--muscle-set", o.set_file,
      "Muscle set overriding or extending the face's default one (JSON, or Waters' muscle "
      "file)");
  sub.add_option("--expression", o.expressions,
                 "A still muscle expression or muscle, NAME:WEIGHT (happiness, anger, surprise, "
                 "sadness, fear, disgust, or any muscle; case-insensitive); repeatable");
  sub.add_option(
      "--muscle-expressions", o.expressions_file,
      "Muscle expressions (JSON, or Waters' expression-macro file) added to the built-in "
      "six");
  sub.add_option("--muscle-mode", o.mode,
                 "control-points (the paper's: muscles move active control points, DFFD moves the "
                 "skin) or classic (Waters: muscles move every skin vertex in their zone)")
      ->capture_default_str();
}

void MuscleInputs::at(double t, std::span<double> out) const {
  if (animation)
    animation->sample(t, out);
  else
    std::fill(out.begin(), out.end(), 0.0);
  for (size_t i = 0; i < out.size() && i < still.size(); ++i) out[i] += still[i];
}

double MuscleInputs::duration(double fps, double still_s) const {
  if (animation) return animation->last_time() + 1 / fps;
  return still_s;
}

Result<MuscleInputs> load_muscle_inputs(const MuscleOptions& o, const face::FaceModel& face,
                                        double fps) {
  MuscleInputs in;
  if (o.mode == "control-points")
    in.mode = drive::MuscleMode::kControlPoints;
  else if (o.mode == "classic")
    in.mode = drive::MuscleMode::kClassicWaters;
  else
    return make_error(ErrorKind::kUsage, "--muscle-mode must be control-points or classic");
  auto set = drive::default_muscle_set(face);
  if (!set) return set.error();
  in.set = std::move(*set);
  if (!o.set_file.empty()) {
    auto s = drive::load_muscle_set(o.set_file, in.set, face);
    if (!s) return s.error();
    in.set = std::move(*s);
  }
  in.expressions = drive::builtin_expressions();
  if (!o.expressions_file.empty()) {
    auto e = drive::load_muscle_expressions(o.expressions_file, in.set);
    if (!e) return e.error();
    in.expressions.merge(*e);
  }
  in.still.assign(in.set.size(), 0.0);
  for (const std::string& spec : o.expressions) {
    if (Status st = drive::add_named_activation(spec, in.set, in.expressions, in.still); !st.ok())
      return make_error(ErrorKind::kUsage, "--expression " + st.error().message);
  }
  if (!o.animation.empty()) {
    auto a = drive::load_muscle_animation(o.animation, in.set, in.expressions, fps);
    if (!a) return a.error();
    in.animation = std::move(*a);
  }
  return in;
}

}  // namespace m4face::cli
