// Completing a face with procedural eyeballs, teeth, tongue and mouth cavity (complete.h).
// Everything is fitted from the face's own feature points and FAPUs, in model units: a
// "mm" below is a millimetre of a typical face, scaled by the face's MW0 (horizontal and
// depth) or MNS0 (vertical), so the parts follow the face's proportions.
#include "m4face/face/complete.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <vector>

#include "m4face/face/geometry.h"
#include "m4face/face/vec3.h"

namespace m4face::face {
namespace {

constexpr double kPi = std::numbers::pi;
using Rgba = std::array<float, 4>;
// Where a direction is asked of a zero vector.
constexpr Vec3 kZ{0, 0, 1};

Rgba mix(Rgba a, Rgba b, double t) {
  t = std::clamp(t, 0.0, 1.0);
  Rgba c{};
  for (int k = 0; k < 4; ++k) c[k] = static_cast<float>(a[k] + (b[k] - a[k]) * t);
  return c;
}
Rgba shade(Rgba c, double f) {
  for (int k = 0; k < 3; ++k) c[k] = static_cast<float>(std::clamp(c[k] * f, 0.0, 1.0));
  return c;
}

// One generated part, in model units.
struct Mesh {
  std::vector<Vec3> p;
  std::vector<Rgba> c;
  std::vector<std::array<uint32_t, 3>> t;
  uint32_t add(Vec3 q, Rgba col) {
    p.push_back(q);
    c.push_back(col);
    return static_cast<uint32_t>(p.size() - 1);
  }
  // A triangle wound so that its normal points along `outward`.
  void triangle(uint32_t a, uint32_t b, uint32_t d, Vec3 outward) {
    if (a == b || b == d || a == d) return;
    if (dot(cross(p[b] - p[a], p[d] - p[a]), outward) < 0) std::swap(b, d);
    t.push_back({a, b, d});
  }
  void quad(uint32_t a, uint32_t b, uint32_t c2, uint32_t d, Vec3 outward) {
    triangle(a, b, c2, outward);
    triangle(a, c2, d, outward);
  }
};

// The face's own surfaces (skin and other parts) near a box, as triangles for rays and
// distances.
struct Surface {
  struct Tri {
    Vec3 a{}, e1{}, e2{};
  };
  std::vector<Tri> tris;

  Surface(const FaceModel& f, Vec3 lo, Vec3 hi) {
    for (size_t i = 0; i < f.parts.size(); ++i) {
      const Part& part = f.parts[i];
      if (part.kind != PartKind::kSkin && part.kind != PartKind::kOther) continue;
      for (uint32_t t = part.first_triangle; t < part.first_triangle + part.triangle_count; ++t) {
        Vec3 q[3]{};
        Vec3 tlo{1e300, 1e300, 1e300}, thi{-1e300, -1e300, -1e300};
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = f.triangles[3 * t + k];
          q[k] = {f.positions[3 * v], f.positions[3 * v + 1], f.positions[3 * v + 2]};
          tlo = {std::min(tlo[0], q[k][0]), std::min(tlo[1], q[k][1]), std::min(tlo[2], q[k][2])};
          thi = {std::max(thi[0], q[k][0]), std::max(thi[1], q[k][1]), std::max(thi[2], q[k][2])};
        }
        if (thi[0] < lo[0] || thi[1] < lo[1] || thi[2] < lo[2] || tlo[0] > hi[0] ||
            tlo[1] > hi[1] || tlo[2] > hi[2])
          continue;
        tris.push_back({q[0], q[1] - q[0], q[2] - q[0]});
      }
    }
  }

  // The nearest hit of o + t d with 0 < t < t_max; `n` is the triangle's normal as wound
  // (counter-clockwise = outside).
  bool ray(Vec3 o, Vec3 d, double t_max, double& t_hit, Vec3& n) const {
    t_hit = t_max;
    bool hit = false;
    for (const Tri& tr : tris) {
      const Vec3 pv = cross(d, tr.e2);
      const double det = dot(tr.e1, pv);
      if (std::abs(det) < 1e-30) continue;
      const Vec3 s = o - tr.a;
      const double u = dot(s, pv) / det;
      if (u < 0 || u > 1) continue;
      const Vec3 qv = cross(s, tr.e1);
      const double v = dot(d, qv) / det;
      if (v < 0 || u + v > 1) continue;
      const double t = dot(tr.e2, qv) / det;
      if (t > 0 && t < t_hit) {
        t_hit = t;
        n = cross(tr.e1, tr.e2);
        hit = true;
      }
    }
    return hit;
  }

  // Whether some triangle facing the origin (wound toward it) crosses o + t d, t0 < t < t1.
  bool facing_hit(Vec3 o, Vec3 d, double t0, double t1) const {
    for (const Tri& tr : tris) {
      const Vec3 pv = cross(d, tr.e2);
      const double det = dot(tr.e1, pv);
      if (std::abs(det) < 1e-30) continue;
      const Vec3 s = o - tr.a;
      const double u = dot(s, pv) / det;
      if (u < 0 || u > 1) continue;
      const Vec3 qv = cross(s, tr.e1);
      const double v = dot(d, qv) / det;
      if (v < 0 || u + v > 1) continue;
      const double t = dot(tr.e2, qv) / det;
      if (t > t0 && t < t1 && dot(cross(tr.e1, tr.e2), d) < 0) return true;
    }
    return false;
  }

  // Distance from p to the nearest triangle (Ericson's closest point on a triangle);
  // `accept` may rule points out (they count as infinitely far).
  template <typename Accept>
  double distance_if(Vec3 p, Accept accept) const {
    double best = std::numeric_limits<double>::max();
    for (const Tri& tr : tris) {
      const Vec3 a = tr.a, b = tr.a + tr.e1, c = tr.a + tr.e2;
      const Vec3 ab = tr.e1, ac = tr.e2, ap = p - a;
      const double d1 = dot(ab, ap), d2 = dot(ac, ap);
      Vec3 q{};
      if (d1 <= 0 && d2 <= 0) {
        q = a;
      } else {
        const Vec3 bp = p - b;
        const double d3 = dot(ab, bp), d4 = dot(ac, bp);
        const Vec3 cp = p - c;
        const double d5 = dot(ab, cp), d6 = dot(ac, cp);
        const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
        if (d3 >= 0 && d4 <= d3) {
          q = b;
        } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
          q = a + ab * (d1 / (d1 - d3));
        } else if (d6 >= 0 && d5 <= d6) {
          q = c;
        } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
          q = a + ac * (d2 / (d2 - d6));
        } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
          q = b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
        } else {
          const double den = 1 / (va + vb + vc);
          q = a + ab * (vb * den) + ac * (vc * den);
        }
      }
      if (accept(q)) best = std::min(best, dot(p - q, p - q));
    }
    return std::sqrt(best);
  }
  double distance(Vec3 p) const {
    return distance_if(p, [](Vec3) { return true; });
  }
};

Vec3 fp_pos(const FaceModel& f, std::string_view name) {
  const FeaturePoint* p = f.feature_point(name);
  return {p->position.x, p->position.y, p->position.z};
}
bool has_fp(const FaceModel& f, std::string_view name) {
  const FeaturePoint* p = f.feature_point(name);
  return p && p->present;
}
// The point is absent or a position only (no vertex of a part that exists).
bool fp_free(const FaceModel& f, std::string_view name) {
  const FeaturePoint* p = f.feature_point(name);
  return !p->present || p->vertex < 0;
}

// The face's scale: model units per millimetre of a typical face, horizontally (from MW0,
// 50 mm) and vertically (from MNS0, 18 mm).
struct Scale {
  double w = 1, h = 1;
};

// ---- eyes ----------------------------------------------------------------------------

struct EyeFit {
  Vec3 centre{};
  double radius = 0, iris = 0, pupil = 0;
  double bulge = 0;  // the cornea's apex in front of the ball's front pole
};

// The cornea: the sphere through the limbus ring (at angle ai on the ball) and the apex,
// `bulge` in front of the ball. Its centre's and radius, along the gaze from the ball's centre.
void cornea_sphere(const EyeFit& e, double ai, double& z0, double& rc) {
  const double R = e.radius, rho = R * std::sin(ai), zr = R * std::cos(ai), zt = R + e.bulge;
  z0 = (rho * rho + zr * zr - zt * zt) / (2 * (zr - zt));
  rc = zt - z0;
}

constexpr Rgba kSclera{0.93f, 0.91f, 0.88f, 1}, kIrisIn{0.52f, 0.38f, 0.20f, 1},
    kIrisOut{0.30f, 0.40f, 0.36f, 1}, kLimbus{0.10f, 0.11f, 0.12f, 1},
    kPupil{0.015f, 0.015f, 0.02f, 1};

// The eyeball: a sphere whose iris is a flat disc at the iris's plane (the limbus ring's),
// the pupil painted at its centre, under a clear cornea, the sphere's cap over the disc,
// which carries only the highlight (colour alpha 0: the renderer draws it blended). Painted
// on the cornea's bulge, the pupil slid across the iris when the eye was seen from the side.
Mesh make_eyeball(const EyeFit& e) {
  Mesh m;
  const double R = e.radius;
  const double ap = std::asin(std::min(0.9, e.pupil / R)),
               ai = std::asin(std::min(0.95, e.iris / R));
  const double plane = R * std::cos(ai);  // the iris's depth in front of the centre
  struct Ring {
    double angle;
    Rgba color;
  };
  std::vector<Ring> rings = {{0.5 * ap, kPupil},
                             {ap, kPupil},
                             {ap + 0.12 * (ai - ap), kIrisIn},
                             {ap + 0.45 * (ai - ap), mix(kIrisIn, kIrisOut, 0.6)},
                             {ap + 0.78 * (ai - ap), kIrisOut},
                             {ai * 0.96, mix(kIrisOut, kLimbus, 0.7)},
                             {ai, kLimbus},
                             {ai + 0.07, kSclera}};
  const size_t limbus = 6;  // rings[limbus].angle == ai
  for (double deg : {45.0, 65.0, 90.0, 115.0, 140.0, 162.0})
    rings.push_back({std::max(deg * kPi / 180, rings.back().angle + 0.05), kSclera});
  constexpr int kSeg = 24;
  const auto dir = [&](double angle, int k) {
    const double th = 2 * kPi * k / kSeg;
    return Vec3{std::sin(angle) * std::cos(th), std::sin(angle) * std::sin(th), std::cos(angle)};
  };
  const uint32_t front = m.add(e.centre + Vec3{0, 0, plane}, kPupil);
  std::vector<uint32_t> ids;
  for (size_t i = 0; i < rings.size(); ++i)
    for (int k = 0; k < kSeg; ++k) {
      const Ring& r = rings[i];
      const Vec3 d = dir(r.angle, k);
      // Inside the limbus: on the iris's plane, along the same direction from the centre.
      const double dist = i < limbus ? plane / d[2] : R;
      // Veins of a kind: the sclera a little pinker toward the back, where lids shade it.
      const Rgba col = r.angle > kPi / 3 ? shade(r.color, 0.92) : r.color;
      ids.push_back(m.add(e.centre + d * dist, col));
    }
  const uint32_t back = m.add(e.centre - Vec3{0, 0, R}, shade(kSclera, 0.9));
  const auto at = [&](size_t i, int k) { return ids[i * kSeg + static_cast<size_t>(k % kSeg)]; };
  const auto out = [&](uint32_t v) { return m.p[v] - e.centre; };
  for (int k = 0; k < kSeg; ++k) {
    m.triangle(front, at(0, k), at(0, k + 1), {0, 0, 1});
    for (size_t i = 0; i + 1 < rings.size(); ++i)
      m.quad(at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k),
             i < limbus ? Vec3{0, 0, 1} : out(at(i, k)));
    m.triangle(back, at(rings.size() - 1, k), at(rings.size() - 1, k + 1), {0, 0, -1});
  }
  // The cornea, clear: from the apex to the limbus, more curved than the ball (so that the
  // key light's highlight falls on the iris), each point along its direction from the
  // ball's centre.
  constexpr Rgba kClear{1, 1, 1, 0};
  double z0 = 0, rc = R;
  cornea_sphere(e, ai, z0, rc);
  const auto on_cornea = [&](Vec3 d) {
    return e.centre +
           d * (z0 * d[2] + std::sqrt(std::max(z0 * z0 * d[2] * d[2] - z0 * z0 + rc * rc, 0.0)));
  };
  const uint32_t apex = m.add(on_cornea({0, 0, 1}), kClear);
  std::vector<uint32_t> dome;
  for (size_t i = 0; i <= limbus; ++i)
    for (int k = 0; k < kSeg; ++k) dome.push_back(m.add(on_cornea(dir(rings[i].angle, k)), kClear));
  const auto cap = [&](size_t i, int k) { return dome[i * kSeg + static_cast<size_t>(k % kSeg)]; };
  for (int k = 0; k < kSeg; ++k) {
    m.triangle(apex, cap(0, k), cap(0, k + 1), {0, 0, 1});
    for (size_t i = 0; i < limbus; ++i)
      m.quad(cap(i, k), cap(i, k + 1), cap(i + 1, k + 1), cap(i + 1, k), out(cap(i, k)));
  }
  return m;
}

// side 0: the face's left eye (+x).
bool fit_eye(const FaceModel& f, int side, const Scale& s, EyeFit& e, std::string& why) {
  const char* pupil = side == 0 ? "3.5" : "3.6";
  const char* up = side == 0 ? "3.1" : "3.2";
  const char* lo = side == 0 ? "3.3" : "3.4";
  const char* outer = side == 0 ? "3.7" : "3.8";
  const char* inner = side == 0 ? "3.11" : "3.12";
  for (const char* n : {up, lo, outer, inner})
    if (!has_fp(f, n)) {
      why = std::string("feature point ") + n + " is missing";
      return false;
    }
  const double irisd = f.fapus.irisd * 1024;
  if (!(irisd > 0)) {
    why = "no IRISD0";
    return false;
  }
  Vec3 p{};
  if (has_fp(f, pupil)) {
    p = fp_pos(f, pupil);
  } else {
    // Between the corners, as far forward as the lids.
    p = (fp_pos(f, outer) + fp_pos(f, inner)) * 0.5;
    p[1] = 0.5 * (fp_pos(f, up)[1] + fp_pos(f, lo)[1]);
    p[2] = std::max(fp_pos(f, up)[2], fp_pos(f, lo)[2]);
  }
  const double width = norm(fp_pos(f, outer) - fp_pos(f, inner));
  const double r0 = std::max(1.2 * irisd, 0.5 * width);
  // The lids and the skin around the opening stay outside the eyeball: a point at lateral
  // distance l from the gaze axis and dz behind the pupil (dz < 0) is outside a sphere
  // whose front pole is the pupil while R <= (l^2 + dz^2) / (-2 dz).
  const double margin = 0.4 * s.w;
  double r = r0;
  for (const Part& part : f.parts) {
    if (part.kind != PartKind::kSkin && part.kind != PartKind::kOther) continue;
    for (uint32_t v = part.first_vertex; v < part.first_vertex + part.vertex_count; ++v) {
      const Vec3 q = vertex(f.positions, v);
      const Vec3 d = q - p;
      const double l2 = d[0] * d[0] + d[1] * d[1];
      if (d[2] >= -1e-9 * r0 || d[2] < -0.75 * r0 || l2 > 1.44 * r0 * r0) continue;
      // Deep behind the opening near the axis: a socket wall meant to be behind the eye.
      if (l2 < 0.25 * r0 * r0 && d[2] < -0.3 * r0) continue;
      r = std::min(r, (l2 + d[2] * d[2]) / (-2 * d[2]) - margin);
    }
  }
  // Between the vertices too: a coarse lid's triangles cut the sphere where its vertices
  // do not. The nearest point of the skin near the opening stays outside.
  const Surface surf(f, p - Vec3{1.5 * r0, 1.5 * r0, 1.5 * r0},
                     p + Vec3{1.5 * r0, 1.5 * r0, 0.5 * r0});
  for (int iter = 0; iter < 16 && r > 0.6 * r0; ++iter) {
    const Vec3 c = p - Vec3{0, 0, r};
    const double d = surf.distance_if(c, [&](Vec3 q) {
      const Vec3 dq = q - p;
      const double l2 = dq[0] * dq[0] + dq[1] * dq[1];
      return dq[2] < -1e-9 * r0 && dq[2] > -0.75 * r0 &&
             !(l2 < 0.25 * r0 * r0 && dq[2] < -0.3 * r0);
    });
    if (d >= r + 0.5 * margin) break;
    r *= 0.96;
  }
  r = std::max(r, 0.6 * r0);
  e.radius = r;
  e.centre = p - Vec3{0, 0, r};
  e.iris = std::clamp(0.5 * irisd, 0.3 * r, 0.6 * r);
  e.pupil = e.iris / 3;
  // The cornea bulges up to 6% of the ball's radius in front of it, less where the lids
  // come nearer (they stay `margin` outside it).
  const double ai = std::asin(std::min(0.95, e.iris / e.radius));
  e.bulge = 0.06 * e.radius;
  for (int iter = 0; iter < 12 && e.bulge > 0; ++iter) {
    double z0 = 0, rc = 0;
    cornea_sphere(e, ai, z0, rc);
    const Vec3 cc = e.centre + Vec3{0, 0, z0};
    bool clear = true;
    for (const Surface::Tri& tr : surf.tris)
      for (const Vec3 q : {tr.a, tr.a + tr.e1, tr.a + tr.e2}) {
        const Vec3 d = q - e.centre;
        if (d[2] <= 0 || norm(d) <= 0 || d[2] / norm(d) < std::cos(ai)) continue;
        if (norm(q - cc) < rc + margin) clear = false;
      }
    if (clear) break;
    e.bulge = iter == 11 ? 0.0 : 0.7 * e.bulge;
  }
  return true;
}

// The eye is a hole: looking back from just in front of the pupil, nothing of the skin or
// the other parts faces the viewer within a short depth.
bool eye_is_hole(const FaceModel& f, int side, const EyeFit& e) {
  const Vec3 p = e.centre + Vec3{0, 0, e.radius};
  const double r = e.radius;
  const Surface surf(f, p - Vec3{r, r, 2 * r}, p + Vec3{r, r, r});
  const Vec3 dir{0, 0, -1};
  double t = 0;
  Vec3 n{};
  const Vec3 origin = p + Vec3{0, 0, 0.2 * r};
  (void)side;
  if (surf.ray(origin, dir, 0.5 * r, t, n) && dot(n, dir) < 0) return false;
  return true;
}

// ---- teeth ---------------------------------------------------------------------------

struct MouthFit {
  Vec3 upper_inner{}, lower_inner{};  // 2.2, 2.3
  double y_slit = 0, z_lips = 0;
  double half_w = 0;  // half the inner lips' width (2.4-2.5)
};

struct Tooth {
  double w, h, th, taper;  // mm: width, height, thickness, taper of the thickness at the edge
};
constexpr std::array<Tooth, 6> kUpperSet{{{8.6, 10.0, 6.5, 0.35},
                                          {6.6, 8.6, 6.0, 0.35},
                                          {7.6, 9.6, 7.5, 0.45},
                                          {7.0, 8.0, 8.5, 0.8},
                                          {6.6, 7.6, 8.5, 0.8},
                                          {10.2, 7.0, 10.0, 0.9}}};
constexpr std::array<Tooth, 6> kLowerSet{{{5.4, 8.6, 5.8, 0.35},
                                          {5.9, 8.6, 6.0, 0.35},
                                          {6.9, 9.8, 7.0, 0.45},
                                          {7.0, 8.0, 7.5, 0.8},
                                          {7.1, 7.6, 8.0, 0.8},
                                          {11.2, 7.0, 10.0, 0.9}}};
constexpr Rgba kEnamel{0.88f, 0.86f, 0.79f, 1}, kGum{0.78f, 0.42f, 0.44f, 1},
    kTongue{0.62f, 0.29f, 0.31f, 1};

constexpr double kLean = 0.35;
// How far each lower crown's edge lies under the incisors' (mm): the lower occlusal plane
// falls toward the molars (the curve of Spee, and the molars meet the upper ones where the
// incisors overlap them). Level with the incisors' edges, 4.6 mm over the upper teeth's,
// the far lower molars stood up in the open mouth in three-quarter view, a row of dark
// lumps over the far incisors (their tongue side, in the arch's shadow).
constexpr std::array<double, 6> kLowerDrop{{0, 0, 0.6, 1.65, 2.4, 3.0}};
constexpr Rgba kToothShadow{0.22f, 0.10f, 0.09f, 1};

// One crown: a superellipsoid of width w along the arch's tangent t, thickness th along its
// outward normal n, height h from the biting edge toward the root.
void add_crown(Mesh& m, Vec3 edge_mid, Vec3 t, Vec3 n, double w, double th, double h, bool upper,
               double taper, double shadow) {
  constexpr int kRings = 5, kSeg = 8;
  constexpr double e1 = 0.45, e2 = 0.35;
  const auto pw = [](double c, double e) {
    return (c < 0 ? -1.0 : 1.0) * std::pow(std::abs(c), e);
  };
  const Vec3 up{0, upper ? 1.0 : -1.0, 0};
  const Vec3 centre = edge_mid + up * (0.5 * h);
  const auto point = [&](double eta, double om) {
    const double a = pw(std::cos(eta), e1) * pw(std::cos(om), e2);
    const double b = pw(std::cos(eta), e1) * pw(std::sin(om), e2);
    const double c = pw(std::sin(eta), e1);
    const double k = 1 - (1 - taper) * (1 - c) * 0.5;
    const double across = 0.5 * th - (1 - b) * 0.5 * th * k;
    // Leaning back toward the root by kLean of the height (the incisors' labial tilt: the
    // edge comes forward under the lip while the neck clears the lip's inside).
    const Vec3 q = edge_mid + t * (0.5 * w * a) + n * (across - kLean * 0.5 * h * (c + 1)) +
                   up * (0.5 * h * (c + 1));
    const double cc = (c + 1) * 0.5;
    Rgba col = mix(Rgba{0.86f, 0.87f, 0.88f, 1}, kEnamel, std::min(1.0, cc * 4));
    col = mix(col, Rgba{0.90f, 0.84f, 0.70f, 1}, std::max(0.0, cc - 0.6) * 2);
    // In the cheeks' shadow toward the back, darker and warmer (the cavity's light), and on
    // the tongue's side (b = -1) in the arch's own shadow. (At a fifth of the front's
    // brightness, 0.4 of it on the tongue's side, the far lower molars, whose tongue side
    // the open mouth shows in three-quarter view, still read as a row of grey lumps.)
    // The biting surface (cc below 1/4) faces the mouth's opening and takes half the
    // shadow: shaded like the sides, the far molars seen in three-quarter view read as low
    // dark mounds rather than teeth.
    const double lingual = 0.5 * (1 - b), bite = 1 - 0.5 * (1 - std::min(1.0, cc * 4));
    col = mix(shade(col, (1 - 0.9 * shadow * bite) * (1 - 0.7 * lingual * bite)), kToothShadow,
              0.35 * bite * std::max(shadow, lingual));
    return m.add(q, col);
  };
  const uint32_t bottom = point(-kPi / 2, 0), top = point(kPi / 2, 0);
  std::vector<uint32_t> ring;
  for (int i = 1; i < kRings; ++i)
    for (int k = 0; k < kSeg; ++k)
      ring.push_back(point(-kPi / 2 + kPi * i / kRings, 2 * kPi * k / kSeg));
  const auto at = [&](int i, int k) {
    return ring[static_cast<size_t>((i - 1) * kSeg + (k % kSeg))];
  };
  const auto out = [&](uint32_t v) { return m.p[v] - centre; };
  for (int k = 0; k < kSeg; ++k) {
    m.triangle(bottom, at(1, k), at(1, k + 1), up * -1);
    for (int i = 1; i + 1 < kRings; ++i)
      m.quad(at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k), out(at(i, k)));
    m.triangle(top, at(kRings - 1, k), at(kRings - 1, k + 1), up);
  }
}

struct Teeth {
  Mesh mesh;
  uint32_t mid_top = 0, mid_bottom = 0;  // midline: gum top / incisor edge (upper) etc.
};

// `back`: extra depth behind the lips; `narrow`: factor on the arch's width.
Teeth make_teeth(const MouthFit& a, const Scale& s, bool upper, double back, double narrow) {
  Teeth out;
  Mesh& m = out.mesh;
  // As wide at the molars as a real arch (the MakeHuman cheek's inside is 3 cm from the
  // midline there; 6 mm narrower, the far buccal corridor showed as a black void in
  // three-quarter view).
  const double half_w = (0.62 * a.half_w + 14 * s.w) * (upper ? 1.0 : 0.95) * narrow;
  const double depth = 30 * s.w;
  const double z_front = a.z_lips - (upper ? 4.5 : 7.2) * s.w - back;
  // The arch: z = z_front - depth (|x| / half_w)^2.6, and its slope: flat across the
  // incisors, the canines about 6 mm back, as a real arch. (A parabola put them 13 mm back,
  // so deep that in three-quarter view the near lip hid them.)
  constexpr double power = 2.6;
  const auto arch = [&](double x) { return depth * std::pow(std::abs(x) / half_w, power); };
  const auto slope = [&](double x) {
    return (x < 0 ? -1.0 : 1.0) * depth * power * std::pow(std::abs(x) / half_w, power - 1) /
           half_w;
  };
  // The lower edges 4.6 mm over the upper ones' (an overbite): behind the upper teeth at
  // neutral, over the lower lip when the jaw opens (0.8 mm under the slit, the lower lip's
  // rim hid the lower incisors at viseme aa, and the tongue showed over them); 1.6 mm over
  // the slit, within a tenth of MNS0 (1.8 mm). The upper edges 3 mm under the slit: the
  // upper incisors show under the lip.
  const double y_edge = upper ? a.y_slit - 3.0 * s.h : a.y_slit + 1.6 * s.h;
  const auto& set = upper ? kUpperSet : kLowerSet;
  constexpr int kSteps = 200;
  std::vector<double> arc(kSteps + 1, 0.0);
  for (int i = 1; i <= kSteps; ++i) {
    const double x0 = half_w * (i - 1) / kSteps, x1 = half_w * i / kSteps;
    arc[i] = arc[i - 1] + std::hypot(x1 - x0, arch(x1) - arch(x0));
  }
  double total = 0;
  for (const Tooth& t : set) total += t.w * s.w;
  // Crowns no larger than a typical set (on a long arch the molars end before its end).
  const double scale = std::min(arc[kSteps] / total, 1.0), soft = std::sqrt(scale);
  const auto x_at = [&](double sv) {
    const auto it = std::lower_bound(arc.begin(), arc.end(), sv);
    const size_t i = std::clamp<size_t>(static_cast<size_t>(it - arc.begin()), 1, kSteps);
    const double fr = (sv - arc[i - 1]) / std::max(arc[i] - arc[i - 1], 1e-300);
    return half_w * (static_cast<double>(i - 1) + std::clamp(fr, 0.0, 1.0)) / kSteps;
  };
  // The gum ribbon over the roots.
  const double root_h = set[0].h * s.h * soft;
  const double gum_lo = upper ? y_edge + root_h - 1.8 * s.h : y_edge - root_h - 4.0 * s.h;
  const double gum_hi = upper ? y_edge + root_h + 4.0 * s.h : y_edge - root_h + 1.8 * s.h;
  constexpr int kHalf = 8;
  struct Sample {
    uint32_t ft, fb, bt, bb;
    Vec3 n{}, t{};
  };
  std::vector<Sample> gum;
  for (int i = -kHalf; i <= kHalf; ++i) {
    const double x = half_w * i / kHalf, z = z_front - arch(x);
    const Vec3 n = normalize(Vec3{slope(x), 0, 1}, kZ), t = normalize(Vec3{1, 0, -slope(x)}, kZ);
    const double fi = std::abs(static_cast<double>(i)) / kHalf;
    const double thick = (7.5 + 3.5 * fi) * s.w * soft;
    const Vec3 front = Vec3{x, 0, z} + n * (0.6 * s.w - kLean * root_h), bk = front - n * thick;
    const Rgba g = shade(kGum, 1.0 - 0.4 * fi);
    gum.push_back({m.add(front + Vec3{0, gum_hi, 0}, g), m.add(front + Vec3{0, gum_lo, 0}, g),
                   m.add(bk + Vec3{0, gum_hi, 0}, g), m.add(bk + Vec3{0, gum_lo, 0}, g), n, t});
  }
  for (size_t i = 0; i + 1 < gum.size(); ++i) {
    const Sample &p = gum[i], &q = gum[i + 1];
    const Vec3 n = p.n + q.n;
    m.quad(p.ft, q.ft, q.fb, p.fb, n);
    m.quad(p.bt, q.bt, q.bb, p.bb, n * -1);
    m.quad(p.ft, q.ft, q.bt, p.bt, {0, 1, 0});
    m.quad(p.fb, q.fb, q.bb, p.bb, {0, -1, 0});
  }
  m.quad(gum.front().ft, gum.front().fb, gum.front().bb, gum.front().bt, gum.front().t * -1);
  m.quad(gum.back().ft, gum.back().fb, gum.back().bb, gum.back().bt, gum.back().t);
  out.mid_top = gum[kHalf].ft;
  out.mid_bottom = gum[kHalf].fb;

  double best = std::numeric_limits<double>::max();
  uint32_t edge_vertex = 0;
  for (int side : {1, -1}) {
    double sv = 0;
    for (size_t i = 0; i < set.size(); ++i) {
      const Tooth& tooth = set[i];
      const double w = tooth.w * s.w * scale;
      const double xc = side * x_at(sv + 0.5 * w);
      sv += w;
      const double z = z_front - arch(xc);
      const Vec3 n = normalize(Vec3{slope(xc), 0, 1}, kZ),
                 t = normalize(Vec3{1, 0, -slope(xc)}, kZ);
      // Shaded by how far back along the arch: the molars, grey-white at half the incisors'
      // brightness, read as a lumpy grey mass behind the far lip corner in three-quarter
      // view; a real mouth's are in the cheeks' shadow, lit by the cavity's red.
      const double shadow = std::pow(std::clamp((z_front - z) / depth, 0.0, 1.0), 0.6);
      const auto first = static_cast<uint32_t>(m.p.size());
      const double th = tooth.th * s.w * soft;
      const double y_tooth = upper ? y_edge : y_edge - kLowerDrop[i] * s.h;
      add_crown(m, Vec3{xc, y_tooth, z} - n * (0.5 * th), t, n, w * 0.97, th, tooth.h * s.h * soft,
                upper, tooth.taper, shadow);
      if (i == 0 && side == 1)
        for (uint32_t v = first; v < m.p.size(); ++v) {
          const Vec3 q = m.p[v];
          const double d = std::abs(q[0]) + 4 * std::abs(q[1] - y_edge) + std::abs(q[2] - z);
          if (d < best) best = d, edge_vertex = v;
        }
    }
  }
  if (upper)
    out.mid_bottom = edge_vertex;
  else
    out.mid_top = edge_vertex;
  return out;
}

// The first vertex (of every `step`-th) that comes within `margin` of the surface or lies
// beyond it seen from `inside`; -1 when none.
int64_t first_collision(const Mesh& m, const Surface& surf, Vec3 inside, double margin,
                        size_t step) {
  for (size_t v = 0; v < m.p.size(); v += step) {
    const Vec3 d = m.p[v] - inside;
    const double len = norm(d);
    double t = 0;
    Vec3 n{};
    if (len > 0 && surf.ray(inside, d * (1 / len), len + margin, t, n))
      return static_cast<int64_t>(v);
    if (surf.distance(m.p[v]) < margin) return static_cast<int64_t>(v);
  }
  return -1;
}

// ---- tongue --------------------------------------------------------------------------

struct Tongue {
  Mesh mesh;
  uint32_t tip = 0, body = 0, left = 0, right = 0;
};

// The tongue: a flattened ellipsoid lying in the jaw, its tip just behind the lower
// incisors, its back under the soft palate. Its top is flat across its length (a
// superellipse), 1 mm under the lips' slit over its front 40% (2.6 mm under the lower
// incisors' edges), then sloping down 5 mm to its back, darker toward the back: the open
// mouth shows it also from the side, over the near half of the lower lip. (An ellipsoid 56
// mm long centred 40 mm back sloped down to its tip, its top 3 mm below the teeth 40 mm
// in: in three-quarter view the lower lip hid all of it; so did a top 1.5 mm under the
// slit sloping from the tip. Level, 0.6 mm under the slit and as bright at the back as at
// the tip, it filled much of the open mouth in surprise: the jaw's turn tilts its back up
// toward the viewer.)
Tongue make_tongue(const MouthFit& a, const Scale& s, double back, double size) {
  Tongue out;
  Mesh& m = out.mesh;
  const Vec3 r{0.72 * a.half_w * size, 6.5 * s.h * size, 24 * s.w * size};
  const Vec3 c{0, a.y_slit - (1.0 + 6.5 * size) * s.h, a.z_lips - (13.5 * s.w + r[2]) - back};
  // The back's drop below the front: none over the front 40% of the length, then smoothly
  // down to `slope` at the back.
  const double slope = 5.0 * s.h * size;
  const auto drop = [&](double along) {
    const double w = std::clamp((0.2 - along) / 1.2, 0.0, 1.0);
    return slope * w * w * (3 - 2 * w);
  };
  constexpr int kRings = 12, kSeg = 16;
  out.tip = m.add(c + Vec3{0, 0, r[2]}, kTongue);
  const uint32_t bk = m.add(c - Vec3{0, slope, r[2]}, shade(kTongue, 0.3));
  std::vector<uint32_t> ring;
  for (int i = 1; i < kRings; ++i)
    for (int k = 0; k < kSeg; ++k) {
      const double al = kPi * i / kRings, be = 2 * kPi * k / kSeg;
      // Along the length: a superellipse (exponent 0.6), the front narrower than the back.
      const double ca = std::cos(al), sa = std::pow(std::sin(al), 0.6);
      const double along = (ca < 0 ? -1.0 : 1.0) * std::pow(std::abs(ca), 0.6);
      const double narrow = ca > 0 ? 1 - 0.3 * ca : 1.0;
      const double y = sa * std::sin(be);
      const double groove =
          y > 0 ? 1.2 * s.h * size * std::exp(-std::pow(std::cos(be) / 0.25, 2)) : 0.0;
      const Vec3 q = c + Vec3{r[0] * narrow * sa * std::cos(be),
                              r[1] * y * (y < 0 ? 0.45 : 1.0) - groove - drop(along), r[2] * along};
      ring.push_back(m.add(q, shade(kTongue, 0.3 + 0.7 * (0.5 + 0.5 * std::cos(al)))));
    }
  const auto at = [&](int i, int k) {
    return ring[static_cast<size_t>((i - 1) * kSeg + (k % kSeg))];
  };
  for (int k = 0; k < kSeg; ++k) {
    m.triangle(out.tip, at(1, k), at(1, k + 1), {0, 0, 1});
    for (int i = 1; i + 1 < kRings; ++i)
      m.quad(at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k), m.p[at(i, k)] - c);
    m.triangle(bk, at(kRings - 1, k), at(kRings - 1, k + 1), {0, 0, -1});
  }
  out.body = at(kRings / 2, kSeg / 4);
  out.left = at(kRings / 2, 0);
  out.right = at(kRings / 2, kSeg / 2);
  return out;
}

// ---- mouth cavity --------------------------------------------------------------------

constexpr Rgba kCavityLip{0.45f, 0.17f, 0.18f, 1}, kCavityIn{0.22f, 0.06f, 0.07f, 1},
    kCavityDeep{0.04f, 0.012f, 0.015f, 1};

// An inward-facing ellipsoid shell behind the lips, open in front, each vertex pulled in
// toward the centre where the skin is nearer. `lower[v]`: below the lips' slit.
Mesh make_cavity(const MouthFit& a, const Scale& s, const Surface& surf, std::vector<char>& lower) {
  Mesh m;
  // From the upper gums to below the lower ones, no wider than the mouth's corners plus
  // the cheeks' inner wall: kept well inside the jaw, which moves inward when it opens.
  const Vec3 c{0, a.y_slit - 2 * s.h, a.z_lips - 24 * s.w};
  const Vec3 r{a.half_w + 6 * s.w, 15 * s.h, 31 * s.w};
  const double z_cut = a.z_lips - 1.5 * s.w;
  // Clear of the skin by 2 mm, or by a quarter of its mean edge near the mouth if more: the
  // cavity moves as its nearest skin's region does, not as the skin's triangles, and a
  // coarse face's big chin triangles, bent by the open jaw, cut a 2 mm margin (two dark
  // slivers under the coarse face's chin at viseme aa).
  double edges = 0;
  for (const Surface::Tri& tr : surf.tris) edges += 0.5 * (norm(tr.e1) + norm(tr.e2));
  const double mean_edge = surf.tris.empty() ? 0.0 : edges / static_cast<double>(surf.tris.size());
  const double margin = std::max(2.0 * s.w, 0.25 * mean_edge);
  constexpr int kRings = 14, kSeg = 20;
  // Rings from the back pole forward, stopping at the cut.
  const double a_cut = std::acos(std::clamp((z_cut - c[2]) / r[2], -1.0, 1.0));
  std::vector<uint32_t> ids;
  const auto place = [&](Vec3 q) {
    // Pulled in to stay `margin` inside the skin, seen from the centre.
    const Vec3 d = q - c;
    const double len = norm(d);
    double t = 0;
    Vec3 n{};
    if (len > 0 && surf.ray(c, d * (1 / len), len + margin, t, n))
      q = c + d * (std::max(t - margin, 0.3 * t) / len);
    // And `margin` from every skin triangle (a coarse face's chin is a few large ones).
    for (int iter = 0; iter < 10 && surf.distance(q) < margin; ++iter) q = c + (q - c) * 0.92;
    // Darker with depth, and toward the mouth's corners and beyond: the walls there are
    // the cheeks' insides, shadowed by the lips (the renderer has no shadows). Coloured by
    // depth alone, the shallow front rim at the corners showed lit, as reddish slivers
    // between the lips' inner skin and the dark cavity when the jaw opened.
    const double side = std::clamp((std::abs(q[0]) - 0.5 * a.half_w) / (0.4 * a.half_w), 0.0, 1.0);
    const double depth = std::max(std::clamp((a.z_lips - q[2]) / (25 * s.w), 0.0, 1.0), side);
    const Rgba col = mix(mix(kCavityLip, kCavityIn, depth * 3), kCavityDeep, depth);
    lower.push_back(q[1] < a.y_slit ? 1 : 0);
    return m.add(q, col);
  };
  const uint32_t back_pole = place(c - Vec3{0, 0, r[2]});
  for (int i = 1; i <= kRings; ++i) {
    const double al = kPi - (kPi - a_cut) * i / kRings;  // polar angle from +z
    for (int k = 0; k < kSeg; ++k) {
      const double be = 2 * kPi * k / kSeg;
      ids.push_back(place(c + Vec3{r[0] * std::sin(al) * std::cos(be),
                                   r[1] * std::sin(al) * std::sin(be), r[2] * std::cos(al)}));
    }
  }
  const auto at = [&](int i, int k) {
    return ids[static_cast<size_t>((i - 1) * kSeg + (k % kSeg))];
  };
  // Facing inward: toward the centre (taken from the unclamped design, so that a pulled-in
  // vertex keeps its triangles' winding).
  const auto inward = [&](int i, int k) {
    const double al = kPi - (kPi - a_cut) * i / kRings, be = 2 * kPi * k / kSeg;
    return Vec3{-std::sin(al) * std::cos(be) / r[0], -std::sin(al) * std::sin(be) / r[1],
                -std::cos(al) / r[2]};
  };
  for (int k = 0; k < kSeg; ++k) {
    m.triangle(back_pole, at(1, k), at(1, k + 1), {0, 0, 1});
    for (int i = 1; i < kRings; ++i)
      m.quad(at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k), inward(i, k));
  }
  return m;
}

// The skin's own walls inside the lips' opening (a face whose mouth is a hole: the lips'
// skin turned inward): the vertices near the mouth, behind the inner lips, whose normals
// face the mouth's centre line, shaded toward the cavity's colours with depth, lip-coloured
// at the lips' inner edge. Lit like the face's outside they read as pink flesh filling the
// open mouth (the renderer has no shadows); a real mouth's inner walls are in the lips'
// shadow.
void shade_inner_lip_walls(FaceModel& f, const MouthFit& a, const Scale& s) {
  if (f.normals.size() != f.positions.size()) return;
  for (const Part& part : f.parts) {
    if (part.kind != PartKind::kSkin) continue;
    for (uint32_t v = part.first_vertex; v < part.first_vertex + part.vertex_count; ++v) {
      const Vec3 q = vertex(f.positions, v);
      const Vec3 n = vertex(f.normals, v);
      if (std::abs(q[0]) > 1.2 * a.half_w || std::abs(q[1] - a.y_slit) > 20 * s.h ||
          q[2] > a.z_lips - 0.5 * s.w || q[2] < a.z_lips - 45 * s.w)
        continue;
      // Toward the centre line (0, y_slit, z): the inner wall; the outer surface faces away.
      const Vec3 to_axis = normalize(Vec3{-q[0], a.y_slit - q[1], 0}, kZ);
      if (dot(n, to_axis) < 0.3) continue;
      const double depth = std::clamp((a.z_lips - 0.5 * s.w - q[2]) / (12 * s.w), 0.0, 1.0);
      float* c = &f.colors[4 * v];
      const Rgba own{c[0], c[1], c[2], c[3]};
      const Rgba wall = mix(mix(own, kCavityLip, std::min(1.0, depth * 4)),
                            mix(kCavityIn, kCavityDeep, depth), std::max(0.0, depth * 2 - 0.5));
      for (int k = 0; k < 3; ++k) c[k] = wall[k];
    }
  }
}

// Distance from p to the polyline through `pts` (in order).
double polyline_distance(Vec3 p, const std::vector<Vec3>& pts) {
  double best = std::numeric_limits<double>::max();
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const Vec3 ab = pts[i + 1] - pts[i];
    const double len2 = dot(ab, ab);
    const double t = len2 > 0 ? std::clamp(dot(p - pts[i], ab) / len2, 0.0, 1.0) : 0.0;
    const Vec3 q = pts[i] + ab * t;
    best = std::min(best, norm(p - q));
  }
  return best;
}

// The feature points `names` that the face has, in order.
std::vector<Vec3> contour_of(const FaceModel& f, std::initializer_list<const char*> names) {
  std::vector<Vec3> pts;
  for (const char* n : names)
    if (has_fp(f, n)) pts.push_back(fp_pos(f, n));
  return pts;
}

// The skin's triangles that close the lips' hole (a coarse face's: its lips' inner edge
// joined to the mouth's corners or to a vertex deep behind them, so that the open jaw
// stretches them across the opening), and a fine mesh's inner lip walls near the contour:
// every corner on the inner lips' contour (within half a millimetre of the polyline through
// 2.5 2.7 2.2 2.6 2.4, or 2.5 2.9 2.3 2.8 2.4) or deep behind it (3 mm or more behind the
// lips, within the mouth), one at least on the contour, and an edge longer than
// `longer_than` times half the mouth's width. At 0.3 they are the triangles
// shade_mouth_closure darkens (a fine mesh's lips, whose triangles along the contour are
// small, are not among them: the procedural head's lips got a dark band at neutral). At
// 0.6 they span the opening and are taken out of the skin when the cavity is added
// (open_mouth_closure): the coarse face's seven, whose longest edges are 0.97 to 2.05 of
// it (the skin-only procedural head's walls there: 0.30 to 0.43). Shaded and kept, they
// were an opaque dark sheet across the open mouth in front of the teeth, and the teeth,
// kept clear of them, were pushed 22 mm behind the lips (the coarse face at viseme aa: a
// dark red trapezoid and no teeth).
std::vector<uint32_t> mouth_closure(const FaceModel& f, const MouthFit& a, const Scale& s,
                                    double longer_than) {
  const std::vector<Vec3> upper = contour_of(f, {"2.5", "2.7", "2.2", "2.6", "2.4"});
  const std::vector<Vec3> lower = contour_of(f, {"2.5", "2.9", "2.3", "2.8", "2.4"});
  // 0: neither, 1: on the contour, 2: deep behind it.
  const auto kind = [&](uint32_t v) {
    const Vec3 q = vertex(f.positions, v);
    if (std::min(polyline_distance(q, upper), polyline_distance(q, lower)) < 0.5 * s.w) return 1;
    if (q[2] < a.z_lips - 3 * s.w && std::abs(q[0]) < 1.2 * a.half_w &&
        std::abs(q[1] - a.y_slit) < 12 * s.h)
      return 2;
    return 0;
  };
  std::vector<uint32_t> out;
  for (const Part& part : f.parts) {
    if (part.kind != PartKind::kSkin) continue;
    std::vector<int> kinds(part.vertex_count, -1);
    const auto kind_of = [&](uint32_t v) {
      int& k = kinds[v - part.first_vertex];
      if (k < 0) k = kind(v);
      return k;
    };
    for (uint32_t t = part.first_triangle; t < part.first_triangle + part.triangle_count; ++t) {
      const uint32_t* c = &f.triangles[3 * size_t{t}];
      bool inside = true, on_contour = false;
      for (int k = 0; k < 3; ++k) {
        if (c[k] < part.first_vertex || c[k] >= part.first_vertex + part.vertex_count) {
          inside = false;
          break;
        }
        const int kk = kind_of(c[k]);
        inside &= kk > 0;
        on_contour |= kk == 1;
      }
      if (!inside || !on_contour) continue;
      double longest = 0;
      for (int k = 0; k < 3; ++k)
        longest = std::max(longest,
                           norm(vertex(f.positions, c[k]) - vertex(f.positions, c[(k + 1) % 3])));
      if (longest > longer_than * a.half_w) out.push_back(t);
    }
  }
  return out;
}

// Gives the corners of the triangles mouth_closure(0.3) finds the cavity's colours, dark
// red on the contour, nearly black behind: skin-coloured, they read as a white lip with a
// slit over it in the open mouth.
void shade_mouth_closure(FaceModel& f, const MouthFit& a, const Scale& s) {
  const std::vector<Vec3> upper = contour_of(f, {"2.5", "2.7", "2.2", "2.6", "2.4"});
  const std::vector<Vec3> lower = contour_of(f, {"2.5", "2.9", "2.3", "2.8", "2.4"});
  for (uint32_t t : mouth_closure(f, a, s, 0.3))
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = f.triangles[3 * size_t{t} + k];
      const Vec3 q = vertex(f.positions, v);
      const bool on =
          std::min(polyline_distance(q, upper), polyline_distance(q, lower)) < 0.5 * s.w;
      const Rgba col = on ? kCavityIn : kCavityDeep;
      std::copy(col.begin(), col.begin() + 3, &f.colors[4 * size_t{v}]);
    }
}

// Takes the triangles `closure` (ascending) out of f.triangles and out of their parts'
// ranges; the vertices stay.
void open_mouth_closure(FaceModel& f, const std::vector<uint32_t>& closure) {
  if (closure.empty()) return;
  std::vector<char> drop(f.triangle_count(), 0);
  for (uint32_t t : closure) drop[t] = 1;
  std::vector<uint32_t> kept;
  kept.reserve(f.triangles.size() - 3 * closure.size());
  for (size_t t = 0; t < f.triangle_count(); ++t)
    if (!drop[t]) kept.insert(kept.end(), &f.triangles[3 * t], &f.triangles[3 * t] + 3);
  for (Part& p : f.parts) {
    uint32_t before = 0, within = 0;
    for (uint32_t t : closure) {
      before += t < p.first_triangle ? 1 : 0;
      within += t >= p.first_triangle && t < p.first_triangle + p.triangle_count ? 1 : 0;
    }
    p.first_triangle -= before;
    p.triangle_count -= within;
  }
  f.triangles = std::move(kept);
}

// See-through: looking back through the lips' opening, no skin or other surface faces the
// viewer from 5 to 148 mm behind the lips (a mouth interior, a cavity part or a throat
// would; the default head's throat is 100 mm back): the first wall met is the inside of
// the back of the head, or nothing.
bool mouth_is_see_through(const MouthFit& a, const Scale& s, const Surface& surf) {
  const Vec3 dir{0, 0, -1};
  int open = 0, rays = 0;
  for (double fx : {0.0, -0.3, 0.3}) {
    const Vec3 o{fx * a.half_w, a.y_slit, a.z_lips + 2 * s.w};
    ++rays;
    if (!surf.facing_hit(o, dir, 7 * s.w, 150 * s.w)) ++open;
  }
  return 2 * open > rays;
}

// ---- adding parts --------------------------------------------------------------------

Status append_part(FaceModel& f, const std::string& name, PartKind kind, const Mesh& m,
                   const std::vector<Region>& regions, std::vector<std::string>& added) {
  if (f.parts.size() >= std::numeric_limits<uint16_t>::max())
    return make_error(ErrorKind::kLimitExceeded, "too many parts to add \"" + name + "\"",
                      Location{f.source, -1, -1, -1, {}});
  if (f.vertex_count() + m.p.size() > std::numeric_limits<uint32_t>::max() / 2)
    return make_error(ErrorKind::kLimitExceeded, "too many vertices to add \"" + name + "\"",
                      Location{f.source, -1, -1, -1, {}});
  // Unique among the parts: "mouth", else "mouth_completed", "mouth_completed2", ...
  std::string unique = name;
  for (int k = 1;; ++k) {
    bool taken = false;
    for (const Part& p : f.parts) taken |= p.name == unique;
    if (!taken) break;
    unique = name + "_completed" + (k > 1 ? std::to_string(k) : "");
  }
  Part part;
  part.name = unique;
  part.kind = kind;
  part.first_vertex = static_cast<uint32_t>(f.vertex_count());
  part.vertex_count = static_cast<uint32_t>(m.p.size());
  part.first_triangle = static_cast<uint32_t>(f.triangle_count());
  part.triangle_count = static_cast<uint32_t>(m.t.size());
  const auto pi = static_cast<uint16_t>(f.parts.size());
  for (size_t v = 0; v < m.p.size(); ++v) {
    f.positions.insert(f.positions.end(),
                       {static_cast<float>(m.p[v][0]), static_cast<float>(m.p[v][1]),
                        static_cast<float>(m.p[v][2])});
    f.colors.insert(f.colors.end(), m.c[v].begin(), m.c[v].end());
    f.uvs.insert(f.uvs.end(), {0.0f, 0.0f});
    f.vertex_part.push_back(pi);
    f.vertex_region.push_back(regions[v]);
  }
  for (const auto& t : m.t)
    for (uint32_t v : t) f.triangles.push_back(v + part.first_vertex);
  added.push_back(unique);
  f.parts.push_back(std::move(part));
  return {};
}

void set_fp(FaceModel& f, std::string_view name, uint32_t global_vertex) {
  FeaturePoint& p = f.feature_points[static_cast<size_t>(*fapu::feature_point_index(name))];
  p.present = true;
  p.vertex = static_cast<int32_t>(global_vertex);
}

}  // namespace

Result<std::vector<std::string>> complete_face(FaceModel& f, const CompleteOptions& o) {
  std::vector<std::string> added;
  const auto warn = [&](const std::string& what, const std::string& why) {
    if (o.warn) o.warn(f.source + ": not completed with " + what + ": " + why);
  };
  const bool want_mouth = o.teeth || o.tongue || o.mouth;
  const bool fapus = f.fapus.mw > 0 && f.fapus.mns > 0 && f.fapus.irisd > 0;
  if (f.vertex_region.size() != f.vertex_count() || f.vertex_part.size() != f.vertex_count() ||
      f.colors.size() != 4 * f.vertex_count() || f.uvs.size() != 2 * f.vertex_count())
    return make_error(ErrorKind::kInvalid, "complete_face: the face's arrays are inconsistent",
                      Location{f.source, -1, -1, -1, {}});
  if (!fapus) {
    if (o.warn && (o.eyes || want_mouth))
      o.warn(f.source + ": nothing completed: the face has no FAPUs (missing feature points)");
    return added;
  }
  const Scale s{f.fapus.mw * 1024 / 50, f.fapus.mns * 1024 / 18};

  // Eyes.
  const PartKind eye_kind[2] = {PartKind::kEyeLeft, PartKind::kEyeRight};
  const Region eye_region[2] = {Region::kEyeballLeft, Region::kEyeballRight};
  for (int side = 0; side < 2 && o.eyes; ++side) {
    if (f.find_part(eye_kind[side]) >= 0) continue;
    const std::string name = side == 0 ? "eye_left" : "eye_right";
    EyeFit e;
    std::string why;
    if (!fit_eye(f, side, s, e, why)) {
      warn(name, why);
      continue;
    }
    if (!eye_is_hole(f, side, e)) continue;  // painted or closed: nothing to fill
    const Mesh m = make_eyeball(e);
    const auto first = static_cast<uint32_t>(f.vertex_count());
    if (Status st = append_part(f, name, eye_kind[side], m,
                                std::vector<Region>(m.p.size(), eye_region[side]), added);
        !st.ok())
      return st.error();
    set_fp(f, side == 0 ? "3.5" : "3.6", first);  // the iris disc's centre: the pupil
  }

  // The mouth: teeth, tongue and cavity share the fit.
  MouthFit a;
  bool mouth_ok = want_mouth;
  if (want_mouth) {
    for (const char* n : {"2.2", "2.3", "2.4", "2.5"})
      if (!has_fp(f, n)) {
        mouth_ok = false;
        warn("the mouth's parts", std::string("feature point ") + n + " is missing");
        break;
      }
  }
  if (mouth_ok) {
    a.upper_inner = fp_pos(f, "2.2");
    a.lower_inner = fp_pos(f, "2.3");
    a.y_slit = 0.5 * (a.upper_inner[1] + a.lower_inner[1]);
    a.z_lips = std::max(a.upper_inner[2], a.lower_inner[2]);
    a.half_w = 0.5 * std::abs(fp_pos(f, "2.4")[0] - fp_pos(f, "2.5")[0]);
    if (!(a.half_w > 0)) a.half_w = 0.5 * f.fapus.mw * 1024 * 0.8;
    const Vec3 lo{-2.5 * a.half_w - 30 * s.w, a.y_slit - 45 * s.h, a.z_lips - 150 * s.w};
    const Vec3 hi{2.5 * a.half_w + 30 * s.w, a.y_slit + 35 * s.h, a.z_lips + 15 * s.w};
    // A see-through mouth gets the cavity; the skin's triangles spanning its lips' hole, if
    // any, are taken out first (the teeth are fitted to the skin without them).
    const bool see_through = o.mouth && mouth_is_see_through(a, s, Surface(f, lo, hi));
    if (see_through) open_mouth_closure(f, mouth_closure(f, a, s, 0.6));
    const Surface surf(f, lo, hi);
    const Vec3 inside{0, a.y_slit, a.z_lips - 12 * s.w};
    const double margin = 1.0 * s.w;
    // Teeth: moved back and narrowed until no crown touches the skin.
    const bool need_upper = o.teeth && f.find_part(PartKind::kTeethUpper) < 0;
    const bool need_lower = o.teeth && f.find_part(PartKind::kTeethLower) < 0;
    double back = 0, narrow = 1;
    if (need_upper || need_lower) {
      Teeth up, low;
      bool fits = false;
      for (int iter = 0; iter < 16; ++iter) {
        up = make_teeth(a, s, true, back, narrow);
        low = make_teeth(a, s, false, back, narrow);
        int64_t hit = need_upper ? first_collision(up.mesh, surf, inside, margin, 3) : -1;
        const Mesh* where = &up.mesh;
        if (hit < 0 && need_lower) {
          hit = first_collision(low.mesh, surf, inside, margin, 3);
          where = &low.mesh;
        }
        if (hit < 0) {
          fits = true;
          break;
        }
        const Vec3 q = where->p[static_cast<size_t>(hit)];
        if (std::abs(q[0]) > 0.55 * a.half_w && narrow > 0.6)
          narrow *= 0.93;
        else
          back += 1.5 * s.w;
      }
      if (!fits)
        if (o.warn)
          o.warn(f.source +
                 ": the completed teeth come within a millimetre of the skin: no place behind the "
                 "lips clears it");
      for (int u = 0; u < 2; ++u) {
        if (!(u == 0 ? need_upper : need_lower)) continue;
        const Teeth& t = u == 0 ? up : low;
        const auto first = static_cast<uint32_t>(f.vertex_count());
        if (Status st =
                append_part(f, u == 0 ? "teeth_upper" : "teeth_lower",
                            u == 0 ? PartKind::kTeethUpper : PartKind::kTeethLower, t.mesh,
                            std::vector<Region>(t.mesh.p.size(),
                                                u == 0 ? Region::kTeethUpper : Region::kTeethLower),
                            added);
            !st.ok())
          return st.error();
        const char* top = u == 0 ? "9.8" : "9.11";
        const char* bottom = u == 0 ? "9.10" : "9.9";
        if (fp_free(f, top)) set_fp(f, top, first + t.mid_top);
        if (fp_free(f, bottom)) set_fp(f, bottom, first + t.mid_bottom);
      }
    }
    // Tongue: shrunk until it stays inside.
    if (o.tongue && f.find_part(PartKind::kTongue) < 0) {
      Tongue t;
      double size = 1;
      for (int iter = 0; iter < 10; ++iter) {
        t = make_tongue(a, s, back, size);
        if (first_collision(t.mesh, surf, inside, margin, 2) < 0) break;
        size *= 0.9;
      }
      const auto first = static_cast<uint32_t>(f.vertex_count());
      if (Status st = append_part(f, "tongue", PartKind::kTongue, t.mesh,
                                  std::vector<Region>(t.mesh.p.size(), Region::kTongue), added);
          !st.ok())
        return st.error();
      if (fp_free(f, "6.1")) set_fp(f, "6.1", first + t.tip);
      if (fp_free(f, "6.2")) set_fp(f, "6.2", first + t.body);
      if (fp_free(f, "6.3")) set_fp(f, "6.3", first + t.left);
      if (fp_free(f, "6.4")) set_fp(f, "6.4", first + t.right);
    }
    // The cavity.
    if (see_through) {
      std::vector<char> lower;
      const Mesh m = make_cavity(a, s, surf, lower);
      // Each vertex moves as the skin nearest to it does (its region's DFFD): the floor
      // with the lower lip and chin, the walls with the cheeks. (Carried rigidly by the
      // jaw, the floor came out through the cheeks below the mouth's corners.)
      std::vector<Region> regions(m.p.size(), Region::kRemainder);
      const Part& skin = f.parts[static_cast<size_t>(std::max(f.find_part(PartKind::kSkin), 0))];
      for (size_t v = 0; v < m.p.size(); ++v) {
        double best = std::numeric_limits<double>::max();
        for (uint32_t w = skin.first_vertex; w < skin.first_vertex + skin.vertex_count; ++w) {
          const Vec3 q = vertex(f.positions, w);
          const double d = dot(q - m.p[v], q - m.p[v]);
          if (d < best) best = d, regions[v] = f.vertex_region[w];
        }
        // Below the slit nothing of the mouth's floor may stay with the upper lip.
        if (lower[v] && regions[v] == Region::kUpperMouth) regions[v] = Region::kLowerMouth;
      }
      if (Status st = append_part(f, "mouth", PartKind::kOther, m, regions, added); !st.ok())
        return st.error();
      compute_normals(f);  // the skin's (the parts just added have none yet)
      shade_inner_lip_walls(f, a, s);
      shade_mouth_closure(f, a, s);
    }
  }

  if (!added.empty()) {
    update_feature_point_positions(f);
    compute_normals(f);
    update_topology(f);
  }
  return added;
}

}  // namespace m4face::face
