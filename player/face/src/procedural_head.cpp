// The procedural test head. The skin is the zero set of a smooth signed-distance function
// (a smooth union of ellipsoids: cranium, face, jaw, chin, neck, brows, cheekbones, ears,
// nose, lips, eyelid spheres), sampled on a latitude-longitude grid of rays from a centre
// in the head: so it is one grid, manifold, star-shaped. Slits along grid rows open the
// mouth and the eyes: the row's vertices between the corners are duplicated (upper and
// lower copy), and the skin on either side is pushed apart (the lips translate, the lids
// rotate about the eyeball centre like real lids). Feature points are picked by
// construction: the slit vertices give the inner lip and lid contours and the eye corners,
// the rest are the vertices nearest to designed anatomical targets.
#include "m4face/face/procedural_head.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "m4face/face/geometry.h"
#include "m4face/face/regions.h"
#include "m4face/face/vec3.h"

namespace m4face::face {
namespace {

constexpr double kPi = std::numbers::pi;

// Geometry of the design, millimetres.
constexpr Vec3 kRayCentre{0, -40, 0};
constexpr double kEyeX = 31, kEyeY = 0, kEyeZ = 68, kEyeRadius = 12, kLidRadius = 13.3;
constexpr double kMouthCornerX = 22;                  // inner lip corners 2.4 / 2.5
constexpr double kEyeInnerX = 18.5, kEyeOuterX = 44;  // 3.11 and 3.7
constexpr int kRowsBelowMouth = 15;                   // rows from the neck stump up to the mouth
constexpr double kLipGap = 1.4;                       // neutral opening between the inner lip lines
constexpr double kUpperLidAngle = 27 * kPi / 180, kLowerLidAngle = 22 * kPi / 180;

// Approximate ellipsoid distance (Quilez): exact on the surface, good enough near it.
double ellipsoid(Vec3 p, Vec3 c, Vec3 r) {
  const Vec3 q = p - c;
  const Vec3 a{q[0] / r[0], q[1] / r[1], q[2] / r[2]};
  const Vec3 b{q[0] / (r[0] * r[0]), q[1] / (r[1] * r[1]), q[2] / (r[2] * r[2])};
  const double k0 = norm(a), k1 = norm(b);
  if (k1 < 1e-12) return -std::min({r[0], r[1], r[2]});
  return k0 * (k0 - 1.0) / k1;
}
double smin(double a, double b, double k) {
  const double h = std::clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
  return b + (a - b) * h - k * h * (1.0 - h);
}
double smax(double a, double b, double k) {
  return -smin(-a, -b, k);
}

double head_sdf(Vec3 p) {
  double d = ellipsoid(p, {0, 18, -12}, {74, 92, 98});          // cranium
  d = smin(d, ellipsoid(p, {0, -28, 20}, {62, 66, 68}), 18);    // face
  d = smin(d, ellipsoid(p, {0, -72, 22}, {53, 42, 58}), 16);    // jaw
  d = smin(d, ellipsoid(p, {0, -101, 60}, {21, 16, 18}), 10);   // chin
  d = smin(d, ellipsoid(p, {0, -150, -15}, {50, 85, 54}), 20);  // neck
  d = smin(d, ellipsoid(p, {0, 17, 70}, {54, 12, 20}), 14);     // brow ridge
  d = smin(d, ellipsoid(p, {0, -18, 86}, {8.5, 26, 11}), 6);    // nose bridge
  d = smin(d, ellipsoid(p, {0, -37, 97}, {10, 9, 9}), 6);       // nose tip
  d = smin(d, ellipsoid(p, {0, -58.5, 84}, {25, 6.5, 8}), 4);   // upper lip
  d = smin(d, ellipsoid(p, {0, -70, 82}, {23, 7, 8}), 4);       // lower lip
  for (double s : {-1.0, 1.0}) {
    d = smin(d, ellipsoid(p, {s * 44, -20, 56}, {20, 13, 18}), 10);          // cheekbone
    d = smin(d, ellipsoid(p, {s * 72, -18, -8}, {9, 30, 16}), 6);            // ear
    d = smin(d, ellipsoid(p, {s * 11, -40, 88}, {7, 6, 7}), 4);              // nostril wing
    d = smax(d, -ellipsoid(p, {s * kEyeX, 2, 86}, {15, 11, 11}), 8);         // eye socket
    d = smin(d, norm(p - Vec3{s * kEyeX, kEyeY, kEyeZ}) - kLidRadius, 2.5);  // eyelids
  }
  return d;
}

// The outermost surface point on the ray from kRayCentre along dir (unit).
Vec3 surface_on_ray(Vec3 dir) {
  double t_out = 400, t = 400;
  double d = head_sdf(kRayCentre + dir * t);
  while (d > 0 && t > 0) {
    t_out = t;
    t -= std::clamp(0.6 * d, 0.25, 8.0);
    d = head_sdf(kRayCentre + dir * t);
  }
  double t_in = std::max(t, 0.0);
  for (int i = 0; i < 40; ++i) {
    const double m = 0.5 * (t_in + t_out);
    (head_sdf(kRayCentre + dir * m) > 0 ? t_out : t_in) = m;
  }
  return kRayCentre + dir * (0.5 * (t_in + t_out));
}
Vec3 surface_toward(Vec3 p) {
  return surface_on_ray(normalize(p - kRayCentre));
}

// 1 at t = 0.5, falling to 0 at the corners t = 0 and 1; 0 outside.
double almond(double x, double x0, double x1) {
  const double t = (x - x0) / (x1 - x0);
  return (t > 0 && t < 1) ? std::sin(kPi * t) : 0.0;
}
// 1 at d = 0 falling smoothly to 0 at d = range.
double falloff(double d, double range) {
  if (d >= range) return 0.0;
  const double u = d / range;
  return (1 - u) * (1 - u) * (1 + 2 * u);
}

// Rotates p about the x axis through centre so that a point in front moves up by angle.
Vec3 rotate_up(Vec3 p, Vec3 centre, double angle) {
  const Vec3 q = p - centre;
  const double c = std::cos(angle), s = std::sin(angle);
  return centre + Vec3{q[0], q[1] * c + q[2] * s, -q[1] * s + q[2] * c};
}

struct Rgb {
  float r, g, b;
};
constexpr Rgb kSkin{0.86f, 0.67f, 0.56f}, kLip{0.74f, 0.42f, 0.42f}, kLipInner{0.62f, 0.30f, 0.31f},
    kSclera{0.93f, 0.91f, 0.88f}, kIris{0.30f, 0.43f, 0.55f}, kLimbus{0.18f, 0.22f, 0.28f},
    kPupil{0.04f, 0.04f, 0.05f}, kTeeth{0.95f, 0.93f, 0.85f}, kTongue{0.78f, 0.40f, 0.42f},
    kMouth{0.40f, 0.13f, 0.14f};

class Builder {
 public:
  explicit Builder(FaceModel& f) : f_(f) {}

  void begin_part(std::string name, PartKind kind) {
    Part p;
    p.name = std::move(name);
    p.kind = kind;
    p.first_vertex = static_cast<uint32_t>(f_.vertex_count());
    p.first_triangle = static_cast<uint32_t>(f_.triangle_count());
    f_.parts.push_back(std::move(p));
  }
  void end_part() {
    Part& p = f_.parts.back();
    p.vertex_count = static_cast<uint32_t>(f_.vertex_count()) - p.first_vertex;
    p.triangle_count = static_cast<uint32_t>(f_.triangle_count()) - p.first_triangle;
  }
  uint32_t vertex(Vec3 p, Rgb c) {
    const auto i = static_cast<uint32_t>(f_.vertex_count());
    for (double v : {p[0], p[1], p[2]}) f_.positions.push_back(static_cast<float>(v));
    for (float v : {c.r, c.g, c.b, 1.0f}) f_.colors.push_back(v);
    f_.uvs.push_back(0);
    f_.uvs.push_back(0);
    f_.vertex_part.push_back(static_cast<uint16_t>(f_.parts.size() - 1));
    return i;
  }
  Vec3 pos(uint32_t i) const {
    return {f_.positions[3 * i], f_.positions[3 * i + 1], f_.positions[3 * i + 2]};
  }
  // A triangle whose normal faces along `outward` (the winding is fixed to match).
  void triangle(uint32_t a, uint32_t b, uint32_t c, Vec3 outward) {
    if (a == b || b == c || a == c) return;
    const Vec3 n = cross(pos(b) - pos(a), pos(c) - pos(a));
    if (dot(n, outward) < 0) std::swap(b, c);
    f_.triangles.insert(f_.triangles.end(), {a, b, c});
  }
  // A triangle wound a-b-c, or a-c-b when flip.
  void triangle_wound(uint32_t a, uint32_t b, uint32_t c, bool flip) {
    if (a == b || b == c || a == c) return;
    if (flip) std::swap(b, c);
    f_.triangles.insert(f_.triangles.end(), {a, b, c});
  }
  void quad_wound(uint32_t a, uint32_t b, uint32_t c, uint32_t d, bool flip) {
    if (norm(pos(a) - pos(c)) <= norm(pos(b) - pos(d))) {
      triangle_wound(a, b, c, flip);
      triangle_wound(a, c, d, flip);
    } else {
      triangle_wound(a, b, d, flip);
      triangle_wound(b, c, d, flip);
    }
  }
  // Quad a-b-c-d (a ring order), split along the shorter diagonal.
  void quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d, Vec3 outward) {
    if (norm(pos(a) - pos(c)) <= norm(pos(b) - pos(d))) {
      triangle(a, b, c, outward);
      triangle(a, c, d, outward);
    } else {
      triangle(a, b, d, outward);
      triangle(b, c, d, outward);
    }
  }

 private:
  FaceModel& f_;
};

void set_fp(FaceModel& f, std::string_view name, uint32_t vertex) {
  FeaturePoint& fp = f.feature_points[static_cast<size_t>(*fapu::feature_point_index(name))];
  fp.present = true;
  fp.vertex = static_cast<int32_t>(vertex);
}
void set_fp_position(FaceModel& f, std::string_view name, Vec3 p) {
  FeaturePoint& fp = f.feature_points[static_cast<size_t>(*fapu::feature_point_index(name))];
  fp.present = true;
  fp.vertex = -1;
  fp.position = {p[0], p[1], p[2]};
}

// A slit along grid row `row` between columns lo and hi (the corners, shared).
struct Slit {
  int row = 0, lo = 0, hi = 0;
};

struct Skin {
  std::vector<double> rows;  // elevation angles, ascending
  std::vector<double> cols;  // azimuths in (-pi, pi], ascending
  std::vector<Vec3> grid;    // rows x cols surface points before the openings
  int mid = 0;               // the column of azimuth 0 (the midline)
  Vec3 at(int i, int j) const {
    return grid[static_cast<size_t>(i) * cols.size() + static_cast<size_t>(j)];
  }
};

Skin sample_skin() {
  Skin s;
  // Rows: the mouth row and the eye row are exact grid rows, ten steps apart.
  const auto elevation = [](Vec3 p) {
    const Vec3 q = p - kRayCentre;
    return std::atan2(q[1], std::hypot(q[0], q[2]));
  };
  const double phi_mouth = elevation(surface_toward({0, -64, 90}));
  const double phi_eye = elevation(surface_toward({kEyeX, kEyeY, 90}));
  const double step = (phi_eye - phi_mouth) / 10;
  for (int k = -kRowsBelowMouth; k <= 19; ++k) s.rows.push_back(phi_mouth + k * step);
  for (double deg : {68.0, 75.0, 82.0}) s.rows.push_back(deg * kPi / 180);
  // Columns: fine on the face, coarse behind; symmetric about 0 with 0 and pi included.
  std::vector<double> half;
  for (int k = 1; k <= 16; ++k) half.push_back(0.065 * k);
  const double back_step = (kPi - half.back()) / 6;
  for (int k = 1; k <= 6; ++k) half.push_back(0.065 * 16 + back_step * k);
  for (auto it = half.rbegin() + 1; it != half.rend(); ++it) s.cols.push_back(-*it);
  s.mid = static_cast<int>(s.cols.size());
  s.cols.push_back(0);
  s.cols.insert(s.cols.end(), half.begin(), half.end());  // ends with pi
  for (double phi : s.rows)
    for (double th : s.cols)
      s.grid.push_back(surface_on_ray(
          {std::cos(phi) * std::sin(th), std::sin(phi), std::cos(phi) * std::cos(th)}));
  return s;
}

// The front-facing column of `row` whose vertex is nearest to x.
int nearest_col(const Skin& s, int row, double x) {
  int best = s.mid;
  for (int j = 0; j < static_cast<int>(s.cols.size()); ++j)
    if (s.at(row, j)[2] > 0 && std::abs(s.at(row, j)[0] - x) < std::abs(s.at(row, best)[0] - x))
      best = j;
  return best;
}

// Index of the vertex nearest to p among [first, last).
uint32_t nearest_vertex(const Builder& b, uint32_t first, uint32_t last, Vec3 p) {
  uint32_t best = first;
  double best_d = std::numeric_limits<double>::max();
  for (uint32_t i = first; i < last; ++i) {
    const double d = norm(b.pos(i) - p);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

void build_skin(FaceModel& f, Builder& b) {
  const Skin s = sample_skin();
  const int nr = static_cast<int>(s.rows.size()), nc = static_cast<int>(s.cols.size());
  const int mouth_row = kRowsBelowMouth, eye_row = kRowsBelowMouth + 10;
  const Slit mouth{mouth_row, nearest_col(s, mouth_row, -kMouthCornerX),
                   nearest_col(s, mouth_row, kMouthCornerX)};
  const Slit eye_l{eye_row, nearest_col(s, eye_row, kEyeInnerX),
                   nearest_col(s, eye_row, kEyeOuterX)};
  const Slit eye_r{eye_row, nearest_col(s, eye_row, -kEyeOuterX),
                   nearest_col(s, eye_row, -kEyeInnerX)};
  const Slit* slits[] = {&mouth, &eye_l, &eye_r};
  const auto in_slit = [&](int i, int j) {
    for (const Slit* sl : slits)
      if (i == sl->row && j > sl->lo && j < sl->hi) return true;
    return false;
  };
  const double mx0 = s.at(mouth_row, mouth.lo)[0], mx1 = s.at(mouth_row, mouth.hi)[0];
  const double lx0 = s.at(eye_row, eye_l.lo)[0], lx1 = s.at(eye_row, eye_l.hi)[0];

  // side: +1 above the slits' row (or the upper copy), -1 below, 0 on the row itself.
  const auto opened = [&](int i, int j, int side) {
    Vec3 p = s.at(i, j);
    const double dm = std::abs(p[1] - s.at(mouth_row, j)[1]);
    p[1] += side * 0.5 * kLipGap * almond(p[0], mx0, mx1) * falloff(dm, 10);
    for (double e : {-1.0, 1.0}) {
      const double w =
          almond(e * p[0], lx0, lx1) * falloff(std::abs(p[1] - s.at(eye_row, j)[1]), 16);
      if (w <= 0 || side == 0) continue;
      const double angle = side > 0 ? kUpperLidAngle : -kLowerLidAngle;
      p = rotate_up(p, {e * kEyeX, kEyeY, kEyeZ}, angle * w);
    }
    return p;
  };
  const auto side_of = [&](int i, int slit_row) {
    return i > slit_row ? 1 : (i < slit_row ? -1 : 0);
  };

  b.begin_part("skin", PartKind::kSkin);
  std::vector<uint32_t> upper(static_cast<size_t>(nr * nc)), lower(static_cast<size_t>(nr * nc));
  for (int i = 0; i < nr; ++i) {
    for (int j = 0; j < nc; ++j) {
      const size_t k = static_cast<size_t>(i * nc + j);
      // Rows between the mouth and the eyes open both ways: above the mouth, below the eyes.
      int side = 0;
      if (std::abs(s.at(i, j)[1] - s.at(mouth_row, j)[1]) <
          std::abs(s.at(i, j)[1] - s.at(eye_row, j)[1]))
        side = side_of(i, mouth_row);
      else
        side = side_of(i, eye_row);
      if (in_slit(i, j)) {
        upper[k] = b.vertex(opened(i, j, 1), kSkin);
        lower[k] = b.vertex(opened(i, j, -1), kSkin);
      } else {
        upper[k] = lower[k] = b.vertex(opened(i, j, side), kSkin);
      }
    }
  }
  const uint32_t pole = b.vertex(surface_on_ray({0, 1, 0}), kSkin);
  const auto up = [&](int i, int j) { return upper[static_cast<size_t>(i * nc + (j % nc))]; };
  const auto lo = [&](int i, int j) { return lower[static_cast<size_t>(i * nc + (j % nc))]; };
  // One winding for the whole grid (fixed by a quad on the face), so that folds of the
  // surface cannot flip single triangles.
  const Vec3 outward_at_mid =
      cross(b.pos(up(mouth_row - 1, s.mid + 1)) - b.pos(up(mouth_row - 1, s.mid)),
            b.pos(lo(mouth_row, s.mid)) - b.pos(up(mouth_row - 1, s.mid)));
  const bool flip = outward_at_mid[2] < 0;
  for (int i = 0; i + 1 < nr; ++i) {
    for (int j = 0; j < nc; ++j) {
      // Below a slit row the quads use its lower copies, above it the upper copies.
      const uint32_t a = up(i, j), bb = up(i, j + 1), c = lo(i + 1, j + 1), d = lo(i + 1, j);
      b.quad_wound(a, bb, c, d, flip);
    }
  }
  for (int j = 0; j < nc; ++j) b.triangle_wound(up(nr - 1, j), up(nr - 1, j + 1), pole, flip);

  // The lips roll into the mouth: two rings of vertices behind each inner lip line.
  std::vector<uint32_t> base_u, base_l, ring_u[2], ring_l[2];
  for (int j = mouth.lo; j <= mouth.hi; ++j) {
    const uint32_t bu = up(mouth_row, j), bl = lo(mouth_row, j);
    base_u.push_back(bu);
    base_l.push_back(bl);
    const double w = std::sqrt(almond(b.pos(bu)[0], mx0, mx1));
    for (int r = 0; r < 2; ++r) {
      const double depth = r == 0 ? 3.5 : 9.0, rise = r == 0 ? 1.5 : 4.0;
      // At the corners the two lips' rings start at the same place but stay separate
      // vertices, so that the corner vertex keeps one fan of triangles (manifold).
      ring_u[r].push_back(b.vertex(b.pos(bu) + Vec3{0, rise * w, -depth}, kLipInner));
      ring_l[r].push_back(b.vertex(b.pos(bl) + Vec3{0, -rise * w, -depth}, kLipInner));
    }
  }
  for (size_t j = 0; j + 1 < base_u.size(); ++j) {
    b.quad(base_u[j], base_u[j + 1], ring_u[0][j + 1], ring_u[0][j], {0, -1, 0.3});
    b.quad(ring_u[0][j], ring_u[0][j + 1], ring_u[1][j + 1], ring_u[1][j], {0, -1, 0.3});
    b.quad(base_l[j], base_l[j + 1], ring_l[0][j + 1], ring_l[0][j], {0, 1, 0.3});
    b.quad(ring_l[0][j], ring_l[0][j + 1], ring_l[1][j + 1], ring_l[1][j], {0, 1, 0.3});
  }
  b.end_part();
  const Part& skin = f.parts.back();
  const uint32_t s0 = skin.first_vertex, s1 = s0 + skin.vertex_count;

  // Lip colour on the vermilion: an ellipse around the slit.
  const double y_slit = s.at(mouth_row, s.mid)[1];
  for (uint32_t v = s0; v < s1; ++v) {
    const Vec3 p = b.pos(v);
    const double ry = p[1] > y_slit ? 7.5 : 9.5;
    if (p[2] > 60 &&
        std::pow(p[0] / (kMouthCornerX + 4), 2) + std::pow((p[1] - y_slit) / ry, 2) < 1 &&
        f.colors[4 * v] == kSkin.r) {
      f.colors[4 * v] = kLip.r;
      f.colors[4 * v + 1] = kLip.g;
      f.colors[4 * v + 2] = kLip.b;
    }
  }

  // Feature points on the slits: inner lip contour and eye corners / lid margins.
  const int mid = s.mid;
  const auto mouth_col = [&](double x) { return nearest_col(s, mouth_row, x); };
  set_fp(f, "2.2", up(mouth_row, mid));
  set_fp(f, "2.3", lo(mouth_row, mid));
  set_fp(f, "2.4", up(mouth_row, mouth.hi));
  set_fp(f, "2.5", up(mouth_row, mouth.lo));
  set_fp(f, "2.6", up(mouth_row, mouth_col(0.5 * mx1)));
  set_fp(f, "2.7", up(mouth_row, mouth_col(0.5 * mx0)));
  set_fp(f, "2.8", lo(mouth_row, mouth_col(0.5 * mx1)));
  set_fp(f, "2.9", lo(mouth_row, mouth_col(0.5 * mx0)));
  set_fp(f, "8.3", up(mouth_row, mouth.hi + 1));
  set_fp(f, "8.4", up(mouth_row, mouth.lo - 1));
  const int pupil_l = nearest_col(s, eye_row, kEyeX), pupil_r = nearest_col(s, eye_row, -kEyeX);
  set_fp(f, "3.1", up(eye_row, pupil_l));
  set_fp(f, "3.2", up(eye_row, pupil_r));
  set_fp(f, "3.3", lo(eye_row, pupil_l));
  set_fp(f, "3.4", lo(eye_row, pupil_r));
  set_fp(f, "3.7", up(eye_row, eye_l.hi));
  set_fp(f, "3.11", up(eye_row, eye_l.lo));
  set_fp(f, "3.8", up(eye_row, eye_r.hi));
  set_fp(f, "3.12", up(eye_row, eye_r.lo));

  // The rest: the skin vertex nearest to a designed target on the surface. Left side given,
  // right side mirrored; midline points have x = 0.
  struct Target {
    const char* left;
    const char* right;  // nullptr for midline points
    Vec3 p{};
    bool project = true;  // false: p is already on the surface (under the nose)
  };
  const double y_up = b.pos(up(eye_row, pupil_l))[1], y_lo = b.pos(lo(eye_row, pupil_l))[1];
  const Target targets[] = {
      {"2.1", nullptr, {0, -118, 55}},
      {"2.10", nullptr, {0, -104, 80}},
      {"2.11", "2.12", {14, -108, 70}},
      {"2.13", "2.14", {50, -88, -5}},
      {"3.13", "3.14", {kEyeX, y_up + 5, 85}},
      {"3.9", "3.10", {kEyeX, y_lo - 4, 85}},
      {"4.1", "4.2", {14, 19, 90}},
      {"4.3", "4.4", {30, 25, 90}},
      {"4.5", "4.6", {46, 18, 80}},
      {"5.1", "5.2", {40, -40, 80}},
      {"5.3", "5.4", {50, -18, 75}},
      {"8.1", nullptr, {0, -56, 95}},
      {"8.2", nullptr, {0, -75, 95}},
      {"8.5", "8.6", {12, -57, 95}},
      {"8.7", "8.8", {11, -73, 95}},
      {"8.10", "8.9", {5, -55.5, 95}},
      {"9.1", "9.2", {13, -41, 90}},
      {"9.3", nullptr, {0, -37, 110}},
      {"9.5", "9.4", {7, -45, 95}},
      {"9.7", "9.6", {7, 6, 90}},
      {"9.12", nullptr, {0, -14, 100}},
      {"9.13", "9.14", {8, -17, 95}},
      {"9.15", nullptr, {0, -46.5, 89}, false},
      {"10.1", "10.2", {78, 12, -10}},
      {"10.3", "10.4", {82, -18, -26}},
      {"10.5", "10.6", {76, -47, -6}},
      {"10.7", "10.8", {70, -44, 4}},
      {"10.9", "10.10", {70, 9, 4}},
      {"11.1", nullptr, {0, 66, 95}},
      {"11.3", "11.2", {40, 56, 80}},
      {"11.4", nullptr, {0, 200, -12}},
      {"11.6", nullptr, {0, 10, -200}},
  };
  for (const Target& t : targets) {
    const Vec3 m{-t.p[0], t.p[1], t.p[2]};
    set_fp(f, t.left, nearest_vertex(b, s0, s1, t.project ? surface_toward(t.p) : t.p));
    if (t.right) set_fp(f, t.right, nearest_vertex(b, s0, s1, t.project ? surface_toward(m) : m));
  }
}

void build_eye(FaceModel& f, Builder& b, double side) {
  const Vec3 c{side * kEyeX, kEyeY, kEyeZ};
  b.begin_part(side > 0 ? "eye_left" : "eye_right",
               side > 0 ? PartKind::kEyeLeft : PartKind::kEyeRight);
  const double rings_deg[] = {8, 18, 26, 32, 45, 65, 90, 115, 140, 160};
  constexpr int kSeg = 16;
  const uint32_t front = b.vertex(c + Vec3{0, 0, kEyeRadius}, kPupil);
  std::vector<uint32_t> ring;
  for (double deg : rings_deg) {
    const double a = deg * kPi / 180;
    const Rgb col = deg < 12 ? kPupil : deg < 29 ? kIris : deg < 40 ? kLimbus : kSclera;
    for (int k = 0; k < kSeg; ++k) {
      const double t = 2 * kPi * k / kSeg;
      ring.push_back(b.vertex(
          c + Vec3{std::sin(a) * std::cos(t), std::sin(a) * std::sin(t), std::cos(a)} * kEyeRadius,
          col));
    }
  }
  const uint32_t back = b.vertex(c + Vec3{0, 0, -kEyeRadius}, kSclera);
  const auto r = [&](size_t i, int k) { return ring[i * kSeg + static_cast<size_t>(k % kSeg)]; };
  const auto out = [&](uint32_t v) { return b.pos(v) - c; };
  const size_t nr = std::size(rings_deg);
  for (int k = 0; k < kSeg; ++k) {
    b.triangle(front, r(0, k), r(0, k + 1), {0, 0, 1});
    for (size_t i = 0; i + 1 < nr; ++i)
      b.quad(r(i, k), r(i, k + 1), r(i + 1, k + 1), r(i + 1, k),
             out(r(i, k)) + out(r(i + 1, k + 1)));
    b.triangle(r(nr - 1, k), back, r(nr - 1, k + 1), {0, 0, -1});
  }
  b.end_part();
  set_fp(f, side > 0 ? "3.5" : "3.6", front);
}

// A band of teeth along the dental arch z = z_front - k x^2, from y_bottom to y_top.
void build_teeth(FaceModel& f, Builder& b, bool upper_jaw, double z_front, double y_bottom,
                 double y_top) {
  b.begin_part(upper_jaw ? "teeth_upper" : "teeth_lower",
               upper_jaw ? PartKind::kTeethUpper : PartKind::kTeethLower);
  constexpr int kHalf = 6;
  constexpr double kHalfWidth = 22, kThickness = 6;
  const double k_arch = 22.0 / (kHalfWidth * kHalfWidth);
  struct Sample {
    uint32_t ft, fb, bt, bb;
    Vec3 n{}, t{};
  };
  std::vector<Sample> s;
  for (int i = -kHalf; i <= kHalf; ++i) {
    const double x = kHalfWidth * i / kHalf;
    const double z = z_front - k_arch * x * x;
    const Vec3 n = normalize(Vec3{2 * k_arch * x, 0, 1});
    const Vec3 t = normalize(Vec3{1, 0, -2 * k_arch * x});
    const Vec3 front{x, 0, z}, back = front - n * kThickness;
    s.push_back({b.vertex(front + Vec3{0, y_top, 0}, kTeeth),
                 b.vertex(front + Vec3{0, y_bottom, 0}, kTeeth),
                 b.vertex(back + Vec3{0, y_top, 0}, kTeeth),
                 b.vertex(back + Vec3{0, y_bottom, 0}, kTeeth), n, t});
  }
  for (size_t i = 0; i + 1 < s.size(); ++i) {
    const Sample &a = s[i], &c = s[i + 1];
    const Vec3 n = a.n + c.n;
    b.quad(a.ft, c.ft, c.fb, a.fb, n);
    b.quad(a.bt, c.bt, c.bb, a.bb, n * -1);
    b.quad(a.ft, c.ft, c.bt, a.bt, {0, 1, 0});
    b.quad(a.fb, c.fb, c.bb, a.bb, {0, -1, 0});
  }
  b.quad(s.front().ft, s.front().fb, s.front().bb, s.front().bt, s.front().t * -1);
  b.quad(s.back().ft, s.back().fb, s.back().bb, s.back().bt, s.back().t);
  b.end_part();
  const Sample& m = s[kHalf];
  if (upper_jaw) {
    set_fp(f, "9.8", m.ft);
    set_fp(f, "9.10", m.fb);
  } else {
    set_fp(f, "9.11", m.ft);
    set_fp(f, "9.9", m.fb);
  }
}

// An ellipsoid mesh with its poles on the z axis; rings at polar angles k*pi/rings.
// keep(p) drops vertices (and their triangles); outward_sign -1 makes it face inward.
struct Ellipsoid {
  Vec3 centre{}, radii{};
  double bottom_scale = 1;  // y radius factor for the lower half
};
std::vector<uint32_t> build_ellipsoid(Builder& b, const Ellipsoid& e, int rings, int seg, Rgb col,
                                      double outward_sign, double z_cut) {
  const auto point = [&](double a, double t) {
    const double y = std::sin(a) * std::sin(t);
    return e.centre + Vec3{e.radii[0] * std::sin(a) * std::cos(t),
                           e.radii[1] * y * (y < 0 ? e.bottom_scale : 1.0),
                           e.radii[2] * std::cos(a)};
  };
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> idx;  // poles first (front, back), then rings
  for (Vec3 p : {e.centre + Vec3{0, 0, e.radii[2]}, e.centre - Vec3{0, 0, e.radii[2]}})
    idx.push_back(p[2] <= z_cut ? b.vertex(p, col) : kNone);
  for (int i = 1; i < rings; ++i)
    for (int k = 0; k < seg; ++k) {
      const Vec3 p = point(kPi * i / rings, 2 * kPi * k / seg);
      idx.push_back(p[2] <= z_cut ? b.vertex(p, col) : kNone);
    }
  const auto r = [&](int i, int k) {
    return idx[2 + static_cast<size_t>((i - 1) * seg + k % seg)];
  };
  const auto tri = [&](uint32_t a, uint32_t c, uint32_t d) {
    if (a == kNone || c == kNone || d == kNone) return;
    const Vec3 m = (b.pos(a) + b.pos(c) + b.pos(d)) * (1.0 / 3);
    b.triangle(a, c, d, (m - e.centre) * outward_sign);
  };
  for (int k = 0; k < seg; ++k) {
    tri(idx[0], r(1, k), r(1, k + 1));
    for (int i = 1; i + 1 < rings; ++i) {
      tri(r(i, k), r(i, k + 1), r(i + 1, k + 1));
      tri(r(i, k), r(i + 1, k + 1), r(i + 1, k));
    }
    tri(idx[1], r(rings - 1, k), r(rings - 1, k + 1));
  }
  return idx;
}

}  // namespace

FaceModel make_procedural_head() {
  FaceModel f;
  f.name = "procedural";
  f.unit_mm = 1;
  Builder b(f);
  build_skin(f, b);
  build_eye(f, b, 1);
  build_eye(f, b, -1);

  const Vec3 lip_top = b.pos(static_cast<uint32_t>(f.feature_point("2.2")->vertex));
  const Vec3 lip_bot = b.pos(static_cast<uint32_t>(f.feature_point("2.3")->vertex));
  const double y_slit = 0.5 * (lip_top[1] + lip_bot[1]);
  const double z_front = lip_top[2] - 10;  // behind the lips' inner rings
  build_teeth(f, b, true, z_front, y_slit + 0.2, y_slit + 10);
  build_teeth(f, b, false, z_front, y_slit - 9.5, y_slit - 0.6);

  b.begin_part("tongue", PartKind::kTongue);
  constexpr int kTongueRings = 10, kTongueSeg = 12;
  const Ellipsoid tongue{{0, y_slit - 7, z_front - 26}, {16, 4.5, 18}, 0.6};
  const auto t = build_ellipsoid(b, tongue, kTongueRings, kTongueSeg, kTongue, 1, 1e9);
  b.end_part();
  const auto ring = [&](int i, int k) {
    return t[2 + static_cast<size_t>((i - 1) * kTongueSeg + k)];
  };
  set_fp(f, "6.1", t[0]);
  set_fp(f, "6.2", ring(kTongueRings / 2, kTongueSeg / 4));
  set_fp(f, "6.3", ring(kTongueRings / 2, 0));
  set_fp(f, "6.4", ring(kTongueRings / 2, kTongueSeg / 2));

  b.begin_part("mouth", PartKind::kOther);
  const Ellipsoid cavity{{0, y_slit - 2, z_front - 24}, {27, 17, 28}, 1};
  build_ellipsoid(b, cavity, 10, 14, kMouth, -1, z_front + 1);
  b.end_part();

  update_feature_point_positions(f);
  // Positions only: the top of the spine inside the neck, below the ears and behind the
  // jaw; the hair thickness over the top of the skull (the head has no hair part).
  const auto& ear_lobe = f.feature_point("10.5")->position;
  set_fp_position(f, "7.1", {0, ear_lobe.y - 12, -25});
  const auto& top = f.feature_point("11.4")->position;
  set_fp_position(f, "11.5", {top.x, top.y + 8, top.z});

  compute_normals(f);
  update_topology(f);
  // The design has every point the regions need; a failure here is a bug in this file.
  const Status st = compute_regions(f);
  if (!st.ok()) f.vertex_region.assign(f.vertex_count(), Region::kRemainder);
  auto fapus = fapu::compute_fapus(feature_point_set(f));
  if (fapus.ok()) f.fapus = fapus.value();
  return f;
}

}  // namespace m4face::face
