#include "rigid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace m4face::deform {
namespace {

using face::Region;

const face::FeaturePoint* fp(const face::FaceModel& f, std::string_view name) {
  const auto idx = fapu::feature_point_index(name);
  if (!idx) return nullptr;
  const face::FeaturePoint& p = f.feature_points[static_cast<size_t>(*idx)];
  return p.present ? &p : nullptr;
}
Vec3 pos(const face::FeaturePoint& p) {
  return {p.position.x, p.position.y, p.position.z};
}
Vec3 vpos(const face::FaceModel& f, size_t v) {
  return {f.positions[3 * v], f.positions[3 * v + 1], f.positions[3 * v + 2]};
}

// Solves the 4x4 system a x = b by Gaussian elimination with partial pivoting.
bool solve4(std::array<double, 16> a, std::array<double, 4> b, std::array<double, 4>& x) {
  double scale = 0;
  for (double v : a) scale = std::max(scale, std::fabs(v));
  for (int c = 0; c < 4; ++c) {
    int p = c;
    for (int r = c + 1; r < 4; ++r) {
      if (std::fabs(a[static_cast<size_t>(4 * r + c)]) >
          std::fabs(a[static_cast<size_t>(4 * p + c)]))
        p = r;
    }
    if (!(std::fabs(a[static_cast<size_t>(4 * p + c)]) > 1e-12 * scale)) return false;
    for (int k = 0; k < 4; ++k)
      std::swap(a[static_cast<size_t>(4 * c + k)], a[static_cast<size_t>(4 * p + k)]);
    std::swap(b[static_cast<size_t>(c)], b[static_cast<size_t>(p)]);
    for (int r = c + 1; r < 4; ++r) {
      const double m = a[static_cast<size_t>(4 * r + c)] / a[static_cast<size_t>(4 * c + c)];
      for (int k = c; k < 4; ++k)
        a[static_cast<size_t>(4 * r + k)] -= m * a[static_cast<size_t>(4 * c + k)];
      b[static_cast<size_t>(r)] -= m * b[static_cast<size_t>(c)];
    }
  }
  for (int r = 3; r >= 0; --r) {
    double s = b[static_cast<size_t>(r)];
    for (int k = r + 1; k < 4; ++k)
      s -= a[static_cast<size_t>(4 * r + k)] * x[static_cast<size_t>(k)];
    x[static_cast<size_t>(r)] = s / a[static_cast<size_t>(4 * r + r)];
  }
  return true;
}

}  // namespace

bool fit_sphere(const std::vector<Vec3>& points, Vec3& centre, double& radius) {
  if (points.empty()) return false;
  Vec3 mean{};
  for (const Vec3& p : points) mean = mean + p;
  mean = (1.0 / static_cast<double>(points.size())) * mean;
  // |p - c|^2 = r^2  <=>  2 p.c + (r^2 - |c|^2) = |p|^2, in coordinates relative to the mean.
  std::array<double, 16> a{};
  std::array<double, 4> b{};
  for (const Vec3& p0 : points) {
    const Vec3 p = p0 - mean;
    const std::array<double, 4> row{2 * p[0], 2 * p[1], 2 * p[2], 1};
    const double rhs = dot(p, p);
    for (size_t i = 0; i < 4; ++i) {
      for (size_t j = 0; j < 4; ++j) a[4 * i + j] += row[i] * row[j];
      b[i] += row[i] * rhs;
    }
  }
  std::array<double, 4> x{};
  double mean_dist = 0;
  for (const Vec3& p : points) mean_dist += norm(p - mean);
  mean_dist /= static_cast<double>(points.size());
  if (points.size() >= 4 && solve4(a, b, x)) {
    const Vec3 c{x[0], x[1], x[2]};
    const double r2 = x[3] + dot(c, c);
    // Accept the fit only when it is plausible: a centre within the points' spread.
    if (r2 > 0 && norm(c) <= 2 * mean_dist + 1e-12) {
      centre = mean + c;
      radius = std::sqrt(r2);
      return true;
    }
  }
  centre = mean;
  radius = mean_dist;
  return true;
}

// Rule (issue 15, jaw and lower lip, sideways). The lower lip hangs between the mouth's
// corners, which belong to the upper lip and stay when the jaw shifts. Riding the jaw
// whole, a lower-lip key passes the corner it moves toward once the shift exceeds its
// distance to it: on the default head 2.9 sits 22 mm from the corner 2.5, and shift_jaw
// at an eighth of its range (12 mm) already turned the lower-lip skin beside the corner
// over onto the upper lip's (2 triangles; 14 at a quarter, 33 at half, 107 at the limits).
// So a key of a lower lip line (inner: 2.3, 2.8, 2.9 between the corners 2.4 and 2.5;
// outer: 8.2, 8.7, 8.8 between 8.3 and 8.4) rides the share
//     k = min(1, 0.75 x room / (1080 MW))
// of the shift, `room` its sideways distance to the corner it moves toward and 1080 MW
// the standard's widest shift (FAP 15's range): at that shift every key has covered 3/4 of
// its way to the corner ahead and none passes it; the lip between a key and the corner
// behind it stretches instead (skin stretched does not fold). A constant share per
// direction (linear in the FAP) keeps a shift ramp's motion even (fap.continuity). The
// keys nearer the corner ahead ride less, so the lip ahead is squeezed evenly, to 1/4
// of its width at the range limit. The chin and jaw points (2.1, 2.10-2.14) ride whole,
// so 2.1 moves exactly its FAP's amount, and the chin's skin shears under the lip.
// Returns {share for a shift toward +x, share toward -x}; {1, 1} for every other point.
std::array<double, 2> jaw_shift_shares(const face::FaceModel& f, int fp_index, const Vec3& p) {
  if (fp_index < 0) return {1, 1};
  const std::string_view name = fapu::feature_points()[static_cast<size_t>(fp_index)].name;
  const char* a = nullptr;
  const char* b = nullptr;
  if (name == "2.3" || name == "2.8" || name == "2.9") {
    a = "2.4", b = "2.5";
  } else if (name == "8.2" || name == "8.7" || name == "8.8") {
    a = "8.3", b = "8.4";
  } else {
    return {1, 1};
  }
  const face::FeaturePoint* ca = fp(f, a);
  const face::FeaturePoint* cb = fp(f, b);
  const double range = 1080 * f.fapus.mw;
  if (!ca || !cb || !(range > 0)) return {1, 1};
  const double hi = std::max(ca->position.x, cb->position.x);
  const double lo = std::min(ca->position.x, cb->position.x);
  constexpr double kReach = 0.75;  // of the way to the corner ahead, at the widest shift
  return {std::clamp(kReach * (hi - p[0]) / range, 0.0, 1.0),
          std::clamp(kReach * (p[0] - lo) / range, 0.0, 1.0)};
}

RigidSetup make_rigid_setup(const face::FaceModel& f,
                            const std::array<bool, face::kNumRegions>& dffd_region) {
  RigidSetup s;
  const size_t nv = f.vertex_count();
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (size_t v = 0; v < nv; ++v) {
    const Vec3 p = vpos(f, v);
    for (size_t k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  if (nv == 0) lo = hi = Vec3{};
  const Vec3 mid = 0.5 * (lo + hi);

  // Eyeballs: the sphere through the eye part (or the eyeball region).
  const face::PartKind eye_kind[2] = {face::PartKind::kEyeLeft, face::PartKind::kEyeRight};
  const Region eye_region[2] = {Region::kEyeballLeft, Region::kEyeballRight};
  const char* pupil[2] = {"3.5", "3.6"};
  const char* upper[2] = {"3.1", "3.2"};
  const char* lower[2] = {"3.3", "3.4"};
  const double irisd0 = f.fapus.irisd * 1024;
  for (size_t e = 0; e < 2; ++e) {
    std::vector<Vec3> pts;
    std::vector<uint32_t> verts;
    for (const face::Part& part : f.parts) {
      if (part.kind != eye_kind[e]) continue;
      for (uint32_t v = part.first_vertex; v < part.first_vertex + part.vertex_count && v < nv;
           ++v) {
        pts.push_back(vpos(f, v));
      }
      break;
    }
    for (size_t v = 0; v < nv; ++v) {
      if (f.vertex_region[v] == eye_region[e]) verts.push_back(static_cast<uint32_t>(v));
    }
    if (pts.empty()) {
      for (uint32_t v : verts) pts.push_back(vpos(f, v));
    }
    const face::FeaturePoint* pp = fp(f, pupil[e]);
    if (!fit_sphere(pts, s.eye_centre[e], s.eye_radius[e])) {
      s.eye_radius[e] = irisd0 > 0 ? irisd0 : 0.05 * norm(hi - lo);
      s.eye_centre[e] = (pp ? pos(*pp) : mid) - Vec3{0, 0, s.eye_radius[e]};
    }
    s.eye_axis[e] = {0, 0, 1};
    if (pp) {
      const Vec3 d = pos(*pp) - s.eye_centre[e];
      if (norm(d) > 0) s.eye_axis[e] = (1 / norm(d)) * d;
    }
    const double iris_radius = irisd0 > 0 ? 0.5 * irisd0 : 0.45 * s.eye_radius[e];
    s.iris_angle[e] =
        s.eye_radius[e] > 0 ? std::asin(std::min(0.95, iris_radius / s.eye_radius[e])) : 0;
    for (uint32_t v : verts) {
      const Vec3 r = vpos(f, v) - s.eye_centre[e];
      const double len = norm(r);
      if (len <= 0) continue;
      const double c = std::clamp(dot(r, s.eye_axis[e]) / len, -1.0, 1.0);
      const double angle = std::acos(c);
      const Vec3 t = r - dot(r, s.eye_axis[e]) * s.eye_axis[e];
      if (angle >= s.iris_angle[e] || norm(t) <= 1e-9 * len) continue;
      s.iris[e].push_back(
          {v, static_cast<float>(len), static_cast<float>(angle), (1 / norm(t)) * t});
    }
    const face::FeaturePoint* up = fp(f, upper[e]);
    const face::FeaturePoint* lp = fp(f, lower[e]);
    s.upper_lid[e] = up ? pos(*up) : s.eye_centre[e];
    s.lower_lid[e] = lp ? pos(*lp) : s.eye_centre[e];
    s.lid_split_y[e] =
        up && lp ? 0.5 * (s.upper_lid[e][1] + s.lower_lid[e][1]) : s.eye_centre[e][1];
  }

  // Head pivot: the top of the spine, else between the jaw corners at the ears' depth.
  const face::FeaturePoint* p71 = fp(f, "7.1");
  const face::FeaturePoint* j13 = fp(f, "2.13");
  const face::FeaturePoint* j14 = fp(f, "2.14");
  if (p71) {
    s.pivot = pos(*p71);
  } else if (j13 && j14) {
    s.pivot = 0.5 * (pos(*j13) + pos(*j14));
  } else {
    s.pivot = mid;
  }
  // Jaw hinge near the ears: the lower ear-face contacts (10.7/10.8), else the jaw corners
  // raised to the pivot, else the pivot.
  const face::FeaturePoint* e7 = fp(f, "10.7");
  const face::FeaturePoint* e8 = fp(f, "10.8");
  if (e7 && e8) {
    s.hinge = 0.5 * (pos(*e7) + pos(*e8));
  } else if (j13 && j14) {
    s.hinge = 0.5 * (pos(*j13) + pos(*j14));
    s.hinge[1] = std::max(s.hinge[1], s.pivot[1]);
  } else {
    s.hinge = s.pivot;
  }
  const face::FeaturePoint* chin = fp(f, "2.1");
  s.chin = chin ? pos(*chin) : Vec3{s.hinge[0], lo[1], hi[2]};
  // The hinge is at least kJawDepthPerDrop times as far behind the chin as it is above it.
  // jaw_open is the chin's descent (open_jaw moves 2.1 down); a rotation about an x axis
  // moves the chin down by its depth in front of the axis and back by its height below
  // it, so a hinge placed almost above the chin turns a small opening into a large
  // retraction: on the procedural test head (ear points 10.7/10.8 39 mm behind the chin
  // and 71 mm above it) open_jaw at 0.6 MNS0 pulled the chin 31 mm back for 10.5 mm down
  // and every lower-face point past half ES0. On human heads the line from the condyle
  // to the chin makes about 40-45 degrees with the vertical (depth/height 0.85-1.0; the
  // default head: 1.10), and a jaw opening to a chin drop of MNS0 then pulls the chin back
  // by about 1.3 times that drop (the rotation's curvature adds to the ratio as it grows).
  // A smaller ratio comes from ear points placed too far forward: the hinge moves back to
  // 45 degrees, keeping its height. Faces at or beyond it are left as they are.
  const double jaw_height = s.hinge[1] - s.chin[1];
  if (chin && jaw_height > 0 && s.chin[2] - s.hinge[2] < kJawDepthPerDrop * jaw_height)
    s.hinge[2] = s.chin[2] - kJawDepthPerDrop * jaw_height;

  // Neck fade: full head rotation above the chin (and the pivot), fading smoothly to none
  // at the lowest vertices, so the base of the neck stays. Only a neck long enough to
  // bend gets it (at least 30% of the head's height above the chin): squeezing the
  // rotation into a short stub below the chin folds its skin, so a head cut off just
  // below the chin turns as one rigid body.
  const double y_top = std::min(s.chin[1], s.pivot[1]);
  const double y_base = lo[1];
  const bool has_neck = y_top - y_base >= 0.3 * (hi[1] - y_top);
  s.head_weight.assign(nv, 1.0f);
  s.motion.assign(nv, VertexMotion::kStill);
  for (size_t v = 0; v < nv; ++v) {
    const Region r = f.vertex_region[v];
    switch (r) {
      case Region::kEyeballLeft:
        s.motion[v] = VertexMotion::kEyeLeft;
        break;
      case Region::kEyeballRight:
        s.motion[v] = VertexMotion::kEyeRight;
        break;
      case Region::kTeethUpper:
        s.motion[v] = VertexMotion::kStill;
        break;
      case Region::kTeethLower:
        s.motion[v] = VertexMotion::kJaw;
        break;
      case Region::kTongue:
        s.motion[v] = VertexMotion::kDffdJaw;
        break;
      default:
        s.motion[v] =
            dffd_region[static_cast<size_t>(r)] ? VertexMotion::kDffd : VertexMotion::kStill;
        if (has_neck) {
          const double t =
              std::clamp((f.positions[3 * v + 1] - y_base) / (y_top - y_base), 0.0, 1.0);
          s.head_weight[v] = static_cast<float>(t * t * (3 - 2 * t));
        }
        break;
    }
  }
  // A tube of radius r bent by an angle that grows as h(y) does folds its inner side where
  // angle x h'(y) x r > 1; h' peaks at 1.5 / (y_top - y_base) (smoothstep) in the middle of
  // the fade. So the neck bends by at most (y_top - y_base) / (1.5 r), r the neck's
  // widest reach from the pivot's vertical line where the fade is steep (0.25 < h <
  // 0.75), and a larger head angle turns the base too. (Twisting, the vertical part of
  // the axis, shears the neck without folding it: deformer.cpp applies the limit to the
  // horizontal part.)
  s.neck_bend = std::numeric_limits<double>::infinity();
  if (has_neck) {
    double r = 0;
    for (size_t v = 0; v < nv; ++v) {
      if (s.head_weight[v] <= 0.25f || s.head_weight[v] >= 0.75f) continue;
      const double dx = f.positions[3 * v] - s.pivot[0], dz = f.positions[3 * v + 2] - s.pivot[2];
      r = std::max(r, std::sqrt(dx * dx + dz * dz));
    }
    if (r > 0) s.neck_bend = (y_top - y_base) / (1.5 * r);
  }
  return s;
}

}  // namespace m4face::deform
