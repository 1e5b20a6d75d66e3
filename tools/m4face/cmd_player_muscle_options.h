// The muscle options shared by `m4face render`, `play` and `export`:
//   --muscles ANIM (CSV or JSON keyframes), --muscle-set M (JSON or Waters' format),
//   --expression NAME:WEIGHT (repeatable, case-insensitive), --muscle-expressions FILE,
//   --muscle-mode control-points|classic.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "m4face/drive/driver.h"
#include "m4face/drive/muscle_files.h"
#include "m4face/drive/muscles.h"
#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"

namespace m4face::cli {

struct MuscleOptions {
  std::string animation;
  std::string set_file;
  std::vector<std::string> expressions;
  std::string expressions_file;
  std::string mode = "control-points";
  bool active() const { return !animation.empty() || !expressions.empty(); }
  // A usage error's text when an option that only shapes the muscles is given without
  // --muscles or --expression (it would change nothing, and its file was never read);
  // empty otherwise.
  std::string unused() const {
    if (active()) return {};
    const char* name = !set_file.empty()           ? "--muscle-set"
                       : !expressions_file.empty() ? "--muscle-expressions"
                       : mode != "control-points"  ? "--muscle-mode"
                                                   : nullptr;
    return name ? std::string(name) + " needs --muscles or --expression (alone it changes nothing)"
                : std::string();
  }
};

void add_muscle_options(CLI::App& sub, MuscleOptions& o);

// Everything the options name, loaded and resolved for one face.
struct MuscleInputs {
  drive::MuscleSet set;
  drive::MuscleExpressions expressions;
  std::optional<drive::MuscleAnimation> animation;
  std::vector<double> still;  // the --expression contractions, added to every frame
  drive::MuscleMode mode = drive::MuscleMode::kControlPoints;

  // Contractions at time t into `out` (set.size()). Allocates nothing.
  void at(double t, std::span<double> out) const;
  // Seconds: the animation's last keyframe + 1 / fps, or `still_s` without an animation.
  double duration(double fps, double still_s) const;
};

// kUsage for a bad --expression or --muscle-mode; the files' own errors otherwise.
Result<MuscleInputs> load_muscle_inputs(const MuscleOptions& o, const face::FaceModel& face,
                                        double fps);

}  // namespace m4face::cli
