// m4face muscles [--face F] [--muscle-set M] [--json]
//                [--png OUT [--show muscles] [--size WxH] [--view front|side|three-quarter]]
// Lists the face's muscle set (the default one, computed from its feature points and
// FAPUs, overridden by --muscle-set), or draws it: each muscle's line from attachment to
// insertion as a row of dots (attachment dark, insertion in the muscle's colour), and its
// zone shaded on the skin in the muscle's colour, as strongly as the muscle would move the
// skin there (|displacement| at c = 1, relative to the muscle's largest).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cmd_player_face_options.h"
#include "command.h"
#include "face_files.h"
#include "m4face/drive/muscle_files.h"
#include "m4face/drive/muscles.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/vec3.h"
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"

namespace m4face::cli {
namespace {

constexpr const char* kCmd = "muscles";

struct Options {
  std::string face;
  std::string set_file;
  bool json = false;
  std::string png;
  std::string show = "muscles";
  std::string size = "800x800";
  std::string view = "front";
  bool no_complete = false;
};

const char* side_of(const drive::Muscle& m) {
  if (m.kind == drive::MuscleKind::kJaw) return "both";
  const double x = m.kind == drive::MuscleKind::kLinear ? m.insertion[0] : m.attachment[0];
  const double scale = std::max(std::fabs(m.attachment[0]), std::fabs(m.insertion[0])) + 1e-12;
  if (std::fabs(x) < 1e-3 * scale ||
      (m.kind == drive::MuscleKind::kSphincter && std::fabs(x) < 1e-6))
    return "centre";
  return x > 0 ? "left" : "right";
}

nlohmann::json to_json(const drive::MuscleSet& set, const std::vector<size_t>& zone_cps) {
  nlohmann::json arr = nlohmann::json::array();
  for (size_t i = 0; i < set.muscles.size(); ++i) {
    const drive::Muscle& m = set.muscles[i];
    nlohmann::json j;
    j["name"] = m.name;
    j["kind"] = drive::muscle_kind_name(m.kind);
    if (m.lip != drive::MuscleLip::kBoth) j["lip"] = drive::muscle_lip_name(m.lip);
    j["side"] = side_of(m);
    j["tension"] = m.tension;
    if (m.kind == drive::MuscleKind::kLinear) {
      j["attachment"] = m.attachment;
      j["insertion"] = m.insertion;
      j["zone_angle"] = m.zone_angle_deg;
      j["falloff_start"] = m.falloff_start;
      j["falloff_finish"] = m.falloff_finish;
    } else if (m.kind == drive::MuscleKind::kSphincter) {
      j["centre"] = m.attachment;
      j["semi_axes"] = m.semi_axes;
      j["falloff_start"] = m.falloff_start;
      j["purse"] = m.purse;
    }
    j["control_points_in_zone"] = zone_cps[i];
    arr.push_back(j);
  }
  return {{"muscles", arr}};
}

bool parse_size(const std::string& s, int& w, int& h) {
  int n = 0;
  if (std::sscanf(s.c_str(), "%dx%d%n", &w, &h, &n) != 2 || n != static_cast<int>(s.size()))
    return false;
  return w >= 16 && h >= 16 && w <= 8192 && h <= 8192;
}

int draw(const face::FaceModel& f, const drive::MuscleSet& set, const Options& o) {
  int w = 0, h = 0;
  if (!parse_size(o.size, w, h)) {
    fail(kCmd, "--size must be WxH with sides 16..8192, got '" + o.size + "'");
    return kExitUsage;
  }
  const auto view = render::parse_view(o.view);
  if (!view) {
    fail(kCmd, "--view must be front, side or three-quarter");
    return kExitUsage;
  }
  if (o.show != "muscles") {
    fail(kCmd, "--show must be muscles");
    return kExitUsage;
  }
  const size_t nv = f.vertex_count();
  // Zone shading: per vertex the strongest muscle's relative motion, in its colour.
  std::vector<double> best(nv, 0.0);
  std::vector<int> who(nv, -1);
  for (size_t i = 0; i < set.muscles.size(); ++i) {
    const drive::Muscle& m = set.muscles[i];
    if (m.kind == drive::MuscleKind::kJaw) continue;
    std::vector<double> amount(nv, 0.0);
    double top = 0;
    for (size_t v = 0; v < nv; ++v) {
      const face::PartKind k = f.parts[f.vertex_part[v]].kind;
      if (k != face::PartKind::kSkin && k != face::PartKind::kOther) continue;
      amount[v] = face::norm(drive::muscle_displacement(m, 1, face::vertex(f.positions, v)));
      top = std::max(top, amount[v]);
    }
    if (top <= 0) continue;
    for (size_t v = 0; v < nv; ++v) {
      const double a = amount[v] / top;
      if (a > best[v]) {
        best[v] = a;
        who[v] = static_cast<int>(i);
      }
    }
  }
  std::vector<uint8_t> colors(nv * 4);
  for (size_t v = 0; v < nv; ++v) {
    std::array<double, 3> base = {205, 175, 160};
    const face::PartKind k = f.parts[f.vertex_part[v]].kind;
    if (k == face::PartKind::kEyeLeft || k == face::PartKind::kEyeRight) base = {235, 235, 235};
    if (k == face::PartKind::kTeethUpper || k == face::PartKind::kTeethLower)
      base = {240, 240, 230};
    std::array<double, 3> c = base;
    if (who[v] >= 0) {
      const auto mc = render::distinct_color(who[v]);
      const double a = 0.15 + 0.7 * std::sqrt(best[v]);
      for (size_t ch = 0; ch < 3; ++ch) c[ch] = (1 - a) * base[ch] + a * mc[ch];
    }
    for (size_t ch = 0; ch < 3; ++ch)
      colors[4 * v + ch] = static_cast<uint8_t>(std::clamp(c[ch], 0.0, 255.0));
    colors[4 * v + 3] = 255;
  }
  // The muscle lines: dots from the attachment (dark) to the insertion.
  std::vector<render::Marker> markers;
  for (size_t i = 0; i < set.muscles.size(); ++i) {
    const drive::Muscle& m = set.muscles[i];
    if (m.kind != drive::MuscleKind::kLinear) continue;
    const auto mc = render::distinct_color(static_cast<int>(i));
    constexpr int kDots = 14;
    for (int s = 0; s <= kDots; ++s) {
      const double u = static_cast<double>(s) / kDots;
      render::Marker mk;
      for (size_t a = 0; a < 3; ++a)
        mk.position[a] = static_cast<float>((1 - u) * m.attachment[a] + u * m.insertion[a]);
      const double shade = 0.35 + 0.65 * u;
      mk.color = {static_cast<uint8_t>(mc[0] * shade), static_cast<uint8_t>(mc[1] * shade),
                  static_cast<uint8_t>(mc[2] * shade), 255};
      markers.push_back(mk);
    }
  }
  render::DrawOptions opt;
  opt.camera.view = *view;
  opt.vertex_colors = colors;
  opt.markers = markers;
  opt.hide_occluded_markers = false;  // attachments lie on the bone, under the skin
  opt.marker_radius_px = std::max(2.0f, static_cast<float>(h) / 260);
  auto image = render::render_still(f, {}, opt, w, h);
  if (!image.ok()) return fail(kCmd, image.error().to_string());
  if (Status st = render::write_png(o.png, image.value()); !st.ok())
    return fail(kCmd, st.error().to_string());
  return kExitOk;
}

RunFn add_muscles(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("--face", o->face, "Face description (.json) or mesh; default: the default head");
  sub.add_option(
      "--muscle-set", o->set_file,
      "Muscle set overriding or extending the default one (JSON, or Waters' muscle file)");
  sub.add_flag("--json", o->json,
               "Print the set as JSON: each muscle's name, kind, side and geometry");
  sub.add_option("--png", o->png, "Draw the muscles on the face into this PNG file");
  sub.add_option("--show", o->show, "With --png: muscles")->capture_default_str();
  sub.add_option("--size", o->size, "With --png: picture size WxH")->capture_default_str();
  sub.add_option("--view", o->view, "With --png: front, side or three-quarter")
      ->capture_default_str();
  add_complete_flag(sub, o->no_complete);
  return [o]() -> int {
    face::LoadOptions lo;
    lo.warn = [](const std::string& w) { std::cerr << "m4face muscles: warning: " << w << "\n"; };
    // The picture never replaces a file of the face or the muscle set.
    if (!o->png.empty()) {
      std::vector<std::string> inputs = face_files(o->face);
      inputs.push_back(o->set_file);
      if (const std::string m = output_is_input("--png", o->png, inputs); !m.empty()) {
        std::cerr << "m4face muscles: " << m << "\n";
        return kExitUsage;
      }
    }
    auto f = load_command_face(o->face, lo, !o->no_complete);
    if (!f.ok()) return fail(kCmd, f.error().to_string());
    auto set = drive::default_muscle_set(*f);
    if (!set.ok()) return fail(kCmd, set.error().to_string());
    if (!o->set_file.empty()) {
      auto s = drive::load_muscle_set(o->set_file, *set, *f);
      if (!s.ok()) return fail(kCmd, s.error().to_string());
      set = std::move(*s);
    }
    for (const drive::Muscle& m : set->muscles)
      if (Status st = drive::validate_muscle(m); !st.ok())
        return fail(kCmd, st.error().to_string());
    if (!o->png.empty()) return draw(*f, *set, *o);
    // Active control points in each zone (what the paper's mode moves): from the neutral
    // feature points, which is where the design puts its active points.
    std::vector<size_t> zone_cps(set->size(), 0);
    for (size_t i = 0; i < set->size(); ++i)
      for (const face::FeaturePoint& fp : f->feature_points)
        if (fp.present &&
            drive::in_muscle_zone(set->muscles[i], {fp.position.x, fp.position.y, fp.position.z}))
          ++zone_cps[i];
    if (o->json) {
      std::cout << to_json(*set, zone_cps).dump(2) << "\n";
      return kExitOk;
    }
    std::printf("%zu muscles on %s (Left_ is the face's own left, +x; model units)\n", set->size(),
                f->name.c_str());
    std::printf("%-34s %-9s %-6s %5s %9s %9s %6s %s\n", "name", "kind", "side", "alpha", "Rs", "Rf",
                "tau", "feature points in zone");
    for (size_t i = 0; i < set->size(); ++i) {
      const drive::Muscle& m = set->muscles[i];
      std::printf("%-34s %-9s %-6s %5.0f %9.4g %9.4g %6.3g %zu\n", m.name.c_str(),
                  std::string(drive::muscle_kind_name(m.kind)).c_str(), side_of(m),
                  m.kind == drive::MuscleKind::kLinear ? m.zone_angle_deg : 0.0,
                  m.kind == drive::MuscleKind::kJaw ? 0.0 : m.falloff_start,
                  m.kind == drive::MuscleKind::kJaw ? 0.0 : m.falloff_finish, m.tension,
                  zone_cps[i]);
    }
    return kExitOk;
  };
}

}  // namespace

M4FACE_COMMAND(
    muscles, 45,
    "List the face's muscle set (Waters' muscles from its feature points) or draw it (--png)",
    add_muscles)

}  // namespace m4face::cli
