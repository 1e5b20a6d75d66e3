// The camera options shared by `m4face render`, `play` and `face --png`:
//   --camera front|three-quarter|side|bust, --yaw DEG, --pitch DEG,
//   --background #RRGGBB or a PNG picture (scaled to cover the frame).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "m4face/fapu/result.h"
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"

namespace m4face::cli {

struct CameraOptions {
  std::string camera = "front";
  double yaw = 0;
  double pitch = 0;
  std::string background;  // empty: the renderer's default grey
};

// Adds --camera, --yaw, --pitch and --background to `sub`; `o` must outlive it.
// `camera_name` is the option's name ("--camera"; `face` also accepts its older --view).
void add_camera_options(CLI::App& sub, CameraOptions& o,
                        const std::string& camera_name = "--camera");

// A --background colour: "#RRGGBB" (or "RRGGBB"), hex digits of either case. nullopt when
// the text is not one.
std::optional<std::array<float, 4>> parse_background_color(const std::string& text);

// The options applied to `draw` (camera and background colour); a PNG background is read
// into `picture` and draw.background_image points at it. kUsage for a bad --camera,
// --yaw/--pitch out of -360..360 / -89..89; the PNG's own error (file and what is wrong)
// when it does not read.
Status apply_camera_options(const CameraOptions& o, render::DrawOptions& draw,
                            render::Image& picture);

}  // namespace m4face::cli
