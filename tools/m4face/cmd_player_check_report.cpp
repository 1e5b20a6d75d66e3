// m4face check --report DIR: the HTML report (conformance/html_report.h makes the page)
// and the pictures it shows, drawn headless: the neutral face, and the face at each
// plotted FAP's two limits with that FAP alone, through the driver the checks used.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <span>
#include <thread>
#include <vector>

#include "cmd_player_check.h"
#include "cmd_player_check_face_report.h"
#include "command.h"
#include "m4face/conformance/html_report.h"
#include "m4face/drive/driver.h"
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"

namespace m4face::cli {
namespace {

namespace fs = std::filesystem;

constexpr int kPictureSide = 360;  // full pictures, square (PNG encoding is most of the time)
constexpr int kThumbFactor = 3;    // thumbnails: 120 x 120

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

// How to look at one FAP's two poses (or a viseme, an expression): the box around the
// skin that moves (at least a third of the face's size, so the picture keeps its
// context), from the side when `side_allowed` and the motion is mostly along z (pushing
// the lips, thrusting the jaw), else from the front.
render::Camera framing(const face::FaceModel& face, const render::Box& face_box,
                       const std::vector<const std::vector<float>*>& poses, bool side_allowed) {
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
  cam.view = side_allowed && axis_sum[2] > std::max(axis_sum[0], axis_sum[1])
                 ? render::View::kSide
                 : render::View::kFront;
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
    fs::create_directories(tmp_, ec);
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

// One picture to draw: the values to drive, and the framing it shares (a FAP's two limits
// are framed alike, so that they compare).
struct Shot {
  conformance::Picture picture;
  drive::FapValues values;
  std::string frame_key;
};

// Writes pictures (full PNG and thumbnail) on a thread of its own while the next ones
// are drawn: PNG encoding takes more time than drawing. At most kDepth pictures wait.
class PngWriter {
 public:
  PngWriter() : thread_([this] { run(); }) {}
  PngWriter(const PngWriter&) = delete;
  PngWriter& operator=(const PngWriter&) = delete;
  ~PngWriter() { (void)finish(); }  // after an early return: the error is moot

  void push(render::Image image, std::string full, std::string thumbnail) {
    std::unique_lock lock(mutex_);
    room_.wait(lock, [&] { return queue_.size() < kDepth; });
    queue_.push_back({std::move(image), std::move(full), std::move(thumbnail)});
    ready_.notify_one();
  }
  // Waits for every picture; the first error, if any.
  Status finish() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
      ready_.notify_one();
    }
    if (thread_.joinable()) thread_.join();
    return error_ ? Status(*error_) : Status();
  }
  bool failed() {
    std::lock_guard lock(mutex_);
    return error_.has_value();
  }

 private:
  static constexpr size_t kDepth = 3;
  struct Job {
    render::Image image;
    std::string full, thumbnail;
  };
  void run() {
    for (;;) {
      Job job;
      {
        std::unique_lock lock(mutex_);
        ready_.wait(lock, [&] { return !queue_.empty() || done_; });
        if (queue_.empty()) return;
        job = std::move(queue_.front());
        queue_.pop_front();
        room_.notify_one();
        if (error_) continue;  // after a failure, drop the rest
      }
      Status st = render::write_png(job.full, job.image);
      if (st.ok()) st = render::write_png(job.thumbnail, downscale(job.image, kThumbFactor));
      if (!st.ok()) {
        std::lock_guard lock(mutex_);
        if (!error_) error_ = st.error();
      }
    }
  }
  std::mutex mutex_;
  std::condition_variable ready_, room_;
  std::deque<Job> queue_;
  bool done_ = false;
  std::optional<Error> error_;
  std::thread thread_;  // last: starts once the members above exist
};

// Draws every shot into folder/<picture.file> and its thumbnail; the pictures drawn.
Result<std::vector<conformance::Picture>> draw_shots(drive::Driver& driver,
                                                     const std::vector<Shot>& shots,
                                                     const fs::path& folder) {
  const face::FaceModel& face = driver.face();
  auto ctx = render::OffscreenContext::create(kPictureSide, kPictureSide);
  if (!ctx.ok()) return ctx.error();
  auto renderer = render::Renderer::create(ctx->get_proc_address());
  if (!renderer.ok()) return renderer.error();
  if (Status st = renderer->set_face(face); !st.ok()) return st.error();
  const render::Box face_box = renderer->face_box();

  std::map<std::string, std::vector<size_t>> groups;  // shot indices per framing
  std::vector<std::string> order;
  for (size_t i = 0; i < shots.size(); ++i) {
    auto [it, fresh] = groups.try_emplace(shots[i].frame_key);
    if (fresh) order.push_back(shots[i].frame_key);
    it->second.push_back(i);
  }
  std::vector<std::vector<float>> positions;
  std::vector<conformance::Picture> drawn;
  PngWriter writer;
  for (const std::string& key : order) {
    const std::vector<size_t>& indices = groups[key];
    positions.assign(indices.size(), std::vector<float>(face.positions.size()));
    std::vector<const std::vector<float>*> ptrs;
    for (size_t j = 0; j < indices.size(); ++j) {
      driver.apply(shots[indices[j]].values, positions[j], {});
      ptrs.push_back(&positions[j]);
    }
    render::DrawOptions opt;
    opt.camera = framing(face, face_box, ptrs, shots[indices.front()].picture.kind == "fap");
    for (size_t j = 0; j < indices.size(); ++j) {
      const conformance::Picture& p = shots[indices[j]].picture;
      // A FAP's feature point, where the pose has carried it.
      std::array<render::Marker, 1> marker;
      opt.markers = {};
      if (p.kind == "fap" && fapu::is_valid_fap(p.fap) && !fapu::fap(p.fap).feature_point.empty()) {
        const face::FeaturePoint* fp = face.feature_point(fapu::fap(p.fap).feature_point);
        if (fp && fp->present && fp->vertex >= 0) {
          const size_t v = static_cast<size_t>(fp->vertex);
          marker[0].position = {positions[j][3 * v], positions[j][3 * v + 1],
                                positions[j][3 * v + 2]};
          marker[0].color = {255, 200, 0, 255};
          opt.markers = marker;
        }
      }
      if (Status st = renderer->draw(positions[j], {}, opt, ctx->target()); !st.ok())
        return st.error();
      auto image = ctx->read_image();
      if (!image.ok()) return image.error();
      if (writer.failed()) break;
      writer.push(std::move(*image), (folder / p.file).string(), (folder / p.thumbnail).string());
      drawn.push_back(p);
    }
  }
  if (Status st = writer.finish(); !st.ok()) return st.error();
  return drawn;
}

// The folder: pictures (when `face` is given, posed through a driver made with
// `driver_settings`), then index.html, then the rename.
int write_folder(const CheckOptions& opts, const conformance::Report& report,
                 std::span<const conformance::FapPlot> plots, std::vector<Shot> shots,
                 const face::FaceModel* face, const drive::DriverSettings* driver_settings) {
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

  std::vector<conformance::Picture> drawn;
  if (face && !shots.empty()) {
    std::vector<conformance::Picture> pictures;
    for (const Shot& s : shots) pictures.push_back(s.picture);
    conformance::assign_picture_files(pictures);
    for (size_t i = 0; i < shots.size(); ++i) shots[i].picture = pictures[i];
    std::error_code ec;
    fs::create_directories(staged.path() / "img", ec);
    if (ec)
      return fail(cmd,
                  (staged.path() / "img").string() + ": cannot create folder: " + ec.message());
    auto driver = drive::Driver::create(*face, *driver_settings);
    if (!driver.ok())
      return fail(cmd, "--report: cannot pose the face: " + driver.error().to_string());
    auto d = draw_shots(**driver, shots, staged.path());
    if (!d.ok()) return fail(cmd, "--report: cannot draw the pictures: " + d.error().to_string());
    drawn = std::move(*d);
  }
  conformance::HtmlSettings settings;
  char tol[160];
  std::snprintf(tol, sizeof tol, "tolerances: displacement %g%%, rotation %g%%, locality %g%%",
                100 * opts.displacement_tolerance, 100 * opts.rotation_tolerance,
                100 * opts.leak_tolerance);
  settings.footer = tol;
  const std::string html = conformance::report_html(report, plots, drawn, settings);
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

}  // namespace

int write_report(const CheckOptions& opts, const conformance::Report& report) {
  return write_folder(opts, report, {}, {}, nullptr, nullptr);
}

int write_face_report(const CheckOptions& opts, const conformance::FaceCheck& check,
                      const face::FaceModel& face, const drive::DriverSettings& driver) {
  std::vector<conformance::FapPlot> plots;
  for (const conformance::FapCurve& c : check.faps) {
    conformance::FapPlot p;
    p.fap = c.fap;
    p.unit = c.unit;
    p.applicable = c.applicable;
    p.reason = c.reason;
    p.pass = c.pass;
    for (const conformance::FapSample& s : c.samples) {
      conformance::PlotPoint q;
      q.value = s.value;
      q.expected = s.expected;
      q.measured = s.measured;
      q.pass = s.pass;
      q.folds = s.folds;
      q.folds_unguarded = s.folds_unguarded;
      p.points.push_back(q);
    }
    plots.push_back(std::move(p));
  }
  std::vector<Shot> shots;
  Shot neutral;
  neutral.picture.kind = "neutral";
  neutral.picture.label = "neutral";
  neutral.frame_key = "neutral";
  shots.push_back(neutral);
  for (const conformance::Pose& pose : check.poses) {
    Shot s;
    s.picture.kind = pose.kind;
    s.picture.label = pose.label;
    s.picture.fap = pose.fap;
    s.picture.number = pose.number;
    s.picture.value = pose.value;
    s.picture.pass = pose.pass;
    s.values = pose.values;
    s.frame_key = pose.kind == "fap" ? "fap" + std::to_string(pose.fap) : pose.label;
    shots.push_back(std::move(s));
  }
  return write_folder(opts, check.report, plots, std::move(shots), &face, &driver);
}

}  // namespace m4face::cli
