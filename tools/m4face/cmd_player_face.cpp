// m4face face [--face F] [--json] [--png OUT --show neutral|feature-points|regions
//             [--size WxH] [--camera front|three-quarter|side|bust] [--yaw D] [--pitch D]
//             [--background #RRGGBB|PNG]]
// Loads a face (the default head without --face) and reports its parts, vertex and
// triangle counts, FAPUs, regions and feature points, or draws it headless.
#include <array>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cmd_player_camera_options.h"
#include "cmd_player_face_options.h"
#include "command.h"
#include "face_files.h"
#include "m4face/face/face_loader.h"
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"

namespace m4face::cli {
namespace {

struct Options {
  std::string face;
  bool json = false;
  std::string png;
  std::string show = "neutral";
  std::string size = "640x480";
  bool no_complete = false;
  CameraOptions camera;  // --camera (or its older name --view), --yaw, --pitch, --background
};

// Distinct colours for the 15 regions, in Region order.
constexpr std::array<std::array<uint8_t, 3>, face::kNumRegions> kRegionColors = {{
    {230, 190, 60},   // forehead
    {230, 80, 60},    // nose
    {40, 60, 220},    // eyeball_left
    {60, 150, 240},   // eyeball_right
    {160, 70, 220},   // eyelid_left
    {230, 90, 200},   // eyelid_right
    {70, 190, 80},    // cheek_left
    {190, 230, 60},   // cheek_right
    {250, 150, 40},   // upper_mouth
    {150, 80, 30},    // lower_mouth
    {250, 250, 250},  // teeth_upper
    {170, 170, 170},  // teeth_lower
    {250, 150, 160},  // tongue
    {40, 200, 200},   // ears
    {100, 100, 105},  // remainder
}};

bool parse_size(const std::string& s, int& w, int& h) {
  int n = 0;
  if (std::sscanf(s.c_str(), "%dx%d%n", &w, &h, &n) != 2 || n != static_cast<int>(s.size()))
    return false;
  return w >= 16 && h >= 16 && w <= 8192 && h <= 8192;
}

nlohmann::json report_json(const face::FaceModel& f, const std::vector<std::string>& completed) {
  nlohmann::json j;
  j["name"] = f.name;
  j["source"] = f.source;
  j["vertices"] = f.vertex_count();
  j["triangles"] = f.triangle_count();
  j["unit_mm"] = f.unit_mm;
  nlohmann::json parts = nlohmann::json::object();
  for (const face::Part& p : f.parts) parts[p.name] = p.vertex_count;
  j["parts"] = parts;
  nlohmann::json kinds = nlohmann::json::object();
  for (const face::Part& p : f.parts) kinds[p.name] = face::part_kind_name(p.kind);
  j["part_kinds"] = kinds;
  j["completed"] = completed;
  const double k = 1024 * f.unit_mm;
  j["fapu0_mm"] = {{"IRISD0", f.fapus.irisd * k},
                   {"ES0", f.fapus.es * k},
                   {"ENS0", f.fapus.ens * k},
                   {"MNS0", f.fapus.mns * k},
                   {"MW0", f.fapus.mw * k}};
  nlohmann::json fps = nlohmann::json::object();
  nlohmann::json missing = nlohmann::json::array();
  for (size_t i = 0; i < f.feature_points.size(); ++i) {
    const face::FeaturePoint& fp = f.feature_points[i];
    const std::string name(fapu::feature_points()[i].name);
    if (!fp.present) {
      missing.push_back(name);
      continue;
    }
    nlohmann::json e;
    if (fp.vertex >= 0) {
      const face::Part& part = f.parts[f.vertex_part[static_cast<size_t>(fp.vertex)]];
      e["part"] = part.name;
      e["vertex"] = static_cast<uint32_t>(fp.vertex) - part.first_vertex;
    } else {
      e["part"] = nullptr;
      e["vertex"] = nullptr;
    }
    e["position"] = {fp.position.x, fp.position.y, fp.position.z};
    fps[name] = e;
  }
  j["feature_points"] = fps;
  j["feature_points_missing"] = missing;
  std::array<size_t, face::kNumRegions> count{};
  for (face::Region r : f.vertex_region) ++count[static_cast<size_t>(r)];
  nlohmann::json regions = nlohmann::json::object();
  for (int r = 0; r < face::kNumRegions; ++r)
    regions[std::string(face::region_name(static_cast<face::Region>(r)))] =
        count[static_cast<size_t>(r)];
  j["regions"] = regions;
  return j;
}

void report_text(const face::FaceModel& f, const std::vector<std::string>& completed) {
  const nlohmann::json j = report_json(f, completed);
  std::printf("face %s (%s)\n", f.name.c_str(), f.source.c_str());
  std::printf("%zu vertices, %zu triangles, %g mm per model unit\n", f.vertex_count(),
              f.triangle_count(), f.unit_mm);
  std::printf("parts:\n");
  for (const face::Part& p : f.parts)
    std::printf("  %-14s %-12s %7u vertices %7u triangles%s\n", p.name.c_str(),
                std::string(face::part_kind_name(p.kind)).c_str(), p.vertex_count, p.triangle_count,
                p.texture >= 0 ? "  textured" : "");
  if (!completed.empty()) {
    std::printf("completed (added procedurally):");
    for (const std::string& c : completed) std::printf(" %s", c.c_str());
    std::printf("\n");
  }
  std::printf("FAPU0 (mm):");
  for (const char* n : {"IRISD0", "ES0", "ENS0", "MNS0", "MW0"})
    std::printf(" %s %.2f", n, j["fapu0_mm"][n].get<double>());
  std::printf("\nregions (vertices):\n");
  for (int r = 0; r < face::kNumRegions; ++r) {
    const std::string name(face::region_name(static_cast<face::Region>(r)));
    std::printf("  %-14s %zu\n", name.c_str(), j["regions"][name].get<size_t>());
  }
  const auto& missing = j["feature_points_missing"];
  std::printf("feature points: %zu of %d present", j["feature_points"].size(),
              fapu::kNumFeaturePoints);
  if (missing.empty()) {
    std::printf(", none missing\n");
  } else {
    std::printf("; missing:");
    for (const auto& m : missing) std::printf(" %s", m.get<std::string>().c_str());
    std::printf("\n");
  }
}

int draw(const face::FaceModel& f, const Options& o) {
  int w = 0, h = 0;
  if (!parse_size(o.size, w, h)) {
    std::cerr << "m4face face: --size must be WxH with sides 16..8192, got '" << o.size << "'\n";
    return kExitUsage;
  }
  render::DrawOptions opt;
  render::Image background;
  if (Status st = apply_camera_options(o.camera, opt, background); !st.ok()) {
    if (st.error().kind == ErrorKind::kUsage) {
      std::cerr << "m4face face: " << st.error().message << "\n";
      return kExitUsage;
    }
    return fail("face", st.error().to_string());
  }
  std::vector<render::Marker> markers;
  std::vector<uint8_t> colors;
  if (o.show == "feature-points") {
    for (size_t i = 0; i < f.feature_points.size(); ++i) {
      const face::FeaturePoint& fp = f.feature_points[i];
      if (!fp.present) continue;
      render::Marker m;
      m.position = {static_cast<float>(fp.position.x), static_cast<float>(fp.position.y),
                    static_cast<float>(fp.position.z)};
      m.label = fapu::feature_points()[i].name;
      markers.push_back(m);
    }
    opt.markers = markers;
  } else if (o.show == "regions") {
    colors.resize(f.vertex_count() * 4);
    for (size_t v = 0; v < f.vertex_count(); ++v) {
      const auto& c = kRegionColors[static_cast<size_t>(f.vertex_region[v])];
      colors[4 * v] = c[0];
      colors[4 * v + 1] = c[1];
      colors[4 * v + 2] = c[2];
      colors[4 * v + 3] = 255;
    }
    opt.vertex_colors = colors;
  } else if (o.show != "neutral") {
    std::cerr << "m4face face: --show must be neutral, feature-points or regions\n";
    return kExitUsage;
  }
  auto image = render::render_still(f, {}, opt, w, h);
  if (!image.ok()) return fail("face", image.error().to_string());
  if (Status st = render::write_png(o.png, image.value()); !st.ok())
    return fail("face", st.error().to_string());
  return kExitOk;
}

RunFn add_face(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("--face", o->face,
                 "Face description (.json) or bare mesh; default: the default head");
  sub.add_flag("--json", o->json, "Print one JSON object instead of text");
  sub.add_option("--png", o->png, "Draw the face into this PNG file instead of reporting");
  sub.add_option("--show", o->show, "With --png: neutral, feature-points or regions")
      ->capture_default_str();
  sub.add_option("--size", o->size, "With --png: picture size WxH")->capture_default_str();
  add_camera_options(sub, o->camera, "--camera,--view");
  add_complete_flag(sub, o->no_complete);
  return [o]() -> int {
    face::LoadOptions lo;
    lo.require_feature_points = false;  // this command reports what is missing
    lo.warn = [](const std::string& w) { std::cerr << "m4face face: warning: " << w << "\n"; };
    // The picture never replaces a file of the face (its texture, its description).
    if (!o->png.empty())
      if (const std::string m = output_is_input("--png", o->png, face_files(o->face)); !m.empty()) {
        std::cerr << "m4face face: " << m << "\n";
        return kExitUsage;
      }
    std::vector<std::string> completed;
    auto f = load_command_face(o->face, lo, !o->no_complete, &completed);
    if (!f.ok()) return fail("face", f.error().to_string());
    if (!o->png.empty()) return draw(f.value(), *o);
    if (o->json)
      std::cout << report_json(f.value(), completed).dump(2) << "\n";
    else
      report_text(f.value(), completed);
    return kExitOk;
  };
}

}  // namespace

M4FACE_COMMAND(face, 40,
               "Report a face's parts, FAPUs, regions and feature points, or draw it (--png)",
               add_face)

}  // namespace m4face::cli
