// The control-point design (docs/method.md §5), computed from the feature points and regions
// of any face. The rules are the tables at the top of this file; the result is data.
#include "m4face/deform/control_points.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

#include "design_internal.h"
#include "geometry.h"
#include "m4face/face/geometry.h"
#include "m4face/fapu/tables.h"

namespace m4face::deform {
namespace {

using face::Region;

// Feature points that become control points of the region their vertex lies in.
struct FeaturePointRule {
  std::string_view fp;
  CpRole role;
};
constexpr FeaturePointRule kFeaturePointRules[] = {
    // Jaw and chin: 2.1 (open/thrust/shift_jaw), 2.10 (depress_chin); 2.11-2.14 ride the jaw.
    {"2.1", CpRole::kActive},
    {"2.10", CpRole::kActive},
    {"2.11", CpRole::kActive},
    {"2.12", CpRole::kActive},
    {"2.13", CpRole::kActive},
    {"2.14", CpRole::kActive},
    // Inner lip keys.
    {"2.2", CpRole::kActive},
    {"2.3", CpRole::kActive},
    {"2.4", CpRole::kActive},
    {"2.5", CpRole::kActive},
    {"2.6", CpRole::kActive},
    {"2.7", CpRole::kActive},
    {"2.8", CpRole::kActive},
    {"2.9", CpRole::kActive},
    // Eyelids: 3.1-3.4 (close_*_eyelid); outer lid centres ride the lid rotation; the eye
    // corners stay.
    {"3.1", CpRole::kActive},
    {"3.2", CpRole::kActive},
    {"3.3", CpRole::kActive},
    {"3.4", CpRole::kActive},
    {"3.9", CpRole::kActive},
    {"3.10", CpRole::kActive},
    {"3.13", CpRole::kActive},
    {"3.14", CpRole::kActive},
    {"3.7", CpRole::kBorder},
    {"3.8", CpRole::kBorder},
    {"3.11", CpRole::kBorder},
    {"3.12", CpRole::kBorder},
    // Eyebrows, cheeks, tongue.
    {"4.1", CpRole::kActive},
    {"4.2", CpRole::kActive},
    {"4.3", CpRole::kActive},
    {"4.4", CpRole::kActive},
    {"4.5", CpRole::kActive},
    {"4.6", CpRole::kActive},
    {"5.1", CpRole::kActive},
    {"5.2", CpRole::kActive},
    {"5.3", CpRole::kActive},
    {"5.4", CpRole::kActive},
    {"6.1", CpRole::kActive},
    {"6.2", CpRole::kActive},
    {"6.3", CpRole::kActive},
    {"6.4", CpRole::kActive},
    // Outer lip keys.
    {"8.1", CpRole::kActive},
    {"8.2", CpRole::kActive},
    {"8.3", CpRole::kActive},
    {"8.4", CpRole::kActive},
    {"8.5", CpRole::kActive},
    {"8.6", CpRole::kActive},
    {"8.7", CpRole::kActive},
    {"8.8", CpRole::kActive},
    // Nose, ears, hairline.
    {"9.1", CpRole::kActive},
    {"9.2", CpRole::kActive},
    {"9.3", CpRole::kActive},
    {"10.1", CpRole::kActive},
    {"10.2", CpRole::kActive},
    {"10.3", CpRole::kActive},
    {"10.4", CpRole::kActive},
    {"10.7", CpRole::kBorder},
    {"10.8", CpRole::kBorder},
    {"10.9", CpRole::kBorder},
    {"10.10", CpRole::kBorder},
    {"11.1", CpRole::kBorder},
    {"11.2", CpRole::kBorder},
    {"11.3", CpRole::kBorder},
};

// Lip lines, right corner to left corner: five keys each. `fixed` names feature points
// that are the dependent point of a segment (the Cupid's bow), "" for a generated point.
struct LipLine {
  std::string_view name;
  std::array<std::string_view, 5> keys;
  std::array<std::string_view, 4> fixed;
};
constexpr LipLine kLipLines[] = {
    {"inner_upper", {"2.5", "2.7", "2.2", "2.6", "2.4"}, {"", "", "", ""}},
    {"inner_lower", {"2.5", "2.9", "2.3", "2.8", "2.4"}, {"", "", "", ""}},
    {"outer_upper", {"8.4", "8.6", "8.1", "8.5", "8.3"}, {"", "8.9", "8.10", ""}},
    {"outer_lower", {"8.4", "8.8", "8.2", "8.7", "8.3"}, {"", "", "", ""}},
};

// Brow lines, inner to outer: three keys each (inner 4.1/4.2, middle 4.3/4.4, outer
// 4.5/4.6).
constexpr std::array<std::array<std::string_view, 3>, 2> kBrowLines = {{
    {"4.1", "4.3", "4.5"},
    {"4.2", "4.4", "4.6"},
}};

// Lid margins: the corners and the centre of each lid.
struct LidRule {
  std::string_view name;
  std::string_view corner_a, centre, corner_b;
};
constexpr LidRule kLidRules[] = {
    {"lid.upper_left", "3.7", "3.1", "3.11"},
    {"lid.lower_left", "3.7", "3.3", "3.11"},
    {"lid.upper_right", "3.8", "3.2", "3.12"},
    {"lid.lower_right", "3.8", "3.4", "3.12"},
};

// Passive (intercrossed) points at lerp(a, b, t): driven by the region of a's vertex, they
// control the region of b's vertex. Indirect points stay at the chord point (inside the
// skin, for smoothness); direct ones snap to the nearest free vertex of the driven region.
struct PassiveRule {
  std::string_view name;
  std::string_view a, b;
  double t;
  bool indirect;
};
constexpr PassiveRule kPassiveRules[] = {
    {"passive.cheek_left.lip", "8.3", "5.1", 0.35, true},
    {"passive.cheek_right.lip", "8.4", "5.2", 0.35, true},
    {"passive.cheek_left.chin", "2.11", "5.1", 0.35, true},
    {"passive.cheek_right.chin", "2.12", "5.2", 0.35, true},
    {"passive.eyelid_left.brow", "4.3", "3.13", 0.6, false},
    {"passive.eyelid_right.brow", "4.4", "3.14", 0.6, false},
    {"passive.eyelid_left.cheek", "5.3", "3.9", 0.6, false},
    {"passive.eyelid_right.cheek", "5.4", "3.10", 0.6, false},
    {"passive.nose.lip", "8.1", "9.15", 0.6, false},
    // The lip corners belong to the upper lip; the lower lip takes them as passive points
    // on the corner itself, so that at the corners the two lips move together (a jaw
    // shift or a lower-lip FAP no longer tears the corner's sub-millimetre triangles, and
    // a corner FAP carries the lower lip's corner along).
    {"passive.lower_mouth.inner_corner_left", "2.4", "2.8", 0.0, true},
    {"passive.lower_mouth.inner_corner_right", "2.5", "2.9", 0.0, true},
    {"passive.lower_mouth.outer_corner_left", "8.3", "8.7", 0.0, true},
    {"passive.lower_mouth.outer_corner_right", "8.4", "8.8", 0.0, true},
};

constexpr double kPassiveWeight = 0.75;
constexpr double kCrossingReach = 0.25;  // x MNS0: see add_border_crossings and add_seams
constexpr double kSeamSpacing = 0.08;    // x MNS0: see add_seams
constexpr int kMaxBorderPointsPerRegion = 48;
// x the travel of a FAP at the limit of its range: see Sweep. 0.5 keeps the skin free to
// follow to half the range (FAPs 37-40 fold-free at a quarter on the default and
// procedural heads); 0.375 does as well at a quarter, 0.3 leaves the procedural brows
// folding there, and the larger the sweep, the more seams it clears that hold skin for
// other FAPs (stretch_*_nose, 9.1 next to 5.1's sweep, folds 6 triangles at half on the
// default head with 0.5, 3 with 0.375, none before the rule).
constexpr double kSweepReach = 0.5;

Vec3 vertex_position(const face::FaceModel& f, size_t v) {
  return {f.positions[3 * v], f.positions[3 * v + 1], f.positions[3 * v + 2]};
}

class Designer {
 public:
  explicit Designer(const face::FaceModel& f)
      : f_(f), topo_(face::current_topology(f, topo_scratch_)), used_(f.vertex_count(), 0) {
    for (size_t v = 0; v < f.vertex_count(); ++v) {
      by_region_[static_cast<size_t>(f.vertex_region[v])].push_back(static_cast<uint32_t>(v));
    }
  }

  ControlPointDesign run() {
    add_feature_points();
    add_lip_lines();
    add_lid_margins();
    add_passive_points();
    add_border_crossings();
    add_sweeps();
    add_brow_lines();  // after the sweeps: none of its points in one
    add_seams();
    for (int r = 0; r < face::kNumRegions; ++r) add_border_points(static_cast<Region>(r));
    return std::move(d_);
  }

 private:
  // The feature point's vertex and region, when it is a vertex of a DFFD region.
  std::optional<std::pair<int32_t, Region>> fp_vertex(std::string_view name) const {
    const auto idx = fapu::feature_point_index(name);
    if (!idx) return std::nullopt;
    const face::FeaturePoint& fp = f_.feature_points[static_cast<size_t>(*idx)];
    if (!fp.present || fp.vertex < 0 || static_cast<size_t>(fp.vertex) >= f_.vertex_count()) {
      return std::nullopt;
    }
    const Region r = f_.vertex_region[static_cast<size_t>(fp.vertex)];
    if (!is_dffd_region(r)) return std::nullopt;
    return std::make_pair(fp.vertex, r);
  }

  int add(ControlPoint cp) {
    if (cp.vertex >= 0) used_[static_cast<size_t>(cp.vertex)] = 1;
    d_.points.push_back(std::move(cp));
    return static_cast<int>(d_.points.size()) - 1;
  }

  void add_feature_points() {
    for (const FeaturePointRule& rule : kFeaturePointRules) {
      const auto fv = fp_vertex(rule.fp);
      if (!fv) continue;
      ControlPoint cp;
      cp.name = std::string(rule.fp);
      cp.region = fv->second;
      cp.role = rule.role;
      cp.vertex = fv->first;
      cp.position = vertex_position(f_, static_cast<size_t>(fv->first));
      cp.feature_point = *fapu::feature_point_index(rule.fp);
      add(std::move(cp));
    }
  }

  // Rule (issue 15, still points ahead of a moving one): a point that never moves under a
  // FAP, lying ahead of the feature point the FAP translates, closer along the FAP's axis
  // than the point travels, is passed by it: the skin between them folds (FAPs 37-40:
  // squeeze_*_eyebrow and puff_*_cheek move 4.1/4.2 and 5.1/5.2 by 0.22 ES0 at a quarter
  // of their range, and seam and border points sat 0.1-0.15 ES0 ahead; the folded area
  // was the same however finely the skin was cut). Skin between a point moving by T along
  // u and a still point at offset d compresses along u by about T (d.u) / |d|^2, and folds
  // when that reaches 1. So no seam or border point of a region is placed where
  // |d|^2 < T |d.u| for any FAP translating one of the region's feature points, with T =
  // kSweepReach x the FAP's travel at the limit of its range (the standard's default
  // range, fapu::FapInfo::i_max x FAPU): inside the two balls of diameter T that touch the
  // feature point along the axis (one ball, ahead, for a unidirectional FAP). Beside the
  // point (d.u = 0) the skin only shears and points stay. Feature points themselves (the
  // eye corners, the hairline, other FAPs' points) are not moved by this rule. Nor are the
  // points around a feature point that sits on its region's border (it has a border
  // crossing, add_border_crossings): the other region's seams there are what keep the two
  // skins together, and clearing its own would move the fold onto the border (tried:
  // stretch_l_nose, 9.1 in the cheek next to the nose, then folded 2 triangles at 1/8).
  struct Sweep {
    Region region;
    Vec3 at;    // the feature point's neutral position
    Vec3 axis;  // the FAP's axis, positive direction
    double reach;
    bool both_ways;  // false for a unidirectional FAP: only ahead in the positive direction
  };
  void add_sweeps() {
    for (const fapu::FapInfo& info : fapu::fap_table()) {
      if (info.motion != fapu::Motion::kTranslate || info.feature_point.empty()) continue;
      Vec3 axis{};
      switch (info.positive) {
        case fapu::Direction::kUp:
          axis = {0, 1, 0};
          break;
        case fapu::Direction::kDown:
          axis = {0, -1, 0};
          break;
        case fapu::Direction::kLeft:
          axis = {1, 0, 0};
          break;
        case fapu::Direction::kRight:
          axis = {-1, 0, 0};
          break;
        case fapu::Direction::kForward:
          axis = {0, 0, 1};
          break;
        default:
          continue;
      }
      const auto fv = fp_vertex(info.feature_point);
      if (!fv) continue;
      bool on_border = false;
      for (int r = 0; r < face::kNumRegions; ++r) {
        on_border |= d_.find("passive." + std::string(face::region_name(static_cast<Region>(r))) +
                             "." + std::string(info.feature_point)) >= 0;
      }
      if (on_border) continue;
      const double reach = kSweepReach * info.i_max * f_.fapus.get(info.unit);
      if (!(reach > 0)) continue;
      sweeps_.push_back({fv->second, vertex_position(f_, static_cast<size_t>(fv->first)), axis,
                         reach, !info.unidirectional});
    }
  }
  // True when a still point of `region` at p would lie in a sweep (see Sweep).
  bool swept(Region region, const Vec3& p) const {
    for (const Sweep& s : sweeps_) {
      if (s.region != region) continue;
      const Vec3 d = p - s.at;
      const double along = dot(d, s.axis);
      if (!s.both_ways && along <= 0) continue;
      if (dot(d, d) < s.reach * std::fabs(along)) return true;
    }
    return false;
  }

  // Nearest vertex of `region` to p that no control point uses yet (of a skin part when
  // `skin_only`), or -1.
  int32_t nearest_free_vertex(Region region, const Vec3& p, bool skin_only = false) const {
    int32_t best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (uint32_t v : by_region_[static_cast<size_t>(region)]) {
      if (used_[v]) continue;
      if (skin_only && f_.parts[f_.vertex_part[v]].kind != face::PartKind::kSkin) continue;
      const Vec3 q = vertex_position(f_, v);
      const double dd = dot(q - p, q - p);
      if (dd < best_d) {
        best_d = dd;
        best = static_cast<int32_t>(v);
      }
    }
    return best;
  }

  // The Catmull-Rom midpoint (t = 1/2) of the keys idx[1]-idx[2] of a line, idx[0] and
  // idx[3] their outer neighbours (repeated at the line's ends): its keys and weights into
  // cp (a key named twice takes both weights), and its position.
  Vec3 blend_keys(const std::array<int, 4>& idx, ControlPoint& cp) const {
    const std::array<double, 4> w = catmull_rom_weights(0.5);
    int slots = 0;
    Vec3 p{};
    for (size_t j = 0; j < 4; ++j) {
      p = p + w[j] * d_.points[static_cast<size_t>(idx[j])].position;
      int s = 0;
      while (s < slots && cp.bezier_keys[static_cast<size_t>(s)] != idx[j]) ++s;
      if (s == slots) {
        cp.bezier_keys[static_cast<size_t>(s)] = idx[j];
        ++slots;
      }
      cp.bezier_weights[static_cast<size_t>(s)] += w[j];
    }
    return p;
  }

  void add_lip_lines() {
    for (const LipLine& line : kLipLines) {
      std::array<int, 5> key{};
      int present = 0;
      for (size_t i = 0; i < 5; ++i) {
        key[i] = d_.find(line.keys[i]);
        if (key[i] >= 0 && d_.points[static_cast<size_t>(key[i])].role == CpRole::kActive) {
          ++present;
        } else {
          key[i] = -1;
        }
      }
      if (present < 5) continue;  // a partial lip line is left to the keys alone
      const Region region = d_.points[static_cast<size_t>(key[2])].region;
      for (int seg = 0; seg < 4; ++seg) {
        ControlPoint cp;
        cp.role = CpRole::kDependent;
        cp.region = region;
        const std::array<int, 4> idx = {
            key[static_cast<size_t>(std::max(seg - 1, 0))], key[static_cast<size_t>(seg)],
            key[static_cast<size_t>(seg + 1)], key[static_cast<size_t>(std::min(seg + 2, 4))]};
        const Vec3 p = blend_keys(idx, cp);
        const std::string_view fixed = line.fixed[static_cast<size_t>(seg)];
        const auto fv = fixed.empty() ? std::nullopt : fp_vertex(fixed);
        if (fv && fv->second == region && d_.find(fixed) < 0) {
          cp.name = std::string(fixed);
          cp.vertex = fv->first;
          cp.feature_point = *fapu::feature_point_index(fixed);
        } else {
          cp.name = "lip." + std::string(line.name) + "." + std::to_string(seg + 1);
          cp.vertex = nearest_free_vertex(region, p);
          if (cp.vertex < 0) continue;
        }
        cp.position = vertex_position(f_, static_cast<size_t>(cp.vertex));
        add(std::move(cp));
      }
    }
  }

  // Brow lines: between consecutive keys of each brow, one point at the midpoint of the
  // Catmull-Rom curve through the keys, moved by the same blend of the keys' motion and
  // snapped to the nearest free skin vertex of the keys' region (the forehead). Without
  // them the skin between two brow points took the field of the forehead's fixed border
  // points too: with the brows raised alike (surprise: 4.3 up 13.6 mm, 4.5 12.6 mm on the
  // default head) the brow between them rose 9.0 mm, a tail drooping under its own end.
  void add_brow_lines() {
    for (const auto& line : kBrowLines) {
      std::array<int, 3> key{};
      bool all = true;
      for (size_t i = 0; i < 3; ++i) {
        key[i] = d_.find(line[i]);
        all = all && key[i] >= 0 && d_.points[static_cast<size_t>(key[i])].role == CpRole::kActive;
      }
      if (!all) continue;
      const Region region = d_.points[static_cast<size_t>(key[1])].region;
      if (d_.points[static_cast<size_t>(key[0])].region != region ||
          d_.points[static_cast<size_t>(key[2])].region != region)
        continue;
      for (int seg = 0; seg < 2; ++seg) {
        ControlPoint cp;
        cp.role = CpRole::kDependent;
        cp.region = region;
        const std::array<int, 4> idx = {
            key[static_cast<size_t>(std::max(seg - 1, 0))], key[static_cast<size_t>(seg)],
            key[static_cast<size_t>(seg + 1)], key[static_cast<size_t>(std::min(seg + 2, 2))]};
        const Vec3 p = blend_keys(idx, cp);
        cp.name = "brow." + std::string(line[0]) + "." + std::to_string(seg + 1);
        cp.vertex = nearest_free_vertex(region, p, /*skin_only=*/true);
        if (cp.vertex < 0) continue;
        cp.position = vertex_position(f_, static_cast<size_t>(cp.vertex));
        // Not in the sweep of a FAP (add_sweeps): a point there follows the brow's keys by
        // a blend only, so the key that moves towards it (squeeze_*_eyebrow's 4.1/4.2 at its
        // lower limit) passes it and folds the skin between them (2 triangles at a quarter of
        // FAPs 37/38 on the procedural head).
        if (swept(region, cp.position)) continue;
        add(std::move(cp));
      }
    }
  }

  // Lid margins: between the eye corners and the lid centre (3.1-3.4), two more points
  // on each lid at t = 1/4 and 3/4 of the parabola through corner, centre, corner,
  // snapped to the nearest free vertex of the lid. They are active, so they take the
  // lid's rotation.
  void add_lid_margins() {
    for (const LidRule& lid : kLidRules) {
      const auto a = fp_vertex(lid.corner_a);
      const auto m = fp_vertex(lid.centre);
      const auto b = fp_vertex(lid.corner_b);
      if (!a || !m || !b || (m->second != Region::kEyelidLeft && m->second != Region::kEyelidRight))
        continue;
      const Vec3 pa = vertex_position(f_, static_cast<size_t>(a->first));
      const Vec3 pm = vertex_position(f_, static_cast<size_t>(m->first));
      const Vec3 pb = vertex_position(f_, static_cast<size_t>(b->first));
      const Vec3 ctrl = 2.0 * pm - 0.5 * (pa + pb);  // the parabola passes through pm at t = 1/2
      for (int i = 0; i < 2; ++i) {
        const double t = i == 0 ? 0.25 : 0.75;
        const Vec3 p = (1 - t) * (1 - t) * pa + 2 * t * (1 - t) * ctrl + t * t * pb;
        ControlPoint cp;
        cp.name = std::string(lid.name) + "." + std::to_string(i + 1);
        cp.region = m->second;
        cp.role = CpRole::kActive;
        cp.vertex = nearest_free_vertex(cp.region, p);
        if (cp.vertex < 0) continue;
        cp.position = vertex_position(f_, static_cast<size_t>(cp.vertex));
        add(std::move(cp));
      }
    }
  }

  void add_passive_points() {
    for (const PassiveRule& rule : kPassiveRules) {
      const auto a = fp_vertex(rule.a);
      const auto b = fp_vertex(rule.b);
      if (!a || !b || a->second == b->second) continue;
      const Vec3 pa = vertex_position(f_, static_cast<size_t>(a->first));
      const Vec3 pb = vertex_position(f_, static_cast<size_t>(b->first));
      ControlPoint cp;
      cp.name = std::string(rule.name);
      cp.region = b->second;
      cp.driver = a->second;
      cp.role = CpRole::kPassive;
      cp.weight = kPassiveWeight;
      const Vec3 p = pa + rule.t * (pb - pa);
      if (rule.indirect) {
        cp.position = p;
      } else {
        cp.vertex = nearest_free_vertex(cp.region, p);
        if (cp.vertex < 0) continue;
        cp.position = vertex_position(f_, static_cast<size_t>(cp.vertex));
      }
      add(std::move(cp));
    }
  }

  // A feature point that a FAP moves, lying within kCrossingReach x MNS0 of another
  // deformable region, would tear the skin at that border: the other region takes a
  // passive point on it (indirect, at the feature point), so its skin follows. Skipped
  // when the other region already drives this one (directly or through others: the
  // regions' order must stay a chain), never between the lips (they touch along their
  // whole length but move apart; their corners are joined above), and never into the
  // remainder, whose far skin (the back of the head, the neck) has no points to hold it.
  void add_border_crossings() {
    const double reach = kCrossingReach * f_.fapus.mns * 1024;
    if (!(reach > 0)) return;
    const size_t count = d_.points.size();
    for (size_t i = 0; i < count; ++i) {
      const ControlPoint fp = d_.points[i];
      if (fp.role != CpRole::kActive || fp.feature_point < 0 || fp.vertex < 0) continue;
      std::array<double, face::kNumRegions> nearest;
      nearest.fill(std::numeric_limits<double>::infinity());
      for (size_t v = 0; v < f_.vertex_count(); ++v) {
        const Region r = f_.vertex_region[v];
        if (r == fp.region || r == Region::kRemainder || !is_dffd_region(r)) continue;
        nearest[static_cast<size_t>(r)] =
            std::min(nearest[static_cast<size_t>(r)], norm(vertex_position(f_, v) - fp.position));
      }
      for (int r = 0; r < face::kNumRegions; ++r) {
        const auto other = static_cast<Region>(r);
        if (!(nearest[static_cast<size_t>(r)] < reach) || lip_pair(fp.region, other) ||
            drives(other, fp.region)) {
          continue;
        }
        ControlPoint cp;
        cp.name = "passive." + std::string(face::region_name(other)) + "." + fp.name;
        cp.region = other;
        cp.driver = fp.region;
        cp.role = CpRole::kPassive;
        cp.weight = kPassiveWeight;
        cp.position = fp.position;
        add(std::move(cp));
      }
    }
  }

  // Where region a drives region b (b has a passive point that a moves), every vertex of
  // b on a triangle shared with a becomes a passive point of b driven by a: b's edge
  // then moves with a's field and the skin stays whole across the border, however the
  // two regions' own points move. The lips are left out (they touch along their whole
  // length and must part; only their corners are joined).
  void add_seams() {
    std::array<std::array<bool, face::kNumRegions>, face::kNumRegions> drives_directly{};
    for (const ControlPoint& cp : d_.points) {
      if (cp.role == CpRole::kPassive && cp.driver != Region::kCount &&
          !lip_pair(cp.driver, cp.region)) {
        drives_directly[static_cast<size_t>(cp.driver)][static_cast<size_t>(cp.region)] = true;
      }
    }
    // The driver of a vertex: the region of the first corner, in triangle order, of its
    // first triangle that holds one.
    std::vector<int8_t> driver_of(f_.vertex_count(), -1);
    for (uint32_t v = 0; v < f_.vertex_count(); ++v) {
      const Region b = f_.vertex_region[v];
      for (const uint32_t c : topo_.vertex_corners(v)) {
        const uint32_t* tri = &f_.triangles[c - c % 3];
        for (int j = 0; j < 3 && driver_of[v] < 0; ++j) {
          const Region a = f_.vertex_region[tri[j]];
          if (a != b && drives_directly[static_cast<size_t>(a)][static_cast<size_t>(b)])
            driver_of[v] = static_cast<int8_t>(a);
        }
        if (driver_of[v] >= 0) break;
      }
    }
    // Not next to a feature point of b's own that a FAP moves: pinned there, the seam
    // would fold the skin between them.
    const double reach = kCrossingReach * f_.fapus.mns * 1024;
    const auto near_own_point = [&](size_t v) {
      for (const ControlPoint& cp : d_.points) {
        if (cp.role == CpRole::kActive && cp.feature_point >= 0 &&
            cp.region == f_.vertex_region[v] &&
            norm(cp.position - vertex_position(f_, v)) < reach) {
          return true;
        }
      }
      return false;
    };
    // At most one seam point per kSeamSpacing x MNS0 along the border, so that a finely
    // tessellated face does not multiply them.
    const double spacing = kSeamSpacing * f_.fapus.mns * 1024;
    std::vector<Vec3> chosen;
    const auto crowded = [&](size_t v) {
      const Vec3 p = vertex_position(f_, v);
      for (const Vec3& q : chosen) {
        if (norm(p - q) < spacing) return true;
      }
      return false;
    };
    std::array<int, face::kNumRegions> count{};
    for (size_t v = 0; v < f_.vertex_count(); ++v) {
      if (driver_of[v] < 0 || used_[v] || near_own_point(v) || crowded(v) ||
          swept(f_.vertex_region[v], vertex_position(f_, v))) {
        continue;
      }
      chosen.push_back(vertex_position(f_, v));
      const auto a = static_cast<Region>(driver_of[v]);
      ControlPoint cp;
      cp.region = f_.vertex_region[v];
      cp.name = "seam." + std::string(face::region_name(cp.region)) + "." +
                std::string(face::region_name(a)) + "." +
                std::to_string(++count[static_cast<size_t>(a)]);
      cp.driver = a;
      cp.role = CpRole::kPassive;
      cp.weight = kPassiveWeight;
      cp.vertex = static_cast<int32_t>(v);
      cp.position = vertex_position(f_, v);
      add(std::move(cp));
    }
  }

  // True when region `a` moves region `b` through passive points, directly or not.
  bool drives(Region a, Region b) const {
    std::array<bool, face::kNumRegions> reached{};
    reached[static_cast<size_t>(a)] = true;
    for (bool grew = true; grew;) {
      grew = false;
      for (const ControlPoint& cp : d_.points) {
        if (cp.role != CpRole::kPassive || cp.driver == Region::kCount) continue;
        if (reached[static_cast<size_t>(cp.driver)] && !reached[static_cast<size_t>(cp.region)]) {
          reached[static_cast<size_t>(cp.region)] = true;
          grew = true;
        }
      }
    }
    return a == b || reached[static_cast<size_t>(b)];
  }

  void add_border_points(Region region) {
    const auto& verts = by_region_[static_cast<size_t>(region)];
    if (!is_dffd_region(region) || verts.empty()) return;
    std::vector<Vec3> moving;
    for (const ControlPoint& cp : d_.points) {
      if (cp.region == region && cp.role != CpRole::kBorder) moving.push_back(cp.position);
    }
    if (moving.empty()) return;  // a region that never moves needs no border
    // Border vertices: on a triangle shared with another deformable region, except across
    // the lip line (the two lips move together at the corners). Bit 2: one of them is the
    // remainder's.
    std::vector<uint8_t> border(f_.vertex_count(), 0);
    for (uint32_t v : verts) {
      for (const uint32_t w : topo_.one_ring(v)) {
        const Region rw = f_.vertex_region[w];
        if (rw != region && is_dffd_region(rw) && !lip_pair(region, rw) && !linked(region, rw)) {
          border[v] |= rw == Region::kRemainder ? 2 : 1;
        }
      }
    }
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (uint32_t v : verts) {
      const Vec3 p = vertex_position(f_, v);
      for (int k = 0; k < 3; ++k) {
        lo[static_cast<size_t>(k)] =
            std::min(lo[static_cast<size_t>(k)], p[static_cast<size_t>(k)]);
        hi[static_cast<size_t>(k)] =
            std::max(hi[static_cast<size_t>(k)], p[static_cast<size_t>(k)]);
      }
    }
    const double spacing = norm(hi - lo) / 12;
    // Distance of every candidate to the nearest moving or already chosen point.
    std::vector<uint32_t> cand;
    std::vector<double> dist;
    for (uint32_t v : verts) {
      if (!border[v] || used_[v]) continue;
      const Vec3 p = vertex_position(f_, v);
      // Kept where the skin across is the remainder's (the skull, the neck): it has no
      // points to follow, so a cleared border would fold there instead.
      if (!(border[v] & 2) && swept(region, p)) continue;
      double dmin = std::numeric_limits<double>::infinity();
      for (const Vec3& m : moving) dmin = std::min(dmin, norm(p - m));
      cand.push_back(v);
      dist.push_back(dmin);
    }
    int sampled = 0;
    while (sampled < kMaxBorderPointsPerRegion && !cand.empty()) {
      const size_t best =
          static_cast<size_t>(std::max_element(dist.begin(), dist.end()) - dist.begin());
      if (!(dist[best] >= spacing / 2)) break;
      ControlPoint cp;
      cp.name =
          "border." + std::string(face::region_name(region)) + "." + std::to_string(sampled + 1);
      cp.region = region;
      cp.role = CpRole::kBorder;
      cp.vertex = static_cast<int32_t>(cand[best]);
      cp.position = vertex_position(f_, cand[best]);
      for (size_t i = 0; i < cand.size(); ++i) {
        dist[i] = std::min(dist[i], norm(vertex_position(f_, cand[i]) - cp.position));
      }
      add(std::move(cp));
      ++sampled;
    }
  }

  // Regions joined by a passive point: motion is meant to cross their border.
  bool linked(Region a, Region b) const {
    for (const ControlPoint& cp : d_.points) {
      if (cp.role == CpRole::kPassive &&
          ((cp.region == a && cp.driver == b) || (cp.region == b && cp.driver == a))) {
        return true;
      }
    }
    return false;
  }

  static bool lip_pair(Region a, Region b) {
    return (a == Region::kUpperMouth && b == Region::kLowerMouth) ||
           (a == Region::kLowerMouth && b == Region::kUpperMouth);
  }

  const face::FaceModel& f_;
  face::Topology topo_scratch_;  // when f_.topology is stale (face::current_topology)
  const face::Topology& topo_;
  std::vector<uint8_t> used_;
  std::array<std::vector<uint32_t>, face::kNumRegions> by_region_;
  std::vector<Sweep> sweeps_;
  ControlPointDesign d_;
};

std::optional<Region> parse_region(std::string_view s) {
  for (int r = 0; r < face::kNumRegions; ++r) {
    if (face::region_name(static_cast<Region>(r)) == s) return static_cast<Region>(r);
  }
  return std::nullopt;
}

Error override_error(ErrorKind kind, const std::string& name, std::string message) {
  Location where;
  where.item = name;
  return make_error(kind, "control_points override: " + std::move(message), std::move(where));
}

}  // namespace

std::array<double, 4> catmull_rom_weights(double t) {
  const double s = 1 - t;
  const double b0 = s * s * s, b1 = 3 * s * s * t, b2 = 3 * s * t * t, b3 = t * t * t;
  return {-b1 / 6, b0 + b1 + b2 / 6, b1 / 6 + b2 + b3, -b2 / 6};
}

bool is_dffd_region(face::Region r) {
  return r != Region::kEyeballLeft && r != Region::kEyeballRight && r != Region::kTeethUpper &&
         r != Region::kTeethLower && r != Region::kCount;
}

std::string_view role_name(CpRole r) {
  switch (r) {
    case CpRole::kActive:
      return "active";
    case CpRole::kDependent:
      return "dependent";
    case CpRole::kBorder:
      return "border";
    case CpRole::kPassive:
      return "passive";
  }
  return "unknown";
}

int ControlPointDesign::find(std::string_view name) const {
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int ControlPointDesign::find_active_feature_point(int fp) const {
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].feature_point == fp && points[i].role == CpRole::kActive)
      return static_cast<int>(i);
  }
  return -1;
}

Status apply_control_point_overrides(std::string_view json_text, const face::FaceModel& face,
                                     ControlPointDesign& design) {
  if (json_text.find_first_not_of(" \t\r\n") == std::string_view::npos) return {};
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    Location where;
    where.item = "control_points";
    where.bit = static_cast<int64_t>(e.byte) * 8;
    return make_error(ErrorKind::kSyntax, std::string("control_points override: ") + e.what(),
                      std::move(where));
  }
  if (!doc.is_array()) {
    return override_error(ErrorKind::kSyntax, "", "expected an array of items");
  }
  std::vector<uint8_t> removed;
  for (size_t n = 0; n < doc.size(); ++n) {
    const nlohmann::json& item = doc[n];
    const std::string where_n = "item " + std::to_string(n);
    if (!item.is_object()) return override_error(ErrorKind::kSyntax, where_n, "expected an object");
    const auto name_it = item.find("name");
    if (name_it == item.end() || !name_it->is_string() ||
        name_it->get_ref<const std::string&>().empty()) {
      return override_error(ErrorKind::kSyntax, where_n, "expected a non-empty string \"name\"");
    }
    const std::string name = name_it->get<std::string>();
    for (const auto& [key, value] : item.items()) {
      if (key != "name" && key != "remove" && key != "region" && key != "role" && key != "driver" &&
          key != "vertex" && key != "position" && key != "weight") {
        return override_error(ErrorKind::kSyntax, name, "unknown field \"" + key + "\"");
      }
      (void)value;
    }
    int idx = design.find(name);
    if (idx >= 0 && static_cast<size_t>(idx) < removed.size() && removed[static_cast<size_t>(idx)])
      idx = -1;
    if (const auto it = item.find("remove"); it != item.end()) {
      if (!it->is_boolean())
        return override_error(ErrorKind::kSyntax, name, "\"remove\" must be a boolean");
      if (it->get<bool>()) {
        if (idx < 0)
          return override_error(ErrorKind::kMissing, name, "no such control point to remove");
        removed.resize(design.points.size(), 0);
        removed[static_cast<size_t>(idx)] = 1;
        continue;
      }
    }
    ControlPoint cp;
    const bool is_new = idx < 0;
    if (!is_new) cp = design.points[static_cast<size_t>(idx)];
    cp.name = name;
    if (is_new && (!item.contains("region") || !item.contains("role"))) {
      return override_error(ErrorKind::kMissing, name, "a new point needs \"region\" and \"role\"");
    }
    if (const auto it = item.find("region"); it != item.end()) {
      const auto r = it->is_string() ? parse_region(it->get<std::string>()) : std::nullopt;
      if (!r || !is_dffd_region(*r)) {
        return override_error(ErrorKind::kInvalid, name,
                              "\"region\" must name a deformable region");
      }
      cp.region = *r;
    }
    if (const auto it = item.find("role"); it != item.end()) {
      const std::string role = it->is_string() ? it->get<std::string>() : "";
      if (role == "active")
        cp.role = CpRole::kActive;
      else if (role == "border")
        cp.role = CpRole::kBorder;
      else if (role == "passive")
        cp.role = CpRole::kPassive;
      else
        return override_error(ErrorKind::kInvalid, name,
                              "\"role\" must be active, border or passive");
    }
    if (const auto it = item.find("driver"); it != item.end()) {
      const auto r = it->is_string() ? parse_region(it->get<std::string>()) : std::nullopt;
      if (!r || !is_dffd_region(*r)) {
        return override_error(ErrorKind::kInvalid, name,
                              "\"driver\" must name a deformable region");
      }
      cp.driver = *r;
    }
    if (cp.role == CpRole::kPassive && (cp.driver == Region::kCount || cp.driver == cp.region)) {
      return override_error(ErrorKind::kInvalid, name,
                            "a passive point needs a \"driver\" other than its region");
    }
    if (cp.role != CpRole::kPassive) cp.driver = Region::kCount;
    if (const auto it = item.find("vertex"); it != item.end()) {
      if (!it->is_number_integer() || it->get<int64_t>() < -1 ||
          it->get<int64_t>() >= static_cast<int64_t>(face.vertex_count())) {
        return override_error(
            ErrorKind::kOutOfRange, name,
            "\"vertex\" must be -1 or below " + std::to_string(face.vertex_count()));
      }
      cp.vertex = static_cast<int32_t>(it->get<int64_t>());
      if (cp.vertex >= 0) cp.position = vertex_position(face, static_cast<size_t>(cp.vertex));
    }
    if (const auto it = item.find("position"); it != item.end()) {
      if (!it->is_array() || it->size() != 3) {
        return override_error(ErrorKind::kSyntax, name, "\"position\" must be [x, y, z]");
      }
      for (size_t k = 0; k < 3; ++k) {
        if (!(*it)[k].is_number() || !std::isfinite((*it)[k].get<double>())) {
          return override_error(ErrorKind::kInvalid, name, "\"position\" must hold finite numbers");
        }
        cp.position[k] = (*it)[k].get<double>();
      }
    } else if (is_new && !item.contains("vertex")) {
      return override_error(ErrorKind::kMissing, name,
                            "a new point needs \"vertex\" or \"position\"");
    }
    if (const auto it = item.find("weight"); it != item.end()) {
      if (!it->is_number() || !(it->get<double>() > 0) || !std::isfinite(it->get<double>())) {
        return override_error(ErrorKind::kOutOfRange, name,
                              "\"weight\" must be a finite number > 0");
      }
      cp.weight = it->get<double>();
    }
    if (is_new) {
      design.points.push_back(std::move(cp));
    } else {
      if (cp.role != CpRole::kDependent) {
        cp.bezier_keys = {-1, -1, -1, -1};
        cp.bezier_weights = {};
      }
      design.points[static_cast<size_t>(idx)] = std::move(cp);
    }
  }
  removed.resize(design.points.size(), 0);
  // Dependents of a removed key, and keys that stopped being active, go too.
  for (size_t i = 0; i < design.points.size(); ++i) {
    for (int32_t k : design.points[i].bezier_keys) {
      if (k >= 0 && (removed[static_cast<size_t>(k)] ||
                     design.points[static_cast<size_t>(k)].role != CpRole::kActive)) {
        removed[i] = 1;
      }
    }
  }
  std::vector<int32_t> remap(design.points.size(), -1);
  std::vector<ControlPoint> kept;
  for (size_t i = 0; i < design.points.size(); ++i) {
    if (removed[i]) continue;
    remap[i] = static_cast<int32_t>(kept.size());
    kept.push_back(std::move(design.points[i]));
  }
  for (ControlPoint& cp : kept) {
    for (int32_t& k : cp.bezier_keys) {
      if (k >= 0) k = remap[static_cast<size_t>(k)];
    }
  }
  design.points = std::move(kept);
  return {};
}

Result<ControlPointDesign> design_control_points(const face::FaceModel& face) {
  if (face.vertex_region.size() != face.vertex_count()) {
    return make_error(ErrorKind::kInvalid, "the face has " +
                                               std::to_string(face.vertex_region.size()) +
                                               " region entries for " +
                                               std::to_string(face.vertex_count()) + " vertices");
  }
  ControlPointDesign design = Designer(face).run();
  if (Status s = apply_control_point_overrides(face.control_point_overrides, face, design); !s) {
    return s.error();
  }
  return design;
}

}  // namespace m4face::deform
