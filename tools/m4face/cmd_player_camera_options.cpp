#include "cmd_player_camera_options.h"

#include <cmath>
#include <filesystem>

#include "cmd_player_common.h"
#include "m4face/face/mesh_io.h"

namespace m4face::cli {

void add_camera_options(CLI::App& sub, CameraOptions& o, const std::string& camera_name) {
  CameraOptions* p = &o;
  sub.add_option(
         camera_name, p->camera,
         "Camera: front, three-quarter, side or bust; framed from the face's feature points")
      ->capture_default_str();
  sub.add_option(
         "--yaw", p->yaw,
         "Turn the camera about the head by this many degrees (positive: toward the face's left)")
      ->capture_default_str();
  sub.add_option("--pitch", p->pitch, "Raise the camera by this many degrees (-89 .. 89)")
      ->capture_default_str();
  sub.add_option("--background", p->background,
                 "Background: #RRGGBB or a PNG picture (scaled to cover the frame)");
}

std::optional<std::array<float, 4>> parse_background_color(const std::string& text) {
  std::string hex = !text.empty() && text[0] == '#' ? text.substr(1) : text;
  if (hex.size() != 6) return std::nullopt;
  std::array<float, 4> c{0, 0, 0, 1};
  for (int k = 0; k < 3; ++k) {
    int v = 0;
    for (int d = 0; d < 2; ++d) {
      const char ch = hex[static_cast<size_t>(2 * k + d)];
      int digit = 0;
      if (ch >= '0' && ch <= '9')
        digit = ch - '0';
      else if (ch >= 'a' && ch <= 'f')
        digit = ch - 'a' + 10;
      else if (ch >= 'A' && ch <= 'F')
        digit = ch - 'A' + 10;
      else
        return std::nullopt;
      v = v * 16 + digit;
    }
    c[static_cast<size_t>(k)] = static_cast<float>(v) / 255.0f;
  }
  return c;
}

Status apply_camera_options(const CameraOptions& o, render::DrawOptions& draw,
                            render::Image& picture) {
  const auto view = render::parse_view(o.camera);
  if (!view)
    return make_error(
        ErrorKind::kUsage,
        "--camera must be front, three-quarter, side or bust, got '" + o.camera + "'");
  if (!std::isfinite(o.yaw) || std::fabs(o.yaw) > 360)
    return make_error(ErrorKind::kUsage, "--yaw must be degrees in -360 .. 360");
  if (!std::isfinite(o.pitch) || std::fabs(o.pitch) > 89)
    return make_error(ErrorKind::kUsage, "--pitch must be degrees in -89 .. 89");
  draw.camera.view = *view;
  draw.camera.yaw_deg = static_cast<float>(o.yaw);
  draw.camera.pitch_deg = static_cast<float>(o.pitch);
  if (o.background.empty()) return {};
  if (auto c = parse_background_color(o.background)) {
    draw.background = *c;
    return {};
  }
  // Not a colour: a picture. A text that looks like a colour but is not one is a usage
  // error rather than a missing file.
  if (o.background[0] == '#')
    return make_error(ErrorKind::kUsage,
                      "--background: '" + o.background + "' is not a #RRGGBB colour");
  // The option's own check (a regular file, named as the option), with the face textures'
  // limit, before render::read_png's (the same limit; it would also read a FIFO once).
  const uint64_t max_bytes = face::MeshReadOptions{}.max_texture_bytes;
  if (Status s = check_side_file(o.background, max_bytes, "--background picture"); !s.ok())
    return s.error();
  auto image = render::read_png(o.background, render::kMaxPngSide, max_bytes);
  if (!image.ok()) return image.error();
  picture = std::move(*image);
  draw.background_image = &picture;
  return {};
}

}  // namespace m4face::cli
