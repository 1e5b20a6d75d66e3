// Functional regions from feature points (docs/method.md §2): a fixed sequence of geometric
// tests in the face's own frame, scaled by the face's own distances, so the same rules fit
// any face. See regions.h for the rules in order.
#include "m4face/face/regions.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>
#include <string>
#include <utility>
#include <vector>

#include "m4face/face/geometry.h"

namespace m4face::face {
namespace {

using P = fapu::Point3;

constexpr std::array<std::string_view, 36> kRequired = {
    "2.1", "2.2", "2.3", "2.4", "2.5",  "2.6",  "2.7",  "2.8",  "2.9",  "2.13", "2.14", "3.5",
    "3.6", "3.7", "3.8", "3.9", "3.10", "3.11", "3.12", "3.13", "3.14", "4.1",  "4.2",  "4.3",
    "4.4", "4.5", "4.6", "8.3", "8.4",  "9.1",  "9.2",  "9.6",  "9.7",  "9.13", "9.14", "9.15"};
constexpr std::array<std::string_view, 10> kEarPoints = {"10.1", "10.2", "10.3", "10.4", "10.5",
                                                         "10.6", "10.7", "10.8", "10.9", "10.10"};

struct Eye {
  double cx, cy, a, top, bottom, zmin;
};
struct Ear {
  double x_in, y0, y1, z0, z1;  // x_in: |x| from which the ear starts
};

// Piecewise-linear y(x) through points sorted by x, constant beyond the ends.
double interp(const std::vector<std::pair<double, double>>& pts, double x) {
  if (x <= pts.front().first) return pts.front().second;
  for (size_t i = 1; i < pts.size(); ++i) {
    if (x <= pts[i].first) {
      const double t = (x - pts[i - 1].first) / std::max(pts[i].first - pts[i - 1].first, 1e-12);
      return pts[i - 1].second + t * (pts[i].second - pts[i - 1].second);
    }
  }
  return pts.back().second;
}

class Classifier {
 public:
  explicit Classifier(const FaceModel& f) : f_(f) {}

  std::string missing() const {
    for (std::string_view n : kRequired)
      if (!f_.feature_point(n)->present) return std::string(n);
    return {};
  }

  void prepare() {
    es_ = std::abs(p("3.5").x - p("3.6").x);
    eyes_[0] = eye("3.7", "3.11", "3.13", "3.9", "3.5", "4.1", "4.5");
    eyes_[1] = eye("3.12", "3.8", "3.14", "3.10", "3.6", "4.2", "4.6");
    has_ears_ = std::all_of(kEarPoints.begin(), kEarPoints.end(),
                            [&](std::string_view n) { return f_.feature_point(n)->present; });
    if (has_ears_) {
      ears_[0] = ear("10.1", "10.3", "10.5", "10.7", "10.9");
      ears_[1] = ear("10.2", "10.4", "10.6", "10.8", "10.10");
    }
    // Behind this depth is the back of the head: the ear-face contact points, else the jaw
    // corners, with a margin.
    z_back_ = std::min(p("2.13").z, p("2.14").z);
    if (has_ears_)
      for (const char* n : {"10.7", "10.8", "10.9", "10.10"}) z_back_ = std::min(z_back_, p(n).z);
    z_back_ -= 0.1 * es_;
    // The lip line: midway between the upper and lower inner contours.
    const auto mid = [&](const char* u, const char* l) {
      return std::pair{0.5 * (p(u).x + p(l).x), 0.5 * (p(u).y + p(l).y)};
    };
    lip_line_ = {mid("2.5", "2.5"), mid("2.7", "2.9"), mid("2.2", "2.3"), mid("2.6", "2.8"),
                 mid("2.4", "2.4")};
    std::sort(lip_line_.begin(), lip_line_.end());
    mouth_half_ = 0.5 * std::abs(p("8.3").x - p("8.4").x);
    mns_ = std::abs(p("9.15").y - p("2.2").y);
    nose_top_ = 0.5 * (p("9.6").y + p("9.7").y);
    nose_mid_ = 0.5 * (p("9.13").y + p("9.14").y);
    nose_nostril_ = 0.5 * (p("9.1").y + p("9.2").y);
    nose_bottom_ = p("9.15").y - 0.15 * mns_;
    nose_w_top_ = 0.65 * std::abs(p("9.6").x - p("9.7").x);
    nose_w_mid_ = 0.65 * std::abs(p("9.13").x - p("9.14").x);
    nose_w_bottom_ = 0.62 * std::abs(p("9.1").x - p("9.2").x);
    nose_zmin_ = p("9.15").z - 0.6 * mns_;
    forehead_low_ = 0.5 * (eyes_[0].top + eyes_[1].top);
    inner_eye_x_ = std::min(std::abs(p("3.11").x), std::abs(p("3.8").x));
    const FeaturePoint* hair = f_.feature_point("11.1");
    const FeaturePoint* top = f_.feature_point("11.4");
    forehead_high_ = hair->present && top->present
                         ? hair->position.y + 0.25 * (top->position.y - hair->position.y)
                         : std::numeric_limits<double>::max();
    chin_ = p("2.1");
    jaw_[0] = p("2.13");
    jaw_[1] = p("2.14");
  }

  Region classify(uint32_t v) const {
    const Part& part = f_.parts[f_.vertex_part[v]];
    switch (part.kind) {
      case PartKind::kEyeLeft:
        return Region::kEyeballLeft;
      case PartKind::kEyeRight:
        return Region::kEyeballRight;
      case PartKind::kTeethUpper:
        return Region::kTeethUpper;
      case PartKind::kTeethLower:
        return Region::kTeethLower;
      case PartKind::kTongue:
        return Region::kTongue;
      case PartKind::kSkin:
      case PartKind::kOther:
        break;
    }
    const P q{f_.positions[3 * v], f_.positions[3 * v + 1], f_.positions[3 * v + 2]};
    const int side = q.x >= 0 ? 0 : 1;  // 0: the face's left (+x)
    if (has_ears_) {
      const Ear& e = ears_[side];
      if (std::abs(q.x) > e.x_in && q.y > e.y0 && q.y < e.y1 && q.z > e.z0 && q.z < e.z1)
        return Region::kEars;
    }
    if (q.z < z_back_ || below_neck_line(q)) return Region::kRemainder;
    for (int s = 0; s < 2; ++s) {
      const Eye& e = eyes_[s];
      const double ry = q.y > e.cy ? e.top - e.cy : e.cy - e.bottom;
      const double u = (q.x - e.cx) / e.a, w = (q.y - e.cy) / ry;
      if (q.z > e.zmin && u * u + w * w <= 1)
        return s == 0 ? Region::kEyelidLeft : Region::kEyelidRight;
    }
    if (in_nose(q)) return Region::kNose;
    const double lip_y = interp(lip_line_, q.x);
    if (q.y >= lip_y) {
      if (std::abs(q.x) < 1.25 * mouth_half_ && q.y < p("9.15").y + 0.1 * mns_)
        return Region::kUpperMouth;
    } else if (q.y < jaw_line(q.x, lip_y)) {
      return Region::kLowerMouth;
    }
    // Above the eyelids, and between the eyes above the nose, is forehead (up to the hair).
    if (q.y > forehead_low_ || (std::abs(q.x) < inner_eye_x_ && q.y > nose_top_))
      return q.y < forehead_high_ ? Region::kForehead : Region::kRemainder;
    return side == 0 ? Region::kCheekLeft : Region::kCheekRight;
  }

 private:
  const P& p(std::string_view name) const { return f_.feature_point(name)->position; }

  Eye eye(const char* outer, const char* inner, const char* upper, const char* lower,
          const char* pupil, const char* brow_in, const char* brow_out) const {
    Eye e{};
    e.cx = 0.5 * (p(outer).x + p(inner).x);
    const double hw = 0.5 * std::abs(p(outer).x - p(inner).x);
    e.a = 1.25 * hw;
    e.cy = 0.5 * (p(outer).y + p(inner).y);
    const double brow_low = std::min(p(brow_in).y, p(brow_out).y);
    const double lid_top = std::max(p(upper).y, e.cy + 0.2 * hw);
    e.top = lid_top + 0.3 * std::max(brow_low - lid_top, 0.0);
    e.bottom = std::min(p(lower).y, e.cy - 0.2 * hw) - 0.25 * hw;
    e.zmin = p(pupil).z - 2.5 * hw;
    return e;
  }

  Ear ear(const char* top, const char* back, const char* lobe, const char* low_contact,
          const char* up_contact) const {
    const double m = 0.1 * es_;
    Ear e{};
    e.x_in = std::min(std::abs(p(low_contact).x), std::abs(p(up_contact).x)) - 0.3 * m;
    e.y0 = p(lobe).y - m;
    e.y1 = p(top).y + m;
    e.z0 = p(back).z - m;
    e.z1 = std::max(p(low_contact).z, p(up_contact).z) + m;
    return e;
  }

  bool in_nose(const P& q) const {
    if (q.y > nose_top_ || q.y < nose_bottom_ || q.z < nose_zmin_) return false;
    double w = nose_w_bottom_;
    if (q.y > nose_mid_) {
      w = nose_w_top_ +
          (nose_w_mid_ - nose_w_top_) * (nose_top_ - q.y) / std::max(nose_top_ - nose_mid_, 1e-9);
    } else if (q.y > nose_nostril_) {
      w = nose_w_mid_ + (nose_w_bottom_ - nose_w_mid_) * (nose_mid_ - q.y) /
                            std::max(nose_mid_ - nose_nostril_, 1e-9);
    }
    return std::abs(q.x) < w;
  }

  // The cheek/jaw border below the mouth corners: from 1.25 x the mouth corner at the lip
  // line to the jaw corner; a vertex below it belongs to the jaw (lower mouth).
  double jaw_line(double x, double lip_y) const {
    const double x0 = 1.25 * mouth_half_;
    const P& jc = x >= 0 ? jaw_[0] : jaw_[1];
    const double ax = std::abs(x), jx = std::max(std::abs(jc.x), x0 + 1e-9);
    if (ax <= x0) return lip_y;
    const double t = std::min((ax - x0) / (jx - x0), 1.0);
    return lip_y + t * (jc.y - lip_y);
  }

  // The neck: below the line from the chin bottom 2.1 back to the jaw corners (side view),
  // with a margin of 2 MNS: the lower mouth takes the skin under the chin, so that a jaw
  // opened to its range limit (about 1 MNS at the chin) has room to stretch it without
  // folding it against the still neck.
  bool below_neck_line(const P& q) const {
    const P& jc = q.x >= 0 ? jaw_[0] : jaw_[1];
    const double margin = 2.0 * mns_;
    double y_line = chin_.y;
    if (q.z < chin_.z) {
      const double t = std::clamp((chin_.z - q.z) / std::max(chin_.z - jc.z, 1e-9), 0.0, 1.0);
      y_line = chin_.y + t * (jc.y - chin_.y);
    }
    return q.y < y_line - margin;
  }

  const FaceModel& f_;
  double es_ = 0, mouth_half_ = 0, mns_ = 0, z_back_ = 0;
  std::array<Eye, 2> eyes_{};
  std::array<Ear, 2> ears_{};
  bool has_ears_ = false;
  std::vector<std::pair<double, double>> lip_line_;
  double nose_top_ = 0, nose_mid_ = 0, nose_nostril_ = 0, nose_bottom_ = 0;
  double nose_w_top_ = 0, nose_w_mid_ = 0, nose_w_bottom_ = 0, nose_zmin_ = 0;
  double forehead_low_ = 0, forehead_high_ = 0, inner_eye_x_ = 0;
  P chin_;
  std::array<P, 2> jaw_{};
};

// The mouth's vertices, split between the lips along the mesh rather than by height:
// where the lips touch, the upper lip's innermost row can lie below the lower lip's
// (closed-mouth meshes), and a vertex is on the lip whose feature points it is
// geodesically nearer, walking only through mouth vertices. The two lips join only at
// the corners and through the mouth's inside, so the walk from the other lip is long.
// Vertices that no walk reaches keep their label.
constexpr double kCornerRadius = 0.12;  // x the mouth's width (8.3 to 8.4)

void split_lips_along_mesh(const FaceModel& f, std::vector<Region>& regions) {
  const auto is_mouth = [&](uint32_t v) {
    return regions[v] == Region::kUpperMouth || regions[v] == Region::kLowerMouth;
  };
  const size_t nv = f.vertex_count();
  Topology scratch;
  const Topology& topo = current_topology(f, scratch);
  constexpr std::array<std::string_view, 8> kUpper = {"2.2", "2.6", "2.7", "8.1",
                                                      "8.5", "8.6", "8.9", "8.10"};
  constexpr std::array<std::string_view, 6> kLower = {"2.3", "2.8", "2.9", "8.2", "8.7", "8.8"};
  std::vector<double> dist(nv, std::numeric_limits<double>::infinity());
  std::vector<uint8_t> lip(nv, 0);  // 1 upper, 2 lower
  using Item = std::pair<double, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  const auto seed = [&](std::string_view name, uint8_t which) {
    const FeaturePoint* fp = f.feature_point(name);
    if (!fp || !fp->present || fp->vertex < 0 || static_cast<size_t>(fp->vertex) >= nv) return;
    const auto v = static_cast<uint32_t>(fp->vertex);
    if (!is_mouth(v)) return;
    dist[v] = 0;
    lip[v] = which;
    queue.push({0.0, v});
  };
  for (std::string_view n : kUpper) seed(n, 1);
  for (std::string_view n : kLower) seed(n, 2);
  const auto at = [&](uint32_t v) {
    return std::array<double, 3>{f.positions[3 * v], f.positions[3 * v + 1],
                                 f.positions[3 * v + 2]};
  };
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    const auto a = at(v);
    for (const uint32_t w : topo.one_ring(v)) {
      if (!is_mouth(w)) continue;
      const auto b = at(w);
      const double nd = d + std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
      if (nd < dist[w]) {
        dist[w] = nd;
        lip[w] = lip[v];
        queue.push({nd, w});
      }
    }
  }
  // The corners (commissures) belong to the upper lip with the skin around them, so
  // that their sub-millimetre triangles move as one.
  std::vector<std::array<double, 3>> corners;
  for (std::string_view n : {"2.4", "2.5", "8.3", "8.4"}) {
    const FeaturePoint* fp = f.feature_point(n);
    if (fp && fp->present) corners.push_back({fp->position.x, fp->position.y, fp->position.z});
  }
  const FeaturePoint* l = f.feature_point("8.3");
  const FeaturePoint* r = f.feature_point("8.4");
  const double radius = l && r && l->present && r->present
                            ? kCornerRadius * std::abs(l->position.x - r->position.x)
                            : 0;
  for (size_t v = 0; v < nv; ++v) {
    if (lip[v] == 1) regions[v] = Region::kUpperMouth;
    if (lip[v] == 2) regions[v] = Region::kLowerMouth;
    if (lip[v] == 0) continue;
    const auto a = at(static_cast<uint32_t>(v));
    for (const auto& c : corners) {
      if (std::hypot(a[0] - c[0], a[1] - c[1], a[2] - c[2]) < radius)
        regions[v] = Region::kUpperMouth;
    }
  }
  // Overlapping rows (issue 15). Where closed lips touch, inside the mouth and at the
  // commissures, the upper lip's innermost rows can lie below the lower lip's, and a
  // triangle joining an upper-lip vertex to a lower-lip vertex above it turns over as soon
  // as the lower lip drops (open_jaw, shift_jaw, a lower-lip FAP) or the upper lip rises by
  // more than the overlap: on the default head 2.4 mm at the corners, so that open_jaw 573
  // (VREng's widest frame) folded them. The rule: no upper-lip vertex lies below a lower-lip
  // vertex it shares a triangle with; such a vertex goes to the lower lip, repeated until
  // none does. It moves on with the lower lip it lies under; the upper lip's feature
  // points and the corners stay. The lower lip takes the corners as passive points, so the
  // moved vertices still follow a corner FAP near the corner.
  std::vector<uint8_t> keep(nv, 0);
  for (std::string_view n : kUpper) {
    const FeaturePoint* fp = f.feature_point(n);
    if (fp && fp->present && fp->vertex >= 0 && static_cast<size_t>(fp->vertex) < nv)
      keep[static_cast<size_t>(fp->vertex)] = 1;
  }
  for (std::string_view n : {"2.4", "2.5", "8.3", "8.4"}) {
    const FeaturePoint* fp = f.feature_point(n);
    if (fp && fp->present && fp->vertex >= 0 && static_cast<size_t>(fp->vertex) < nv)
      keep[static_cast<size_t>(fp->vertex)] = 1;
  }
  // Inside the mouth only: behind the commissures (the rows on the lips' faces stay).
  double inside_z = std::numeric_limits<double>::infinity();
  for (const auto& c : corners) inside_z = std::min(inside_z, c[2]);
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t v = 0; v < nv; ++v) {
      if (regions[v] != Region::kUpperMouth || keep[v] || f.positions[3 * v + 2] >= inside_z)
        continue;
      const float y = f.positions[3 * v + 1];
      for (const uint32_t w : topo.one_ring(v)) {
        if (regions[w] == Region::kLowerMouth && f.positions[3 * w + 1] > y) {
          regions[v] = Region::kLowerMouth;
          changed = true;
          break;
        }
      }
    }
  }
}

}  // namespace

std::optional<Region> region_from_name(std::string_view name) {
  for (int i = 0; i < kNumRegions; ++i)
    if (region_name(static_cast<Region>(i)) == name) return static_cast<Region>(i);
  return std::nullopt;
}

std::span<const std::string_view> region_feature_points() {
  return kRequired;
}

Status compute_regions(FaceModel& face, std::span<const RegionOverride> overrides) {
  Classifier c(face);
  if (std::string m = c.missing(); !m.empty()) {
    Location where{face.source, -1, -1, -1, m};
    return make_error(ErrorKind::kMissing,
                      "feature point " + m + " is missing; the functional regions need it", where);
  }
  const size_t nv = face.vertex_count();
  for (const RegionOverride& o : overrides) {
    if (o.vertex >= nv || o.region == Region::kCount)
      return make_error(ErrorKind::kOutOfRange,
                        "region override for vertex " + std::to_string(o.vertex) +
                            " is out of range (the face has " + std::to_string(nv) + " vertices)",
                        Location{face.source, -1, -1, -1, "regions"});
  }
  c.prepare();
  std::vector<Region> regions(nv);
  for (size_t v = 0; v < nv; ++v) regions[v] = c.classify(static_cast<uint32_t>(v));
  split_lips_along_mesh(face, regions);
  for (const RegionOverride& o : overrides) regions[o.vertex] = o.region;
  face.vertex_region = std::move(regions);
  return {};
}

}  // namespace m4face::face
