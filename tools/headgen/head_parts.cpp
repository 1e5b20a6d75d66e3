// Procedural parts of the default head, fitted to its feature points. Units: metres.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <queue>

#include "head_source.h"

namespace m4face::headgen {

double dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double length(Vec3 a) {
  return std::sqrt(dot(a, a));
}
Vec3 normalize(Vec3 a) {
  const double l = length(a);
  return l > 0 ? a * (1 / l) : Vec3{0, 0, 1};
}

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

std::vector<Vec3> Mesh::vertex_normals() const {
  std::vector<Vec3> n(positions.size());
  for (const auto& t : triangles) {
    const Vec3 fn = cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]);
    for (uint32_t v : t) n[v] = n[v] + fn;
  }
  for (Vec3& v : n) v = normalize(v);
  return n;
}

namespace {

constexpr double kPi = std::numbers::pi;
using Rgba = std::array<float, 4>;
constexpr Rgba kTeeth{0.88f, 0.86f, 0.79f, 1}, kGum{0.78f, 0.42f, 0.44f, 1},
    kTongue{0.62f, 0.29f, 0.31f, 1}, kBrow{0.24f, 0.17f, 0.12f, 1}, kHair{0.22f, 0.15f, 0.10f, 1};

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
      normal = normalize(cross(e1, e2));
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

namespace {

// One crown: a superellipsoid (rounded box) of width w along the arch's tangent t,
// thickness th along its outward normal n (the labial face at +th / 2, thinning toward the
// biting edge by `taper`), height h from the biting edge `edge` toward the root (+up or
// -up). Coloured enamel, creamier toward the root, greyer at the edge, darker `shade_f`.
void add_crown(Mesh& m, Vec3 edge_mid, Vec3 t, Vec3 n, double w, double th, double h, bool upper,
               double taper, double shade_f) {
  constexpr int kRings = 5, kSeg = 8;
  constexpr double e1 = 0.45, e2 = 0.35;
  const auto pw = [](double c, double e) {
    return (c < 0 ? -1.0 : 1.0) * std::pow(std::abs(c), e);
  };
  const Vec3 up{0, upper ? 1.0 : -1.0, 0};  // from the edge toward the root
  const Vec3 centre = edge_mid + up * (0.5 * h);
  const auto point = [&](double eta, double om) {
    const double a = pw(std::cos(eta), e1) * pw(std::cos(om), e2);  // -1..1 along t
    const double b = pw(std::cos(eta), e1) * pw(std::sin(om), e2);  // -1..1, +1 labial
    const double c = pw(std::sin(eta), e1);                         // -1 edge .. +1 root
    const double k = 1 - (1 - taper) * (1 - c) * 0.5;  // thickness factor: taper at the edge
    const double across = 0.5 * th - (1 - b) * 0.5 * th * k;
    const Vec3 p = edge_mid + t * (0.5 * w * a) + n * across + up * (0.5 * h * (c + 1));
    const double cc = (c + 1) * 0.5;
    Rgba col = mix(Rgba{0.86f, 0.87f, 0.88f, 1}, kTeeth, std::min(1.0, cc * 4));
    col = mix(col, Rgba{0.90f, 0.84f, 0.70f, 1}, std::max(0.0, cc - 0.6) * 2);
    return m.add(p, shade(col, shade_f));
  };
  const uint32_t bottom = point(-kPi / 2, 0), top = point(kPi / 2, 0);
  std::vector<uint32_t> ring;
  for (int i = 1; i < kRings; ++i)
    for (int k = 0; k < kSeg; ++k)
      ring.push_back(point(-kPi / 2 + kPi * i / kRings, 2 * kPi * k / kSeg));
  const auto at = [&](int i, int k) {
    return ring[static_cast<size_t>((i - 1) * kSeg + (k % kSeg))];
  };
  const auto out = [&](uint32_t v) { return m.positions[v] - centre; };
  for (int k = 0; k < kSeg; ++k) {
    m.triangle(bottom, at(1, k), at(1, k + 1), up * -1);
    for (int i = 1; i + 1 < kRings; ++i)
      m.quad(at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k), out(at(i, k)));
    m.triangle(top, at(kRings - 1, k), at(kRings - 1, k + 1), up);
  }
}

}  // namespace

Teeth make_teeth(const Anchors& a, bool upper) {
  Teeth out;
  Mesh& m = out.mesh;
  const double y_slit = 0.5 * (a.lip_upper_inner.y + a.lip_lower_inner.y);
  const double half_w =
      (0.62 * std::abs(a.lip_corner_left.x - a.lip_corner_right.x) * 0.5 + 0.008) *
      (upper ? 1.0 : 0.95);
  const double depth = 0.030;  // arch depth from the incisors back to the last molar
  // The upper incisors' labial faces 4.5 mm behind the inner lips; the lower ones behind
  // the upper ones' edges (an overjet), their edges 1 mm above the upper edges (overbite).
  const double z_front = a.lip_upper_inner.z - (upper ? 0.0045 : 0.0072);
  const double k = depth / (half_w * half_w);
  // The upper edges 2.5 mm below the lips' slit, showing under a relaxed open upper lip;
  // the lower ones 1 mm above them (overbite), behind them and under the lower lip.
  const double y_edge = upper ? y_slit - 0.0025 : y_slit - 0.0015;
  // Crowns from the midline back: central and lateral incisor, canine, two premolars, the
  // first molar (mm: width, height, thickness, taper of the thickness at the edge).
  struct Tooth {
    double w, h, th, taper;
  };
  const std::array<Tooth, 6> upper_set{{{8.6, 10.0, 6.5, 0.35},
                                        {6.6, 8.6, 6.0, 0.35},
                                        {7.6, 9.6, 7.5, 0.45},
                                        {7.0, 8.0, 8.5, 0.8},
                                        {6.6, 7.6, 8.5, 0.8},
                                        {10.2, 7.0, 10.0, 0.9}}};
  const std::array<Tooth, 6> lower_set{{{5.4, 8.6, 5.8, 0.35},
                                        {5.9, 8.6, 6.0, 0.35},
                                        {6.9, 9.8, 7.0, 0.45},
                                        {7.0, 8.0, 7.5, 0.8},
                                        {7.1, 7.6, 8.0, 0.8},
                                        {11.2, 7.0, 10.0, 0.9}}};
  const auto& set = upper ? upper_set : lower_set;
  // The arch's arc length from the midline (x >= 0), tabulated to place the crowns.
  constexpr int kSteps = 400;
  std::vector<double> arc(kSteps + 1, 0.0);
  for (int i = 1; i <= kSteps; ++i) {
    const double x0 = half_w * (i - 1) / kSteps, x1 = half_w * i / kSteps;
    arc[i] = arc[i - 1] + std::hypot(x1 - x0, k * (x1 * x1 - x0 * x0));
  }
  double total = 0;
  for (const Tooth& t : set) total += t.w * 0.001;
  // The crowns fill the arch: their widths scale with the mouth, and so, half as much,
  // their heights and thicknesses.
  const double scale = arc[kSteps] / total;
  const double soft = std::sqrt(scale);
  const auto x_at = [&](double s) {
    const auto it = std::lower_bound(arc.begin(), arc.end(), s);
    const size_t i = std::clamp<size_t>(static_cast<size_t>(it - arc.begin()), 1, kSteps);
    const double f = (s - arc[i - 1]) / std::max(arc[i] - arc[i - 1], 1e-12);
    return half_w * (static_cast<double>(i - 1) + std::clamp(f, 0.0, 1.0)) / kSteps;
  };

  // The gum: a ribbon along the arch over the crowns' roots (its first vertices are the
  // feature points' midline ones, as before the crowns).
  const double root_h = set[0].h * 0.001 * soft;
  const double gum_lo = upper ? y_edge + root_h - 0.0018 : y_edge - root_h - 0.0040;
  const double gum_hi = upper ? y_edge + root_h + 0.0040 : y_edge - root_h + 0.0018;
  constexpr int kHalf = 8;
  struct Sample {
    uint32_t ft, fb, bt, bb;
    Vec3 n, t;
  };
  std::vector<Sample> gum;
  for (int i = -kHalf; i <= kHalf; ++i) {
    const double x = half_w * i / kHalf;
    const double z = z_front - k * x * x;
    const Vec3 n = normalize({2 * k * x, 0, 1});
    const Vec3 t = normalize({1, 0, -2 * k * x});
    const double thick = (0.0075 + 0.0035 * std::abs(static_cast<double>(i)) / kHalf) * soft;
    const Vec3 front = Vec3{x, 0, z} + n * 0.0006, back = front - n * thick;
    const Rgba g = shade(kGum, 1.0 - 0.4 * std::abs(static_cast<double>(i)) / kHalf);
    // Upper: ft is the top (root side); lower: ft is the top (crown side).
    gum.push_back({m.add(front + Vec3{0, gum_hi, 0}, g), m.add(front + Vec3{0, gum_lo, 0}, g),
                   m.add(back + Vec3{0, gum_hi, 0}, g), m.add(back + Vec3{0, gum_lo, 0}, g), n, t});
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
  // Upper: 9.8 is the gum's top at the midline; lower: 9.9 is its bottom.
  out.mid_top = gum[kHalf].ft;
  out.mid_bottom = gum[kHalf].fb;

  double best = 1e9;
  uint32_t edge_vertex = 0;
  for (int side : {1, -1}) {
    double s = 0;
    for (size_t i = 0; i < set.size(); ++i) {
      const Tooth& tooth = set[i];
      const double w = tooth.w * 0.001 * scale;
      const double xc = side * x_at(s + 0.5 * w);
      s += w;
      const double z = z_front - k * xc * xc;
      const Vec3 n = normalize({2 * k * xc, 0, 1});
      const Vec3 t = normalize({1, 0, -2 * k * xc});
      // Darker further back in the mouth (less light reaches there).
      const double shade_f = 1.0 - 0.5 * std::clamp((z_front - z) / depth, 0.0, 1.0);
      const uint32_t first = static_cast<uint32_t>(m.positions.size());
      add_crown(m, Vec3{xc, y_edge, z} - n * (0.5 * tooth.th * 0.001 * soft), t, n, w * 0.97,
                tooth.th * 0.001 * soft, tooth.h * 0.001 * soft, upper, tooth.taper, shade_f);
      if (i == 0 && side == 1) {
        // The central incisor's front edge vertex nearest the midline: 9.10 / 9.11.
        for (uint32_t v = first; v < m.positions.size(); ++v) {
          const Vec3 p = m.positions[v];
          const double d = std::abs(p.x) + 4 * std::abs(p.y - y_edge) + std::abs(p.z - z);
          if (d < best) best = d, edge_vertex = v;
        }
      }
    }
  }
  if (upper)
    out.mid_bottom = edge_vertex;
  else
    out.mid_top = edge_vertex;
  return out;
}

Tongue make_tongue(const Anchors& a) {
  Tongue out;
  Mesh& m = out.mesh;
  const double y_slit = 0.5 * (a.lip_upper_inner.y + a.lip_lower_inner.y);
  const double half_w = 0.5 * std::abs(a.lip_corner_left.x - a.lip_corner_right.x);
  const Vec3 c{0, y_slit - 0.0120, a.lip_upper_inner.z - 0.0400};
  const Vec3 r{0.72 * half_w, 0.0065, 0.0280};
  constexpr int kRings = 12, kSeg = 16;
  // Poles on the z axis: the front pole is the tip. The lower half is flattened.
  out.tip = m.add(c + Vec3{0, 0, r.z}, kTongue);
  const uint32_t back = m.add(c - Vec3{0, 0, r.z}, kTongue);
  std::vector<uint32_t> ring;
  for (int i = 1; i < kRings; ++i)
    for (int k = 0; k < kSeg; ++k) {
      const double al = kPi * i / kRings, be = 2 * kPi * k / kSeg;
      const double y = std::sin(al) * std::sin(be);
      // A shallow groove along the top midline.
      const double groove = y > 0 ? 0.0012 * std::exp(-std::pow(std::cos(be) / 0.25, 2)) : 0.0;
      const Vec3 p = c + Vec3{r.x * std::sin(al) * std::cos(be),
                              r.y * y * (y < 0 ? 0.45 : 1.0) - groove, r.z * std::cos(al)};
      // Darker toward the back, where little light reaches.
      ring.push_back(m.add(p, shade(kTongue, 0.55 + 0.45 * (0.5 + 0.5 * std::cos(al)))));
    }
  const auto at = [&](int i, int k) {
    return ring[static_cast<size_t>((i - 1) * kSeg + (k % kSeg))];
  };
  const auto out_dir = [&](uint32_t v) { return m.positions[v] - c; };
  for (int k = 0; k < kSeg; ++k) {
    m.triangle(out.tip, at(1, k), at(1, k + 1), {0, 0, 1});
    for (int i = 1; i + 1 < kRings; ++i)
      m.quad(at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k), out_dir(at(i, k)));
    m.triangle(back, at(kRings - 1, k), at(kRings - 1, k + 1), {0, 0, -1});
  }
  out.body = at(kRings / 2, kSeg / 4);
  out.left = at(kRings / 2, 0);
  out.right = at(kRings / 2, kSeg / 2);
  return out;
}

Mesh make_eyebrows(const Anchors& a, const Mesh& skin) {
  Mesh m;
  constexpr int kAlong = 16, kAcross = 4;
  for (const auto* brow : {&a.brow_left, &a.brow_right}) {
    const Vec3 inner = (*brow)[0], top = (*brow)[1], outer = (*brow)[2];
    std::vector<uint32_t> grid;
    for (int i = 0; i <= kAlong; ++i) {
      const double t = static_cast<double>(i) / kAlong;
      const Vec3 c = through3(inner, top, outer, t);
      // Thick near the head of the brow (rounded off at its very start), thin at its tail;
      // the lower edge follows the curve.
      const double width = (0.0068 * (1 - 0.6 * t) + 0.0012) * std::min(1.0, 0.6 + 5 * t);
      for (int j = 0; j <= kAcross; ++j) {
        const double u = static_cast<double>(j) / kAcross;
        const Vec3 target = c + Vec3{0, (u - 0.25) * width, 0};
        Vec3 hit, n;
        if (!raycast(skin, target + Vec3{0, 0, 0.08}, {0, 0, -1}, hit, n))
          hit = target, n = {0, 0, 1};
        const double lift = 0.0006 + 0.0005 * std::sin(kPi * u);
        const uint32_t id =
            m.add(hit + n * lift,
                  shade(kBrow, 1.0 + 0.18 * jitter(static_cast<uint32_t>(m.positions.size()))));
        grid.push_back(id);
      }
    }
    const auto g = [&](int i, int j) { return grid[static_cast<size_t>(i * (kAcross + 1) + j)]; };
    for (int i = 0; i < kAlong; ++i)
      for (int j = 0; j < kAcross; ++j) {
        const Vec3 n = normalize(cross(m.positions[g(i + 1, j)] - m.positions[g(i, j)],
                                       m.positions[g(i, j + 1)] - m.positions[g(i, j)]));
        // The ribbon faces forward (away from the skull).
        const Vec3 outward = n.z >= 0 ? n : n * -1;
        m.quad(g(i, j), g(i + 1, j), g(i + 1, j + 1), g(i, j + 1), outward);
      }
  }
  return m;
}

Hair make_hair(const Anchors& a, const Mesh& skin, Vec3 skull_top) {
  Hair out;
  Mesh& m = out.mesh;
  // The hairline as a height over the azimuth around the head's vertical axis: in front
  // through 11.1 and flat to 11.2/11.3, receding at the temples, just over the ears, and
  // down to the nape at the back. A vertex above the line is under hair.
  const double zc = 0.5 * (a.ear_top_left.z + a.ear_top_right.z);
  const double ear_y = 0.5 * (a.ear_top_left.y + a.ear_top_right.y);
  const double th_front = std::atan2(std::abs(a.hairline_left.x - a.hairline_right.x) * 0.5,
                                     0.5 * (a.hairline_left.z + a.hairline_right.z) - zc);
  const double y_corner = 0.5 * (a.hairline_left.y + a.hairline_right.y);
  const std::array<std::pair<double, double>, 7> table = {{
      {0.0, a.hairline_mid.y},
      {th_front, y_corner},
      {70 * kPi / 180, 0.5 * (y_corner + ear_y) - 0.004},
      {95 * kPi / 180, ear_y + 0.004},
      {125 * kPi / 180, ear_y - 0.030},
      {155 * kPi / 180, a.skull_back.y - 0.085},
      {kPi, a.skull_back.y - 0.095},
  }};
  const auto line_y = [&](Vec3 p) {
    const double th = std::abs(std::atan2(p.x, p.z - zc));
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
    field[v] = skin.positions[v].y - line_y(skin.positions[v]);
  m = clip(skin, field);
  const std::vector<Vec3> normals = m.vertex_normals();
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const Vec3 p = m.positions[v];
    const double d = p.y - line_y(p);
    const double thick = 0.0008 + 0.0075 * std::clamp(d / 0.035, 0.0, 1.0);
    m.positions[v] = p + normals[v] * thick;
    m.colors[v] = shade(kHair, 0.85 + 0.15 * jitter(static_cast<uint32_t>(v)));
  }
  double best = std::numeric_limits<double>::max();
  for (uint32_t v = 0; v < m.positions.size(); ++v) {
    const Vec3 d = m.positions[v] - (skull_top + Vec3{0, 0.01, 0});
    if (length(d) < best) {
      best = length(d);
      out.top = v;
    }
  }
  return out;
}

void color_skin(Mesh& skin, const LipContours& lips, uint32_t mouth_seed, Vec3 head_centre,
                const std::array<Vec3, 2>& cheeks) {
  const Rgba base{0.84f, 0.64f, 0.53f, 1}, lip{0.70f, 0.36f, 0.36f, 1},
      cheek{0.86f, 0.55f, 0.48f, 1}, inside{0.30f, 0.09f, 0.10f, 1}, deep{0.05f, 0.015f, 0.02f, 1};
  const std::vector<Vec3> normals = skin.vertex_normals();
  // y of a contour (left to right points) at x, or nothing outside it.
  const auto contour_y = [](const std::vector<Vec3>& c, double x, double& y, double& z) {
    for (size_t i = 0; i + 1 < c.size(); ++i) {
      const double x0 = c[i].x, x1 = c[i + 1].x;
      if ((x - x0) * (x - x1) <= 0 && x0 != x1) {
        const double t = (x - x0) / (x1 - x0);
        y = c[i].y + t * (c[i + 1].y - c[i].y);
        z = c[i].z + t * (c[i + 1].z - c[i].z);
        return true;
      }
    }
    return false;
  };
  for (size_t v = 0; v < skin.positions.size(); ++v) {
    const Vec3 p = skin.positions[v];
    Rgba c = base;
    for (const Vec3& ch : cheeks)
      c = mix(c, cheek, 0.45 * std::exp(-std::pow(length(p - ch) / 0.022, 2)));
    double yo = 0, yi = 0, zo = 0, zi = 0, lip_t = 0;
    // Upper lip: between the outer contour and the inner one; lower lip likewise. A soft
    // edge of 1.2 mm outside the outer contour.
    if (contour_y(lips.upper_outer, p.x, yo, zo) && contour_y(lips.upper_inner, p.x, yi, zi) &&
        p.y >= yi - 0.0005 && p.z > zi - 0.006)
      lip_t = std::clamp((yo + 0.0012 - p.y) / 0.0012, 0.0, 1.0);
    if (contour_y(lips.lower_outer, p.x, yo, zo) && contour_y(lips.lower_inner, p.x, yi, zi) &&
        p.y <= yi + 0.0005 && p.z > zi - 0.006)
      lip_t = std::max(lip_t, std::clamp((p.y - (yo - 0.0012)) / 0.0012, 0.0, 1.0));
    c = mix(c, lip, lip_t);
    skin.colors[v] = c;
  }
  // The mouth interior: vertices reachable from the seed over inward-facing vertices.
  std::vector<std::vector<uint32_t>> adj(skin.positions.size());
  for (const auto& t : skin.triangles)
    for (int k = 0; k < 3; ++k)
      adj[t[k]].push_back(t[(k + 1) % 3]), adj[t[(k + 1) % 3]].push_back(t[k]);
  std::vector<char> seen(skin.positions.size(), 0);
  std::queue<uint32_t> q;
  q.push(mouth_seed);
  seen[mouth_seed] = 1;
  const double z_lips = lips.upper_inner[lips.upper_inner.size() / 2].z;
  while (!q.empty()) {
    const uint32_t v = q.front();
    q.pop();
    const Vec3 p = skin.positions[v];
    // Lip-coloured at the lips' inner edge, dark red within 5 mm, nearly black 2 cm in: a
    // cavity that stays dark when the jaw opens.
    const double depth = std::clamp((z_lips - p.z) / 0.02, 0.0, 1.0);
    skin.colors[v] = mix(mix(lip, inside, std::clamp(depth * 4, 0.0, 1.0)), deep, depth);
    for (uint32_t w : adj[v]) {
      if (seen[w]) continue;
      const Vec3 pw = skin.positions[w];
      if (dot(normals[w], normalize(pw - head_centre)) > 0.15) continue;
      seen[w] = 1;
      q.push(w);
    }
  }
}

}  // namespace m4face::headgen
