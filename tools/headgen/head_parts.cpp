// Procedural parts of the default head, fitted to its feature points. Units: metres.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <queue>
#include <stdexcept>

#include "head_source.h"
#include "m4face/face/geometry.h"
#include "m4face/face/topology.h"

namespace m4face::headgen {

uint32_t Mesh::add(Vec3 p, std::array<float, 4> c) {
  positions.push_back(p);
  colors.push_back(c);
  return static_cast<uint32_t>(positions.size() - 1);
}

void Mesh::triangle(uint32_t a, uint32_t b, uint32_t c, Vec3 outward) {
  if (a == b || b == c || a == c) return;
  const Vec3 n = cross(positions[b] - positions[a], positions[c] - positions[a]);
  if (dot(n, outward) < 0) std::swap(b, c);
  triangles.push_back({a, b, c});
}

void Mesh::quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d, Vec3 outward) {
  triangle(a, b, c, outward);
  triangle(a, c, d, outward);
}

std::vector<uint32_t> Mesh::flat_triangles() const {
  std::vector<uint32_t> flat;
  flat.reserve(3 * triangles.size());
  for (const auto& t : triangles) flat.insert(flat.end(), t.begin(), t.end());
  return flat;
}

std::vector<Vec3> Mesh::vertex_normals() const {
  // The project's one vertex-normal computation (face::smooth_normals), in double.
  std::vector<double> xyz(3 * positions.size()), n(3 * positions.size());
  for (size_t v = 0; v < positions.size(); ++v) face::store(positions[v], xyz, v);
  face::smooth_normals(std::span<const double>(xyz), flat_triangles(), std::span<double>(n));
  std::vector<Vec3> out(positions.size());
  for (size_t v = 0; v < positions.size(); ++v) out[v] = face::vertex(n, v);
  return out;
}

namespace {

constexpr double kPi = std::numbers::pi;
using Rgba = std::array<float, 4>;
constexpr Rgba kBrow{0.21f, 0.13f, 0.075f, 1}, kHair{0.22f, 0.15f, 0.10f, 1};

// Deterministic per-vertex jitter in [-1, 1] (hair and brow strands).
double jitter(uint32_t i) {
  uint32_t h = i * 2654435761u;
  h ^= h >> 15;
  h *= 2246822519u;
  h ^= h >> 13;
  return (h & 0xffff) / 32767.5 - 1.0;
}
Rgba shade(Rgba c, double f) {
  return {static_cast<float>(std::clamp(c[0] * f, 0.0, 1.0)),
          static_cast<float>(std::clamp(c[1] * f, 0.0, 1.0)),
          static_cast<float>(std::clamp(c[2] * f, 0.0, 1.0)), c[3]};
}
Rgba mix(Rgba a, Rgba b, double t) {
  t = std::clamp(t, 0.0, 1.0);
  return {static_cast<float>(a[0] + (b[0] - a[0]) * t),
          static_cast<float>(a[1] + (b[1] - a[1]) * t),
          static_cast<float>(a[2] + (b[2] - a[2]) * t), 1};
}

// The first intersection of the ray o + t d (t > 0) with the mesh, if any.
bool raycast(const Mesh& m, Vec3 o, Vec3 d, Vec3& hit, Vec3& normal) {
  double best = std::numeric_limits<double>::max();
  for (const auto& t : m.triangles) {
    const Vec3 a = m.positions[t[0]], e1 = m.positions[t[1]] - a, e2 = m.positions[t[2]] - a;
    const Vec3 p = cross(d, e2);
    const double det = dot(e1, p);
    if (std::abs(det) < 1e-14) continue;
    const Vec3 s = o - a;
    const double u = dot(s, p) / det;
    if (u < 0 || u > 1) continue;
    const Vec3 q = cross(s, e1);
    const double v = dot(d, q) / det;
    if (v < 0 || u + v > 1) continue;
    const double dist = dot(e2, q) / det;
    if (dist > 0 && dist < best) {
      best = dist;
      normal = normalize(cross(e1, e2), kZ);
    }
  }
  if (best == std::numeric_limits<double>::max()) return false;
  hit = o + d * best;
  if (dot(normal, d) > 0) normal = normal * -1;
  return true;
}

// Quadratic Bezier through p0, p1 (at t = 0.5) and p2.
Vec3 through3(Vec3 p0, Vec3 p1, Vec3 p2, double t) {
  const Vec3 c = p1 * 2 - (p0 + p2) * 0.5;
  return p0 * ((1 - t) * (1 - t)) + c * (2 * t * (1 - t)) + p2 * (t * t);
}

}  // namespace

Mesh clip(const Mesh& m, const std::vector<double>& field, std::vector<int64_t>* kept) {
  Mesh out;
  std::vector<int64_t> map(m.positions.size(), -1);
  for (size_t v = 0; v < m.positions.size(); ++v)
    if (field[v] >= 0) map[v] = out.add(m.positions[v], m.colors[v]);
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> cut;  // edge -> new vertex
  const auto edge_point = [&](uint32_t a, uint32_t b) {
    const auto key = std::minmax(a, b);
    auto it = cut.find({key.first, key.second});
    if (it != cut.end()) return it->second;
    const double t = field[a] / (field[a] - field[b]);
    const Vec3 p = m.positions[a] + (m.positions[b] - m.positions[a]) * t;
    const auto& ca = m.colors[a];
    const auto& cb = m.colors[b];
    std::array<float, 4> c{};
    for (int k = 0; k < 4; ++k) c[k] = static_cast<float>(ca[k] + (cb[k] - ca[k]) * t);
    const uint32_t id = out.add(p, c);
    cut.emplace(std::pair{key.first, key.second}, id);
    return id;
  };
  for (const auto& t : m.triangles) {
    // Sutherland-Hodgman against field >= 0, keeping the winding.
    std::vector<uint32_t> poly;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      const bool ia = field[a] >= 0, ib = field[b] >= 0;
      if (ia) poly.push_back(static_cast<uint32_t>(map[a]));
      if (ia != ib) poly.push_back(edge_point(a, b));
    }
    for (size_t k = 2; k < poly.size(); ++k)
      if (poly[0] != poly[k - 1] && poly[k - 1] != poly[k] && poly[0] != poly[k])
        out.triangles.push_back({poly[0], poly[k - 1], poly[k]});
  }
  if (kept) *kept = std::move(map);
  return out;
}

Mesh make_eyebrows(const Anchors& a, const Mesh& skin) {
  Mesh m;
  constexpr int kAlong = 20, kAcross = 4;
  for (const auto* brow : {&a.brow_left, &a.brow_right}) {
    const Vec3 inner = (*brow)[0], top = (*brow)[1], outer = (*brow)[2];
    std::vector<uint32_t> grid;
    for (int i = 0; i <= kAlong; ++i) {
      const double t = static_cast<double>(i) / kAlong;
      const Vec3 c = through3(inner, top, outer, t);
      // Thick near the head of the brow, thin at its tail; the lower edge follows the
      // curve. Wider than the hair itself: the texture's alpha draws the brow's outline
      // with soft edges inside the ribbon.
      const double width = 1.45 * (0.0068 * (1 - 0.55 * t) + 0.0014);
      for (int j = 0; j <= kAcross; ++j) {
        const double u = static_cast<double>(j) / kAcross;
        const Vec3 target = c + Vec3{0, (u - 0.3) * width, 0};
        Vec3 hit{}, n{};
        if (!raycast(skin, target + Vec3{0, 0, 0.08}, {0, 0, -1}, hit, n))
          hit = target, n = {0, 0, 1};
        const double lift = 0.0005 + 0.0004 * std::sin(kPi * u);
        grid.push_back(m.add(hit + n * lift, {1, 1, 1, 1}));
        m.uvs.push_back({static_cast<float>(t), static_cast<float>(u)});
      }
    }
    const auto g = [&](int i, int j) { return grid[static_cast<size_t>(i * (kAcross + 1) + j)]; };
    for (int i = 0; i < kAlong; ++i)
      for (int j = 0; j < kAcross; ++j) {
        const Vec3 n = normalize(cross(m.positions[g(i + 1, j)] - m.positions[g(i, j)],
                                       m.positions[g(i, j + 1)] - m.positions[g(i, j)]),
                                 kZ);
        // The ribbon faces forward (away from the skull).
        const Vec3 outward = n[2] >= 0 ? n : n * -1;
        m.quad(g(i, j), g(i + 1, j), g(i + 1, j + 1), g(i, j + 1), outward);
      }
  }
  return m;
}

namespace {

double hash_unit(uint32_t i) {
  uint32_t h = i * 2654435761u + 0x7f4a7c15u;
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return (h & 0xffffff) / 16777216.0;
}

double smooth01(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// A straight-alpha RGBA canvas in floats, painted with anti-aliased tapered strokes.
struct Canvas {
  int w, h;
  std::vector<float> rgba;
  Canvas(int width, int height, Rgba fill) : w(width), h(height), rgba(size_t(width) * height * 4) {
    for (size_t i = 0; i < rgba.size(); i += 4)
      for (int k = 0; k < 3; ++k) rgba[i + k] = fill[k];
    for (size_t i = 3; i < rgba.size(); i += 4) rgba[i] = 0;
  }
  // Composites colour c with coverage a over pixel (x, y).
  void over(int x, int y, Rgba c, double a) {
    if (x < 0 || y < 0 || x >= w || y >= h || a <= 0) return;
    float* p = &rgba[(size_t(y) * w + x) * 4];
    const double out = a + p[3] * (1 - a);
    for (int k = 0; k < 3; ++k) p[k] = static_cast<float>((c[k] * a + p[k] * p[3] * (1 - a)) / out);
    p[3] = static_cast<float>(out);
  }
  // A segment from (x0, y0) to (x1, y1), widths and opacities interpolated along it.
  void stroke(double x0, double y0, double x1, double y1, double w0, double w1, double a0,
              double a1, Rgba c) {
    const double r = 0.5 * std::max(w0, w1) + 1;
    const int bx0 = static_cast<int>(std::floor(std::min(x0, x1) - r)),
              bx1 = static_cast<int>(std::ceil(std::max(x0, x1) + r));
    const int by0 = static_cast<int>(std::floor(std::min(y0, y1) - r)),
              by1 = static_cast<int>(std::ceil(std::max(y0, y1) + r));
    const double dx = x1 - x0, dy = y1 - y0, len2 = std::max(dx * dx + dy * dy, 1e-12);
    for (int y = by0; y <= by1; ++y)
      for (int x = bx0; x <= bx1; ++x) {
        const double px = x + 0.5 - x0, py = y + 0.5 - y0;
        const double t = std::clamp((px * dx + py * dy) / len2, 0.0, 1.0);
        const double d = std::hypot(px - t * dx, py - t * dy);
        const double width = w0 + (w1 - w0) * t;
        // Thinner than a pixel: fainter rather than narrower.
        const double cov =
            std::clamp(0.5 * std::max(width, 1.0) + 0.5 - d, 0.0, 1.0) * std::min(width, 1.0);
        over(x, y, c, cov * (a0 + (a1 - a0) * t));
      }
  }
  // A curved strand: a quadratic Bezier from p0 through the control point to p2.
  void strand(double x0, double y0, double cx, double cy, double x2, double y2, double w0,
              double w1, double a0, double a1, Rgba c, int pieces = 4) {
    double px = x0, py = y0;
    for (int i = 1; i <= pieces; ++i) {
      const double t = double(i) / pieces, t0 = double(i - 1) / pieces;
      const double x = (1 - t) * (1 - t) * x0 + 2 * t * (1 - t) * cx + t * t * x2;
      const double y = (1 - t) * (1 - t) * y0 + 2 * t * (1 - t) * cy + t * t * y2;
      stroke(px, py, x, y, w0 + (w1 - w0) * t0, w0 + (w1 - w0) * t, a0 + (a1 - a0) * t0,
             a0 + (a1 - a0) * t, c);
      px = x, py = y;
    }
  }
  Image8 to_image() const {
    Image8 img{static_cast<uint32_t>(w), static_cast<uint32_t>(h),
               std::vector<uint8_t>(rgba.size())};
    for (size_t i = 0; i < rgba.size(); ++i)
      img.rgba[i] = static_cast<uint8_t>(std::lround(std::clamp(rgba[i], 0.0f, 1.0f) * 255));
    return img;
  }
};

}  // namespace

Image8 make_brow_texture() {
  constexpr int W = 512, H = 96;
  // The ribbon is about 48 mm long and 8 mm wide (make_eyebrows): pixels per mm.
  const double su = W / 48.0, sv = H / 8.5;
  const Rgba hair = kBrow;
  Canvas c(W, H, hair);
  // The brow's outline in (u, v): its lower and upper edge, fading in at the head and out
  // at the tail. Inside it: how dense the hair is.
  const auto lower = [](double u) { return 0.16 + 0.06 * smooth01(0.6, 1.0, u); };
  const auto upper = [](double u) { return 0.86 - 0.28 * smooth01(0.35, 1.0, u); };
  const auto density = [&](double u, double v) {
    const double soft = 0.09;
    const double across = smooth01(lower(u) - 0.02, lower(u) + soft, v) *
                          (1 - smooth01(upper(u) - soft, upper(u) + 0.02, v));
    // The head of the brow fades in over its first fifth, sparser toward the nose.
    return across * smooth01(0.0, 0.2, u) * (1 - smooth01(0.86, 1.0, u));
  };
  // A faint base under the hairs: skin seen through a brow is darkened.
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double u = (x + 0.5) / W, v = 1 - (y + 0.5) / H;
      c.over(x, y, hair, 0.5 * density(u, v));
    }
  uint32_t seed = 1;
  for (int i = 0; i < 1500; ++i) {
    const double u = hash_unit(seed++), v = hash_unit(seed++);
    const double d = density(u, v);
    if (hash_unit(seed++) > d) continue;  // roots where the brow is dense
    // The hairs rise at the head of the brow and lie along it toward the tail, the upper
    // ones slanting down a little, the lower ones up: they meet along the middle.
    const double mid = 0.5 * (lower(u) + upper(u));
    const double rise = 1 - smooth01(0.08, 0.38, u);
    const double angle = (70 * rise + (1 - rise) * (8 - 26 * (v - mid))) * kPi / 180 +
                         0.2 * (hash_unit(seed++) - 0.5);
    const double len_mm = (3.2 + 2.6 * hash_unit(seed++)) * (0.75 + 0.25 * (1 - rise));
    double ex = std::cos(angle) * len_mm * su, ey = -std::sin(angle) * len_mm * sv;
    const double x0 = u * W, y0 = (1 - v) * H;
    if (x0 + ex > W - 2) continue;  // no hair past the tail (cut off at the strip's end)
    // Kept inside the ribbon: a hair cut off at its edge would show a hard line.
    const double room = y0 - 0.05 * H;
    if (-ey > room) {
      const double f = std::max(room, 1.0) / -ey;
      ex *= f;
      ey *= f;
    }
    // Bent a little toward the tail.
    const double bend = 0.12 * len_mm * sv;
    const double shade_f = 0.75 + 0.5 * hash_unit(seed++);
    c.strand(x0, y0, x0 + 0.5 * ex, y0 + 0.5 * ey - bend * (1 - rise) * 0.3, x0 + ex,
             y0 + ey + bend * rise, 1.6, 0.5, 0.95, 0.55, shade(hair, shade_f));
  }
  return c.to_image();
}

Image8 make_lash_texture() {
  constexpr int W = 256, H = 64;
  const Rgba lash{0.045f, 0.035f, 0.03f, 1};
  Canvas c(W, H, lash);
  // The first and last rows and columns stay clear: the strip ends where its strands do
  // (the renderer clamps a blended part's texture at its edges).
  const double root_y = H - 3.0, top_y = 3.0, u0 = 0.03, u1 = 0.93;
  // The lash line: roots close together read as a dark line along the lid.
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double u = (x + 0.5) / W, up = (root_y - (y + 0.5)) / (root_y - top_y);
      const double along = smooth01(u0, u0 + 0.08, u) * (1 - smooth01(u1 - 0.02, u1 + 0.04, u));
      const double band = smooth01(-0.04, 0.0, up) * (1 - smooth01(0.06, 0.16, up));
      c.over(x, y, lash, 0.8 * along * band);
    }
  uint32_t seed = 7;
  for (int i = 0; i < 160; ++i) {
    const double u = u0 + (u1 - u0) * (i + hash_unit(seed++)) / 160.0;
    // Short at the inner corner, longest two thirds out, a little shorter at the corner.
    const double len = (0.42 + 0.58 * smooth01(0.0, 0.6, u) - 0.18 * smooth01(0.85, 1.0, u)) *
                       (0.78 + 0.22 * hash_unit(seed++));
    // Leaning toward the outer corner, the more so further out.
    const double lean = (0.01 + 0.04 * u) * (0.7 + 0.6 * hash_unit(seed++));
    const double x0 = u * W, y0 = root_y;
    const double x2 = (u + lean) * W, y2 = root_y - len * (root_y - top_y);
    c.strand(x0, y0, x0 + 0.2 * (x2 - x0), 0.5 * (y0 + y2), x2, y2, 2.2, 0.6, 1.0, 0.0, lash);
  }
  return c.to_image();
}

Vec3 iris_under_cornea(Mesh& eye) {
  // The sphere through the eyeball (least squares: |p|^2 = 2 p.c + k, linear in c and k).
  double m[4][5] = {};
  for (const Vec3& p : eye.positions) {
    const double row[4] = {2 * p[0], 2 * p[1], 2 * p[2], 1}, rhs = dot(p, p);
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) m[i][j] += row[i] * row[j];
      m[i][4] += row[i] * rhs;
    }
  }
  for (int i = 0; i < 4; ++i) {
    int piv = i;
    for (int r = i + 1; r < 4; ++r)
      if (std::abs(m[r][i]) > std::abs(m[piv][i])) piv = r;
    std::swap(m[i], m[piv]);
    if (std::abs(m[i][i]) < 1e-18) throw std::runtime_error("eyeball: no sphere fits it");
    for (int r = 0; r < 4; ++r)
      if (r != i) {
        const double f = m[r][i] / m[i][i];
        for (int k = 0; k < 5; ++k) m[r][k] -= f * m[i][k];
      }
  }
  const Vec3 c{m[0][4] / m[0][0], m[1][4] / m[1][1], m[2][4] / m[2][2]};
  // The gaze: the mesh is the front of the ball, so its mean direction from the centre.
  Vec3 g{0, 0, 0};
  for (const Vec3& p : eye.positions) g = g + normalize(p - c, kZ);
  g = normalize(g, kZ);
  // The limbus ring (the iris's rim) and its distance from the centre.
  const double limbus = 22 * kPi / 180;
  double ring = 0;
  int n = 0;
  for (const Vec3& p : eye.positions) {
    const double th = std::acos(std::clamp(dot(normalize(p - c, kZ), g), -1.0, 1.0));
    if (th > limbus - 3 * kPi / 180 && th < limbus + 8 * kPi / 180) ring += norm(p - c), ++n;
  }
  if (n == 0) throw std::runtime_error("eyeball: no vertices at the iris's rim");
  ring /= n;
  // The cornea over the iris instead of the MakeHuman bowl: a sphere of about half the
  // ball's radius (as on a real eye, 7.8 mm against 12 mm) through the rim. Being more
  // curved than the ball, it puts the key light's highlight on the iris, not on the white.
  // It is clear (colour alpha 0: drawn blended, its highlight alone), a regular polar grid
  // around the gaze (a copy of the MakeHuman triangles, irregular, shaded its highlight
  // into streaks), each point along its direction from the ball's centre.
  const double rc = 0.53 * ring, rho = ring * std::sin(limbus);
  const double zc = ring * std::cos(limbus) - std::sqrt(rc * rc - rho * rho);
  const size_t nv = eye.positions.size();
  std::vector<char> inside(nv, 0);
  for (size_t v = 0; v < nv; ++v)
    inside[v] =
        std::acos(std::clamp(dot(normalize(eye.positions[v] - c, kZ), g), -1.0, 1.0)) < limbus;
  {
    const Vec3 t1 = normalize(cross(g, std::abs(g[1]) < 0.9 ? Vec3{0, 1, 0} : Vec3{1, 0, 0}), kZ);
    const Vec3 t2 = cross(g, t1);
    const auto on_cornea = [&](Vec3 d) {
      const double w = dot(d, g);
      return c + d * (zc * w + std::sqrt(zc * zc * w * w - zc * zc + rc * rc));
    };
    constexpr int kRings = 8, kSeg = 32;
    const std::array<float, 4> clear{1, 1, 1, 0};
    const uint32_t apex = eye.add(on_cornea(g), clear);
    eye.uvs.push_back({0, 0});
    std::vector<uint32_t> grid;
    for (int i = 1; i <= kRings; ++i)
      for (int k = 0; k < kSeg; ++k) {
        const double th = limbus * i / kRings, ph = 2 * kPi * k / kSeg;
        const Vec3 d = g * std::cos(th) + (t1 * std::cos(ph) + t2 * std::sin(ph)) * std::sin(th);
        grid.push_back(eye.add(on_cornea(d), clear));
        eye.uvs.push_back({0, 0});
      }
    const auto at = [&](int i, int k) { return grid[size_t((i - 1) * kSeg + k % kSeg)]; };
    for (int k = 0; k < kSeg; ++k) {
      eye.triangle(apex, at(1, k), at(1, k + 1), g);
      for (int i = 1; i < kRings; ++i)
        eye.quad(at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k),
                 eye.positions[at(i, k)] - c);
    }
  }
  // The iris itself: a flat disc at the limbus's plane, where an iris is, behind the
  // cornea (painted on the cornea's bulge, about 2 mm in front of it, the pupil slid across
  // the iris when the eye was seen from the side: parallax).
  // Each vertex goes where its texture coordinates put it on the disc: the affine map from
  // UV to the plane that the white just outside the limbus follows (least squares).
  const Vec3 t1 = normalize(cross(g, std::abs(g[1]) < 0.9 ? Vec3{0, 1, 0} : Vec3{1, 0, 0}), kZ);
  const Vec3 t2 = cross(g, t1);
  double n3[3][5] = {};  // normal equations: [u v 1] -> (along t1, along t2)
  for (size_t v = 0; v < nv; ++v) {
    const Vec3 d = eye.positions[v] - c;
    const double th = std::acos(std::clamp(dot(normalize(d, kZ), g), -1.0, 1.0));
    // The rings at the limbus and the next ones out, on the ball (not sunk into the bowl).
    if (th < limbus - 3 * kPi / 180 || th > limbus + 15 * kPi / 180 || norm(d) < 0.98 * ring)
      continue;
    const double row[3] = {eye.uvs[v][0], eye.uvs[v][1], 1}, x = dot(d, t1), y = dot(d, t2);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) n3[i][j] += row[i] * row[j];
      n3[i][3] += row[i] * x;
      n3[i][4] += row[i] * y;
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (std::abs(n3[i][i]) < 1e-18) throw std::runtime_error("eyeball: no UV map at the limbus");
    for (int r = 0; r < 3; ++r)
      if (r != i) {
        const double f = n3[r][i] / n3[i][i];
        for (int k = 0; k < 5; ++k) n3[r][k] -= f * n3[i][k];
      }
  }
  const double plane = ring * std::cos(limbus), rim = ring * std::sin(limbus);
  for (size_t v = 0; v < nv; ++v) {
    if (!inside[v]) continue;
    const double u = eye.uvs[v][0], w = eye.uvs[v][1];
    double x = (n3[0][3] * u) / n3[0][0] + (n3[1][3] * w) / n3[1][1] + n3[2][3] / n3[2][2];
    double y = (n3[0][4] * u) / n3[0][0] + (n3[1][4] * w) / n3[1][1] + n3[2][4] / n3[2][2];
    const double l = std::hypot(x, y);
    if (l > rim) x *= rim / l, y *= rim / l;
    // A twentieth of the bowl's depth kept: where its UVs overlap (the wall's over the
    // iris's), the surface in front stays in front instead of fighting for depth.
    const double along = dot(eye.positions[v] - c, g);
    eye.positions[v] = c + g * (plane + 0.05 * (along - plane)) + t1 * x + t2 * y;
  }
  return c;
}

namespace {

// The upper lid's margin of one eye, seen from the front, from the inner to the outer
// corner: in each direction from the eye's axis, the first point outward where a ray from
// the front meets the skin before the eyeball. (The MakeHuman skin has no hole at the eye:
// the lids fold in behind the eyeball, so the margin is where the eyeball disappears.)
std::vector<Vec3> upper_margin(const Mesh& skin, const Lid& lid, int samples) {
  const Vec3 c = lid.eye_centre;
  const auto skin_first = [&](double x, double y, Vec3& hit) {
    const Vec3 o{x, y, c[2] + 0.1};
    Vec3 hs{}, he{}, n{};
    const bool s = raycast(skin, o, {0, 0, -1}, hs, n);
    const bool e = raycast(*lid.eye, o, {0, 0, -1}, he, n);
    hit = hs;
    return s && (!e || hs[2] > he[2]);
  };
  const auto angle = [&](Vec3 p) {
    double a = std::atan2(p[1] - c[1], p[0] - c[0]);
    return a < -kPi / 2 ? a + 2 * kPi : a;  // in [-pi/2, 3pi/2): the top is pi/2
  };
  const double a0 = angle(lid.inner), a1 = angle(lid.outer);
  std::vector<Vec3> arc;
  for (int i = 0; i < samples; ++i) {
    // Not quite into the corners, where the margin's direction turns.
    const double t = 0.03 + 0.94 * double(i) / (samples - 1);
    const double a = a0 + (a1 - a0) * t;
    const double dx = std::cos(a), dy = std::sin(a);
    double lo = 0, hi = 0;
    Vec3 hit{};
    for (double r = 0.0002; r < 0.03; r += 0.00025)
      if (skin_first(c[0] + r * dx, c[1] + r * dy, hit)) {
        hi = r;
        break;
      }
    if (hi == 0) throw std::runtime_error("eyelashes: no upper lid margin found above the eye");
    lo = hi - 0.00025;
    for (int k = 0; k < 8; ++k) {
      const double mid = 0.5 * (lo + hi);
      (skin_first(c[0] + mid * dx, c[1] + mid * dy, hit) ? hi : lo) = mid;
    }
    skin_first(c[0] + (hi + 0.0001) * dx, c[1] + (hi + 0.0001) * dy, hit);
    arc.push_back(hit);
  }
  return arc;
}

}  // namespace

Mesh make_eyelashes(const Mesh& skin, const std::array<Lid, 2>& lids) {
  Mesh m;
  constexpr int kAlong = 18, kRows = 3;
  for (const Lid& lid : lids) {
    const std::vector<Vec3> arc = upper_margin(skin, lid, 24);
    std::vector<double> at{0};
    for (size_t i = 1; i < arc.size(); ++i) at.push_back(at.back() + norm(arc[i] - arc[i - 1]));
    const auto point = [&](double s) {  // along the margin by arc length, 0..1
      const double d = s * at.back();
      size_t i = 1;
      while (i + 1 < at.size() && at[i] < d) ++i;
      const double t = (d - at[i - 1]) / std::max(at[i] - at[i - 1], 1e-12);
      return arc[i - 1] + (arc[i] - arc[i - 1]) * std::clamp(t, 0.0, 1.0);
    };
    const Vec3 up{0, 1, 0};
    std::vector<uint32_t> grid;
    for (int i = 0; i <= kAlong; ++i) {
      const double u = double(i) / kAlong;
      const Vec3 root = point(u);
      const Vec3 n = normalize(root - lid.eye_centre, kZ);
      // Up more than forward: seen from the front the strip is not edge-on (it would
      // alias into dots), and its tips stay low enough to move with the lid.
      const Vec3 d = normalize(n * 0.75 + up * 0.65, kZ);
      const double len = 0.0042;
      for (int j = 0; j <= kRows; ++j) {
        const double s = double(j) / kRows;
        // The roots a little in front of the margin and just below its edge, so that the
        // lid's rounded margin does not hide them; curling up toward the tips.
        grid.push_back(
            m.add(root + n * 0.0006 - up * 0.0002 + d * (len * s) + up * (0.3 * len * s * s),
                  {1, 1, 1, 1}));
        m.uvs.push_back({static_cast<float>(u), static_cast<float>(s)});
      }
    }
    const auto g = [&](int i, int j) { return grid[static_cast<size_t>(i * (kRows + 1) + j)]; };
    for (int i = 0; i < kAlong; ++i)
      for (int j = 0; j < kRows; ++j) {
        const Vec3 n = normalize(cross(m.positions[g(i + 1, j)] - m.positions[g(i, j)],
                                       m.positions[g(i, j + 1)] - m.positions[g(i, j)]),
                                 kZ);
        m.quad(g(i, j), g(i + 1, j), g(i + 1, j + 1), g(i, j + 1), n[2] >= 0 ? n : n * -1);
      }
  }
  return m;
}

// The cap's texture: v = (height over the hairline + kHairFringe) / kHairV.
constexpr double kHairFringe = 0.006, kHairV = 0.13;

Image8 make_hair_texture() {
  constexpr int W = 256, H = 512;
  Canvas c(W, H, kHair);
  const double v_line = kHairFringe / kHairV;  // the hairline (row 0 is v = 1)
  const auto row = [&](double v) { return (1 - v) * H; };
  // Strands from the crown down to the hairline, wavy, lighter and darker ones (a few
  // catch the light), over the cap's own colour.
  uint32_t seed = 101;
  for (int i = 0; i < 900; ++i) {
    const double u = (i % 300 + hash_unit(seed++)) / 300.0;
    const double x0 = 1 + u * (W - 2);
    const double end = v_line * (0.15 + 1.3 * hash_unit(seed++));
    const double wave = (hash_unit(seed++) - 0.5) * 6;
    const double light = 0.5 + 1.0 * hash_unit(seed++);
    const double y0 = row(1.0), y2 = row(end);
    c.strand(x0, y0, x0 + wave, 0.5 * (y0 + y2), x0 + 0.5 * wave, y2, 1.6, 0.6, 0.95, 0.0,
             shade(kHair, light), 8);
  }
  // Every texel opaque (the cap is drawn opaque: blending a strand shell over it cost more
  // than a tenth of a 640x480 frame).
  const Rgba base = shade(kHair, 0.8);
  for (size_t i = 0; i < c.rgba.size(); i += 4) {
    const float al = c.rgba[i + 3];
    for (int k = 0; k < 3; ++k) c.rgba[i + k] = c.rgba[i + k] * al + base[k] * (1 - al);
    c.rgba[i + 3] = 1;
  }
  return c.to_image();
}

namespace {

// The fringe's band: from kFringeBelow under the hairline to kFringeAbove over it (under
// the cap), 1 mm off the skin, out to kFringeSide from the midline around the head: over
// the ears and behind them toward the nape (to 88 degrees, then to 120, the cap's edge
// showed hard from the side, behind the ears), only kFringeBelowEar under the line from
// 75 to 95 degrees on (not over the ears' tops), kFringeBelowNape from 130 on, its colours'
// alpha fading out from kFringeFade. (To 150, 165 or 170 degrees, the fast deformer's
// normal of one fringe vertex strayed 0.011, 0.0012, 0.0012 from the reference one, over
// the 0.001 of Normals.FastDeformerMatchesTheReferenceOfItsPositions; why is not known.)
constexpr double kFringeBelow = 0.009, kFringeBelowEar = 0.003, kFringeBelowNape = 0.006,
                 kFringeAbove = 0.004, kFringeSide = 140 * kPi / 180, kFringeFade = 125 * kPi / 180;
// The head's radius at the hairline (metres): the texture's scale around the head.
constexpr double kFringeRadius = 0.091;
double fringe_below(double th) {
  const double a = std::abs(th);
  return kFringeBelow +
         (kFringeBelowEar - kFringeBelow) * smooth01(75 * kPi / 180, 95 * kPi / 180, a) +
         (kFringeBelowNape - kFringeBelowEar) * smooth01(110 * kPi / 180, 130 * kPi / 180, a);
}

// The hairline's fringe: the skin's band along the line on the forehead and temples, 1 mm
// off it (over the cap's edge, 0.8 mm off, and under the cap 3 mm above the line), with
// UVs for make_fringe_texture (u around the head, v from the band's lower edge up) and
// white vertex colours whose alpha fades toward the temples.
template <typename LineY>
Mesh make_fringe(const Mesh& skin, const LineY& line_y, double zc) {
  const auto d_of = [&](Vec3 p) { return p[1] - line_y(p); };
  const auto th_of = [&](Vec3 p) { return std::atan2(p[0], p[2] - zc); };
  Mesh m = skin;
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<double> field(m.positions.size());
    for (size_t v = 0; v < m.positions.size(); ++v) {
      const Vec3 p = m.positions[v];
      field[v] = pass == 0   ? d_of(p) + fringe_below(th_of(p))
                 : pass == 1 ? kFringeAbove - d_of(p)
                             : kFringeSide - std::abs(th_of(p));
    }
    m = clip(m, field);
  }
  const std::vector<Vec3> normals = m.vertex_normals();
  m.uvs.resize(m.positions.size());
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const Vec3 p = m.positions[v];
    const double th = th_of(p);
    m.uvs[v] = {static_cast<float>(std::clamp(0.5 + 0.5 * th / kFringeSide, 0.0, 1.0)),
                static_cast<float>(std::clamp(
                    (d_of(p) + kFringeBelow) / (kFringeBelow + kFringeAbove), 0.0, 1.0))};
    m.colors[v] = {1, 1, 1,
                   static_cast<float>(1 - smooth01(kFringeFade, kFringeSide, std::abs(th)))};
    m.positions[v] = p + normals[v] * 0.001;
  }
  return m;
}

}  // namespace

Image8 make_fringe_texture() {
  // As many texels around the head per metre as over the forehead and temples (1024 to
  // 120 degrees).
  constexpr int W = 1024 * 140 / 120 / 8 * 8, H = 128;
  Canvas c(W, H, kHair);
  const double band = kFringeBelow + kFringeAbove;
  // Pixels per metre: around the head, and across.
  const double su = W / (2 * kFringeSide * kFringeRadius), sv = H / band;
  const auto row = [&](double d) { return (1 - (d + kFringeBelow) / band) * H; };
  // A base of hair colour over the cap's edge, fading out 1.5 mm under the line and, in
  // the cap's own colour, 1.2-2.8 mm over it, where the cap still lies under the fringe
  // (fading out from 2.5 mm, lighter than the cap, it drew a thin lit rim along the cap).
  for (int y = 0; y < H; ++y) {
    const double d = kFringeAbove - (y + 0.5) / sv;
    const double a = smooth01(-0.0015, 0.0008, d) * (1 - smooth01(0.0012, 0.0028, d));
    for (int x = 0; x < W; ++x) c.over(x, y, shade(kHair, 0.8), 0.85 * a);
  }
  // Fine strands rooted around the line, combed down and a little outward, 2-8 mm long,
  // tapering to their tips: the soft edge of the hairline.
  uint32_t seed = 907;
  // Combed outward from the midline, straight down over its 2 cm (turned one way or the
  // other at it, they left a notch there); as dense around the head as over the forehead.
  const int strands = static_cast<int>(1400 * kFringeSide / (88 * kPi / 180));
  for (int i = 0; i < strands; ++i) {
    const double x0 = hash_unit(seed++) * W;
    const double root = -0.0005 + 0.0035 * hash_unit(seed++);
    const double len = 0.002 + 0.006 * std::pow(hash_unit(seed++), 1.5);
    const double out = std::clamp((x0 - 0.5 * W) / (0.01 * su), -1.0, 1.0);
    const double side = out * 0.3 * len + (hash_unit(seed++) - 0.5) * 0.002;
    const double bend = (hash_unit(seed++) - 0.5) * 0.0015;
    const double light = 0.7 + 0.6 * hash_unit(seed++);
    const double y0 = row(root), y2 = row(root - len);
    const double x2 = x0 + side * su;
    c.strand(x0, y0, 0.5 * (x0 + x2) + bend * su, 0.5 * (y0 + y2), x2, y2, 1.4, 0.5, 0.9, 0.15,
             shade(kHair, light), 6);
  }
  return c.to_image();
}

Hair make_hair(const Anchors& a, Mesh& skin, Vec3 skull_top) {
  Hair out;
  Mesh& m = out.mesh;
  // The hairline as a height over the azimuth around the head's vertical axis: in front
  // through 11.1 and flat to 11.2/11.3, receding at the temples, just over the ears, and
  // down to the nape at the back. A vertex above the line is under hair.
  const double zc = 0.5 * (a.ear_top_left[2] + a.ear_top_right[2]);
  const double ear_y = 0.5 * (a.ear_top_left[1] + a.ear_top_right[1]);
  const double th_front = std::atan2(std::abs(a.hairline_left[0] - a.hairline_right[0]) * 0.5,
                                     0.5 * (a.hairline_left[2] + a.hairline_right[2]) - zc);
  const double y_corner = 0.5 * (a.hairline_left[1] + a.hairline_right[1]);
  const std::array<std::pair<double, double>, 7> table = {{
      {0.0, a.hairline_mid[1]},
      {th_front, y_corner},
      {70 * kPi / 180, 0.5 * (y_corner + ear_y) - 0.004},
      {95 * kPi / 180, ear_y + 0.004},
      {125 * kPi / 180, ear_y - 0.030},
      {155 * kPi / 180, a.skull_back[1] - 0.085},
      {kPi, a.skull_back[1] - 0.095},
  }};
  const auto line_y = [&](Vec3 p) {
    const double th = std::abs(std::atan2(p[0], p[2] - zc));
    for (size_t i = 1; i < table.size(); ++i)
      if (th <= table[i].first) {
        const double t = (th - table[i - 1].first) / (table[i].first - table[i - 1].first);
        const double s = 0.5 - 0.5 * std::cos(kPi * t);  // smooth at the table's points
        return table[i - 1].second + s * (table[i].second - table[i - 1].second);
      }
    return table.back().second;
  };
  std::vector<double> field(skin.positions.size());
  for (size_t v = 0; v < skin.positions.size(); ++v)
    field[v] = skin.positions[v][1] - line_y(skin.positions[v]);
  m = clip(skin, field);
  const std::vector<Vec3> normals = m.vertex_normals();
  const Vec3 head_centre{0, ear_y + 0.02, zc};
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const Vec3 p = m.positions[v];
    const double d = p[1] - line_y(p);
    // Volume: 0.8 mm at the hairline, up to 12 mm 4.5 cm over it, in clumps of 3-4 cm
    // (smooth waves over the direction from the head's centre) that break the outline.
    // (At most 8 mm, the cap read as a smooth swimming cap, the silhouette the skull's.)
    const Vec3 u = normalize(p - head_centre, kZ);
    const double clump = 0.5 * std::sin(23 * u[0] + 1.3) * std::sin(19 * u[1] + 0.4) +
                         0.5 * std::sin(17 * u[2] - 25 * u[0] + 2.0);
    const double thick = 0.0008 + 0.0115 * smooth01(0.0, 0.045, d) * (1 + 0.15 * clump);
    m.positions[v] = p + normals[v] * thick;
    // The cap's edge lets 30% of the skin through on the forehead and temples, the hairs
    // being sparse there.
    const Rgba hair = shade(kHair, 0.85 + 0.15 * jitter(static_cast<uint32_t>(v)));
    const double th = std::abs(std::atan2(p[0], p[2] - zc));
    const double front = 1 - std::clamp((th - 70 * kPi / 180) / (25 * kPi / 180), 0.0, 1.0);
    m.colors[v] = mix(m.colors[v], hair, 1 - 0.3 * front * (1 - std::clamp(d / 0.006, 0.0, 1.0)));
    m.colors[v][3] = 1;
  }
  // The cap carries the strands (make_hair_texture, opaque), white under them.
  m.uvs.resize(m.positions.size());
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const Vec3 p = m.positions[v];
    const double d = p[1] - line_y(p);
    m.uvs[v] = {static_cast<float>(std::abs(std::atan2(p[0], p[2] - zc)) / kPi),
                static_cast<float>(std::clamp((d + kHairFringe) / kHairV, 0.0, 1.0))};
    m.colors[v] = {1, 1, 1, 1};
  }
  // Below the line, the first hairs over the skin: its colour darkens toward the hair's
  // within 16 mm of it on the forehead and temples, a soft hairline in the vertex colours, at no
  // cost to the frame (varied along the line it showed the forehead's triangles as dark spikes).
  for (size_t v = 0; v < skin.positions.size(); ++v) {
    const Vec3 p = skin.positions[v];
    const double below = line_y(p) - p[1];
    if (below < 0) {
      // Under the cap, seen between its edge and the skin at a grazing angle: hair.
      skin.colors[v] = mix(skin.colors[v], kHair, 0.8);
      continue;
    }
    if (below > 0.016) continue;
    const double reach = 0.016;
    // On the forehead and the temples, and on the nape (a short cut's fade there, from 135
    // degrees from the midline, past the fringe's end): over and behind the ears the band
    // read as a shadow (and would tint the ears). Without it the cap's edge was a hard
    // line across the nape seen from behind and from the side.
    const double th = std::abs(std::atan2(p[0], p[2] - zc));
    const double front = 1 - std::clamp((th - 70 * kPi / 180) / (25 * kPi / 180), 0.0, 1.0);
    const double nape = std::clamp((th - 135 * kPi / 180) / (20 * kPi / 180), 0.0, 1.0);
    const double t = 1 - std::clamp(below / reach, 0.0, 1.0);
    skin.colors[v] =
        mix(skin.colors[v], shade(kHair, 1.1), (0.4 * front + 0.55 * nape) * t * t * (3 - 2 * t));
  }
  out.fringe = make_fringe(skin, line_y, zc);
  double best = std::numeric_limits<double>::max();
  for (uint32_t v = 0; v < m.positions.size(); ++v) {
    const Vec3 d = m.positions[v] - (skull_top + Vec3{0, 0.01, 0});
    if (norm(d) < best) {
      best = norm(d);
      out.top = v;
    }
  }
  return out;
}

namespace {

// y and z of a contour (left to right points) at x; false outside it.
bool contour_at(const std::vector<Vec3>& c, double x, double& y, double& z) {
  for (size_t i = 0; i + 1 < c.size(); ++i) {
    const double x0 = c[i][0], x1 = c[i + 1][0];
    if ((x - x0) * (x - x1) <= 0 && x0 != x1) {
      const double t = (x - x0) / (x1 - x0);
      y = c[i][1] + t * (c[i + 1][1] - c[i][1]);
      z = c[i][2] + t * (c[i + 1][2] - c[i][2]);
      return true;
    }
  }
  return false;
}

double smooth(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace

void slim_lower_lip(Mesh& skin, const LipContours& lips) {
  const double corner = 0.5 * (lips.lower_outer.back()[0] - lips.lower_outer.front()[0]);
  for (Vec3& p : skin.positions) {
    double yo = 0, zo = 0, yi = 0, zi = 0;
    if (!contour_at(lips.lower_outer, p[0], yo, zo) || !contour_at(lips.lower_inner, p[0], yi, zi))
      continue;
    if (p[1] > yi || p[2] < zi - 0.006) continue;  // above the slit, or the mouth's inside
    // Full on the lip, fading over 8 mm below it and toward the corners.
    const double w = (1 - smooth(0.0, 0.008, yo - p[1])) *
                     (1 - smooth(0.3 * corner, 0.8 * corner, std::abs(p[0])));
    if (w <= 0) continue;
    // 12% closer to the slit, and back by up to 1.2 mm away from it.
    const double back = smooth(0.0, 0.004, yi - p[1]);
    p[1] += 0.12 * (yi - p[1]) * w;
    p[2] -= 0.0012 * w * back;
  }
}

void color_skin(Mesh& skin, const LipContours& lips, uint32_t mouth_seed, Vec3 head_centre,
                const std::array<Vec3, 2>& cheeks) {
  const Rgba base{0.84f, 0.64f, 0.53f, 1}, lip{0.70f, 0.36f, 0.36f, 1},
      cheek{0.86f, 0.55f, 0.48f, 1}, inside{0.30f, 0.09f, 0.10f, 1}, deep{0.05f, 0.015f, 0.02f, 1},
      wet_lip{0.42f, 0.15f, 0.16f, 1};
  const std::vector<Vec3> normals = skin.vertex_normals();
  // y of a contour (left to right points) at x, or nothing outside it.
  const auto contour_y = [](const std::vector<Vec3>& c, double x, double& y, double& z) {
    for (size_t i = 0; i + 1 < c.size(); ++i) {
      const double x0 = c[i][0], x1 = c[i + 1][0];
      if ((x - x0) * (x - x1) <= 0 && x0 != x1) {
        const double t = (x - x0) / (x1 - x0);
        y = c[i][1] + t * (c[i + 1][1] - c[i][1]);
        z = c[i][2] + t * (c[i + 1][2] - c[i][2]);
        return true;
      }
    }
    return false;
  };
  for (size_t v = 0; v < skin.positions.size(); ++v) {
    const Vec3 p = skin.positions[v];
    Rgba c = base;
    for (const Vec3& ch : cheeks)
      c = mix(c, cheek, 0.45 * std::exp(-std::pow(norm(p - ch) / 0.022, 2)));
    double yo = 0, yi = 0, zo = 0, zi = 0, lip_t = 0;
    // Upper lip: between the outer contour and the inner one; lower lip likewise. A soft
    // edge of 1.2 mm outside the outer contour.
    if (contour_y(lips.upper_outer, p[0], yo, zo) && contour_y(lips.upper_inner, p[0], yi, zi) &&
        p[1] >= yi - 0.0005 && p[2] > zi - 0.006)
      lip_t = std::clamp((yo + 0.0012 - p[1]) / 0.0012, 0.0, 1.0);
    double wet = 0;
    if (contour_y(lips.lower_outer, p[0], yo, zo) && contour_y(lips.lower_inner, p[0], yi, zi) &&
        p[1] <= yi + 0.0005 && p[2] > zi - 0.006) {
      const double t = std::clamp((p[1] - (yo - 0.0012)) / 0.0012, 0.0, 1.0);
      lip_t = std::max(lip_t, t);
      // The lower lip's half next to the slit (across its height), where it lies behind
      // the outer contour's depth (fading in from 2 mm before it to 1 mm behind it), is its
      // inner wet side, darker and redder: hidden at rest, it is seen when the lower lip
      // drops and rolls forward (viseme aa), where lit in the lip's colour it showed as a
      // flat pink wall under the lower teeth.
      const double across = (p[1] - yo) / std::max(yi - yo, 1e-6);  // 0 outer, 1 inner
      wet = t * smooth01(0.5, 1.0, across) * smooth01(0.0, 0.003, zo - p[2] + 0.002);
    }
    c = mix(mix(c, lip, lip_t), wet_lip, wet);
    skin.colors[v] = c;
  }
  // The mouth interior: vertices reachable from the seed over vertices that face inward or
  // are hidden from the front (the MakeHuman mouth's gum ridges face forward and down: left
  // skin-coloured, they showed as pale flesh between the teeth when the jaw opened).
  // The one-rings are the face module's (face::Topology); which vertices the walk reaches
  // does not depend on the order it meets them in.
  const face::Topology topo = face::build_topology(skin.flat_triangles(), skin.positions.size());
  std::vector<char> seen(skin.positions.size(), 0);
  std::queue<uint32_t> q;
  q.push(mouth_seed);
  seen[mouth_seed] = 1;
  const double z_lips = lips.upper_inner[lips.upper_inner.size() / 2][2];
  const double half_w = 0.5 * std::abs(lips.upper_inner.back()[0] - lips.upper_inner.front()[0]);
  while (!q.empty()) {
    const uint32_t v = q.front();
    q.pop();
    const Vec3 p = skin.positions[v];
    // Lip-coloured at the lips' inner edge, dark red within 3 mm, nearly black 1.2 cm in: a
    // cavity that stays dark when the jaw opens.
    // The cheeks' insides beyond the mouth's corners, up to 5 cm in, stay dark red (a quarter
    // of the way to black): seen past the far teeth in three-quarter view, black there read
    // as a hole in the face.
    const double depth = std::clamp((z_lips - p[2]) / 0.012, 0.0, 1.0);
    const double side = std::clamp((std::abs(p[0]) - 0.8 * half_w) / (0.5 * half_w), 0.0, 1.0) *
                        std::clamp((p[2] - (z_lips - 0.05)) / 0.015, 0.0, 1.0);
    skin.colors[v] =
        mix(mix(lip, inside, std::clamp(depth * 4, 0.0, 1.0)), deep, depth * (1 - 0.75 * side));
    for (const uint32_t w : topo.one_ring(v)) {
      if (seen[w]) continue;
      const Vec3 pw = skin.positions[w];
      if (dot(normals[w], normalize(pw - head_centre, kZ)) > 0.15) {
        Vec3 hit{}, n{};
        if (!raycast(skin, pw + Vec3{0, 0, 0.0015}, {0, 0, 1}, hit, n) || hit[2] - pw[2] > 0.14)
          continue;
      }
      seen[w] = 1;
      q.push(w);
    }
  }
  // The throat's back wall, 10 cm in, faces the open mouth and is reached over no inward-
  // facing vertex: lit in skin colour, it showed pale between the teeth. Everything hidden
  // from the front deep behind the lips, within the mouth's width, is the mouth's inside.
  const double y_slit = 0.5 * (lips.upper_inner[lips.upper_inner.size() / 2][1] +
                               lips.lower_inner[lips.lower_inner.size() / 2][1]);
  for (uint32_t v = 0; v < skin.positions.size(); ++v) {
    const Vec3 p = skin.positions[v];
    if (seen[v] || std::abs(p[0]) > half_w + 0.01 || std::abs(p[1] - y_slit) > 0.03 ||
        p[2] > z_lips - 0.02 || p[2] < z_lips - 0.13)
      continue;
    // (More than 4 cm in, so near the midline, only the inside can be: the cheeks' outside
    // is 6 cm from it there. The throat sees the slit between the lips, so is not hidden.)
    Vec3 hit{}, n{};
    if (p[2] > z_lips - 0.04 && !raycast(skin, p + Vec3{0, 0, 0.0015}, {0, 0, 1}, hit, n)) continue;
    skin.colors[v] = deep;
  }
}

}  // namespace m4face::headgen
