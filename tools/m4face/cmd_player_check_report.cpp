// m4face check --report DIR: the HTML report (conformance/html_report.h makes the page)
// and the pictures it shows, drawn headless: the neutral face, and the face at each
// plotted FAP's two limits with that FAP alone, through the driver the checks used.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <vector>

#include "cmd_player_check.h"
#include "command.h"
#include "m4face/conformance/html_report.h"
#include "m4face/drive/driver.h"
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"

namespace m4face::cli {
namespace {

namespace fs = std::filesystem;

constexpr int kPictureSide = 480;  // full pictures, square
constexpr int kThumbFactor = 4;    // thumbnails: 120 x 120

// Box-filter reduction by an integer factor (the picture's sides are multiples of it).
render::Image downscale(const render::Image& in, int f) {
  render::Image out(in.width / f, in.height / f);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int c = 0; c < 4; ++c) {
        int sum = 0;
        for (int j = 0; j < f; ++j)
          for (int i = 0; i < f; ++i) sum += in.pixel(x * f + i, y * f + j)[c];
        out.rgba[(static_cast<size_t>(y) * out.width + x) * 4 + c] =
            static_cast<uint8_t>((sum + f * f / 2) / (f * f));
      }
  return out;
}

// How to look at one FAP's two poses: the box around the skin that moves (at least a
// third of the face's size, so the picture keeps its context), from the side when the
// motion is mostly along z (pushing the lips, thrusting the jaw), else from the front.
render::Camera framing(const face::FaceModel& face, const render::Box& face_box,
                       const std::vector<const std::vector<float>*>& poses) {
  const std::vector<float>& neutral = face.positions;
  const size_t nv = face.vertex_count();
  double max_d = 0;
  std::array<double, 3> axis_sum{0, 0, 0};
  for (const auto* p : poses)
    for (size_t v = 0; v < nv; ++v) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        const double d = (*p)[3 * v + k] - neutral[3 * v + k];
        d2 += d * d;
        axis_sum[static_cast<size_t>(k)] += std::abs(d);
      }
      max_d = std::max(max_d, std::sqrt(d2));
    }
  render::Camera cam;
  if (!(max_d > 0)) return cam;  // nothing moves: the whole face
  cam.view =
      axis_sum[2] > std::max(axis_sum[0], axis_sum[1]) ? render::View::kSide : render::View::kFront;
  render::Box box{{1e30f, 1e30f, 1e30f}, {-1e30f, -1e30f, -1e30f}};
  for (const auto* p : poses)
    for (size_t v = 0; v < nv; ++v) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        const double d = (*p)[3 * v + k] - neutral[3 * v + k];
        d2 += d * d;
      }
      if (std::sqrt(d2) < 0.1 * max_d) continue;
      for (size_t k = 0; k < 3; ++k) {
        box.min[k] = std::min({box.min[k], neutral[3 * v + k], (*p)[3 * v + k]});
        box.max[k] = std::max({box.max[k], neutral[3 * v + k], (*p)[3 * v + k]});
      }
    }
  float face_side = 0;
  for (size_t k = 0; k < 3; ++k) face_side = std::max(face_side, face_box.max[k] - face_box.min[k]);
  const float min_half = face_side / 6;
  for (size_t k = 0; k < 3; ++k) {
    const float c = 0.5f * (box.min[k] + box.max[k]);
    const float half = std::max(0.6f * (box.max[k] - box.min[k]), min_half);
    box.min[k] = c - half;
    box.max[k] = c + half;
  }
  cam.frame = box;
  return cam;
}

// The report folder, built under a hidden temporary name next to DIR and renamed into
// place; the destructor removes whatever is left of it when commit() was not reached.
class StagedFolder {
 public:
  explicit StagedFolder(fs::path target) : target_(std::move(target)) {
    fs::path parent = target_.parent_path();
    if (parent.empty()) parent = ".";
    tmp_ = parent / ("." + target_.filename().string() + ".tmp-" + std::to_string(::getpid()));
    old_ = parent / ("." + target_.filename().string() + ".old-" + std::to_string(::getpid()));
  }
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  ~StagedFolder() {
    std::error_code ec;
    if (!committed_) fs::remove_all(tmp_, ec);
  }
  const fs::path& path() const { return tmp_; }

  // Refuses to replace anything but a former report or an empty folder.
  std::string check_target() const {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(target_, ec);
    if (!fs::exists(st)) return {};
    if (!fs::is_directory(st)) return target_.string() + ": exists and is not a folder";
    if (!fs::is_empty(target_, ec) && !fs::exists(target_ / "index.html"))
      return target_.string() + ": folder is not empty and holds no index.html; not replacing it";
    return {};
  }
  std::string create() {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
    fs::create_directories(tmp_ / "img", ec);
    if (ec) return tmp_.string() + ": cannot create folder: " + ec.message();
    return {};
  }
  // DIR becomes the staged folder; a former DIR is removed only once the new one is in.
  std::string commit() {
    std::error_code ec;
    const bool replace = fs::exists(target_, ec);
    if (replace) {
      fs::remove_all(old_, ec);
      fs::rename(target_, old_, ec);
      if (ec) return target_.string() + ": cannot move the former report aside: " + ec.message();
    }
    fs::rename(tmp_, target_, ec);
    if (ec) {
      const std::string msg =
          target_.string() + ": cannot rename the new report into place: " + ec.message();
      std::error_code ec2;
      if (replace) fs::rename(old_, target_, ec2);
      return msg;
    }
    committed_ = true;
    if (replace) fs::remove_all(old_, ec);
    return {};
  }

 private:
  fs::path target_, tmp_, old_;
  bool committed_ = false;
};

// Draws every pose into folder/<pose.file> and its thumbnail; returns the poses drawn, or
// an error message.
Result<std::vector<conformance::Pose>> draw_poses(drive::Driver& driver,
                                                  const std::vector<conformance::Pose>& poses,
                                                  const fs::path& folder) {
  const face::FaceModel& face = driver.face();
  auto ctx = render::OffscreenContext::create(kPictureSide, kPictureSide);
  if (!ctx.ok()) return ctx.error();
  auto renderer = render::Renderer::create(ctx->get_proc_address());
  if (!renderer.ok()) return renderer.error();
  if (Status st = renderer->set_face(face); !st.ok()) return st.error();
  const render::Box face_box = renderer->face_box();

  std::map<int, std::vector<size_t>> by_fap;  // pose indices per FAP
  for (size_t i = 0; i < poses.size(); ++i) by_fap[poses[i].fap].push_back(i);

  std::vector<std::vector<float>> positions;
  std::vector<conformance::Pose> drawn;
  for (const auto& [fap, indices] : by_fap) {
    positions.assign(indices.size(), std::vector<float>(face.positions.size()));
    std::vector<const std::vector<float>*> ptrs;
    for (size_t j = 0; j < indices.size(); ++j) {
      const conformance::Pose& p = poses[indices[j]];
      if (fap >= 3 && fap <= fapu::kNumFaps) {
        drive::FapValues values;
        values.at(fap) = p.value;
        driver.apply(values, positions[j], {});
      } else {
        positions[j] = face.positions;  // the neutral face (FAPs 1 and 2 are not posed alone)
      }
      ptrs.push_back(&positions[j]);
    }
    render::DrawOptions opt;
    opt.camera = framing(face, face_box, ptrs);
    // The FAP's feature point, where the pose has carried it.
    const face::FeaturePoint* fp = nullptr;
    if (fap >= 1 && fap <= fapu::kNumFaps && !fapu::fap(fap).feature_point.empty())
      fp = face.feature_point(fapu::fap(fap).feature_point);
    for (size_t j = 0; j < indices.size(); ++j) {
      const conformance::Pose& p = poses[indices[j]];
      std::array<render::Marker, 1> marker;
      if (fp && fp->present && fp->vertex >= 0) {
        const size_t v = static_cast<size_t>(fp->vertex);
        marker[0].position = {positions[j][3 * v], positions[j][3 * v + 1],
                              positions[j][3 * v + 2]};
        marker[0].color = {255, 200, 0, 255};
        opt.markers = marker;
      } else {
        opt.markers = {};
      }
      if (Status st = renderer->draw(positions[j], {}, opt, ctx->target()); !st.ok())
        return st.error();
      auto image = ctx->read_image();
      if (!image.ok()) return image.error();
      if (Status st = render::write_png((folder / p.file).string(), *image); !st.ok())
        return st.error();
      if (Status st =
              render::write_png((folder / p.thumbnail).string(), downscale(*image, kThumbFactor));
          !st.ok())
        return st.error();
      drawn.push_back(p);
    }
  }
  return drawn;
}

}  // namespace

int write_report(const CheckOptions& opts, const conformance::Report& report,
                 drive::Driver* driver) {
  const char* cmd = "check";
  fs::path target = fs::path(opts.report_dir).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();  // "out/" -> "out"
  if (target.empty() || target == "." || target == "..")
    return fail(cmd, "--report: give a folder name, not '" + opts.report_dir + "'");
  {
    std::error_code ec;
    if (!target.parent_path().empty()) fs::create_directories(target.parent_path(), ec);
    if (ec)
      return fail(cmd, target.parent_path().string() + ": cannot create folder: " + ec.message());
  }
  StagedFolder staged(target);
  if (std::string e = staged.check_target(); !e.empty()) return fail(cmd, e);
  if (std::string e = staged.create(); !e.empty()) return fail(cmd, e);

  conformance::HtmlSettings settings;
  char tol[160];
  std::snprintf(tol, sizeof tol, "tolerances: displacement %g%%, rotation %g%%, locality %g%%",
                100 * opts.displacement_tolerance, 100 * opts.rotation_tolerance,
                100 * opts.leak_tolerance);
  settings.footer = tol;
  std::vector<conformance::Pose> drawn;
  if (driver) {
    auto d = draw_poses(*driver, conformance::report_poses(report, settings), staged.path());
    if (!d.ok()) return fail(cmd, "--report: cannot draw the pictures: " + d.error().to_string());
    drawn = std::move(*d);
  }
  const std::string html = conformance::report_html(report, drawn, settings);
  {
    std::ofstream out(staged.path() / "index.html", std::ios::binary);
    out.write(html.data(), static_cast<std::streamsize>(html.size()));
    out.close();
    if (!out) return fail(cmd, (staged.path() / "index.html").string() + ": cannot write");
  }
  if (std::string e = staged.commit(); !e.empty()) return fail(cmd, e);
  if (!opts.quiet)
    std::cerr << "m4face check: report written to " << (target / "index.html").string() << " ("
              << drawn.size() << " pictures)\n";
  return kExitOk;
}

}  // namespace m4face::cli
