#include "m4face/conformance/probe.h"

#include <algorithm>
#include <bitset>
#include <cmath>
#include <cstdio>
#include <optional>

#include "m4face/face/geometry.h"
#include "m4face/face/vec3.h"

namespace m4face::conformance {
namespace {

using namespace drive;

using V3 = face::Vec3;
using namespace face::vec3_ops;

using RegionMask = std::bitset<face::kNumRegions>;
constexpr int kRotationSteps = 16;

std::string fmt(const char* f, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

bool is_head(Target t) {
  return t == Target::kHeadPitch || t == Target::kHeadYaw || t == Target::kHeadRoll;
}

enum class Part { kFinite, kMotion, kLocality, kFlips };

// The signed angle from a to b about the unit `axis` (their components across it).
double signed_angle(const V3& a, const V3& b, const V3& axis) {
  const V3 pa = a - axis * dot(a, axis), pb = b - axis * dot(b, axis);
  return std::atan2(dot(axis, cross(pa, pb)), dot(pa, pb));
}

class Prober {
 public:
  Prober(Driver& driver, const ConformanceSettings& settings)
      : driver_(driver),
        face_(driver.face()),
        settings_(settings),
        neutral_(face_.positions),
        out_(face_.positions.size()) {
    face_size_ = 0;
    for (size_t v = 0; v + 1 < face_.vertex_count(); v += 97)
      face_size_ = std::max(face_size_, norm(vertex(neutral_, v) - vertex(neutral_, 0)));
    face_size_ = std::max(face_size_, 1e-9);
    for (size_t t = 0; t < face_.triangle_count(); ++t) {
      const uint32_t v0 = face_.triangles[t * 3];
      if (v0 < face_.vertex_part.size() &&
          face_.parts[face_.vertex_part[v0]].kind == face::PartKind::kSkin) {
        // The neutral normal, computed once (count_flips compares every pose with it);
        // degenerate triangles are left out.
        const uint32_t* tri = &face_.triangles[t * 3];
        const V3 n0 = cross(vertex(neutral_, tri[1]) - vertex(neutral_, tri[0]),
                            vertex(neutral_, tri[2]) - vertex(neutral_, tri[0]));
        if (norm(n0) < 1e-12 * face_size_ * face_size_) continue;
        flip_triangles_.push_back(static_cast<uint32_t>(t));
        flip_normals_.push_back(n0);
      }
    }
    // The skin one-rings: a skin vertex's ring in the face's topology (parts share no
    // vertex, so every triangle around a skin vertex is skin); other vertices have none.
    const size_t nv = face_.vertex_count();
    topology_ = &face::current_topology(face_, topology_scratch_);
    near_.assign(nv, 0);
    if (settings_.reference_regions.size() != nv) settings_.reference_regions = face_.vertex_region;
  }

  Prober(const Prober&) = delete;  // topology_ may point into the object
  Prober& operator=(const Prober&) = delete;

  std::span<const float> positions() const { return out_; }

  ProbeResult probe(int fap, double value) {
    if (!driver_.mapper().routable(fap)) return measure(fap, value);
    FapValues values;
    values.at(fap) = value;
    driver_.apply(values, out_, {});
    return measure(fap, value);
  }

  // What probe(fap, value) finds when the driver's apply gave `positions`.
  ProbeResult measure(int fap, double value, std::span<const float> positions) {
    if (positions.size() == out_.size() && positions.data() != out_.data())
      std::copy(positions.begin(), positions.end(), out_.begin());
    return measure(fap, value);
  }

  // The checks of FAP `fap` at `value` on the positions in out_.
  ProbeResult measure(int fap, double value) {
    ProbeResult r;
    r.fap = fap;
    r.value = value;
    const Route& route = standard_routing()[fap - 1];
    const MotionMapper& mapper = driver_.mapper();
    if (!mapper.routable(fap)) {
      r.skipped = true;
      r.failure = mapper.unroutable_reason(fap);
      return r;
    }

    for (float x : out_)
      if (!std::isfinite(x)) {
        fail(r, Part::kFinite, "a position is not finite");
        return r;
      }

    const double amount = physical_amount(route, value, face_.fapus);
    const double floor = settings_.near_zero_fapu0 * face_.fapus.get(route.unit) * 1024;
    std::optional<V3> head_axis;
    double head_angle = 0;
    if (is_head(route.target)) {
      head_axis = route.axis;
      head_angle = amount;
    }

    switch (route.target) {
      case Target::kPoint:
      case Target::kJawThrust:
      case Target::kJawShift:
      case Target::kEyeThrust:
        check_translation(r, route, amount, floor, true);
        break;
      case Target::kJawOpen:
      case Target::kUpperLid:
      case Target::kLowerLid:
        check_translation(r, route, amount, floor, false);
        break;
      case Target::kEyeYaw:
      case Target::kEyePitch:
      case Target::kHeadPitch:
      case Target::kHeadYaw:
      case Target::kHeadRoll:
        check_rotation(r, route, amount);
        break;
      case Target::kTongueRoll:
        check_tongue_roll(r, route, amount);
        break;
      case Target::kPupil:
        check_still(r, route.feature_point, floor);
        r.expected = std::abs(amount) / 2;  // change of the pupil's radius
        break;
    }
    if (!is_head(route.target)) check_locality(r, route);
    if (settings_.check_flips) check_flips(r, head_axis, head_angle);
    return r;
  }

  int count_flips(std::span<const float> positions, const std::optional<V3>& axis,
                  double angle) const {
    int flipped = 0;
    for (size_t i = 0; i < flip_triangles_.size(); ++i) {
      const uint32_t* tri = &face_.triangles[static_cast<size_t>(flip_triangles_[i]) * 3];
      // A triangle none of whose corners moved keeps its neutral normal: not flipped.
      if (still(positions, tri[0]) && still(positions, tri[1]) && still(positions, tri[2]))
        continue;
      const V3& n0 = flip_normals_[i];
      const V3 n1 = cross(vertex(positions, tri[1]) - vertex(positions, tri[0]),
                          vertex(positions, tri[2]) - vertex(positions, tri[0]));
      bool ok = dot(n0, n1) > 0;
      // Under a head rotation the neck may turn by any fraction of the angle: a triangle
      // is flipped only if no fraction of the rotation keeps it facing the same way.
      for (int k = 1; axis && !ok && k <= kRotationSteps; ++k)
        ok = dot(rotate(n0, *axis, angle * k / kRotationSteps), n1) > 0;
      if (!ok) ++flipped;
    }
    return flipped;
  }

 private:
  // Vertex v is where the neutral face has it (a NaN is not).
  bool still(std::span<const float> p, size_t v) const {
    return p[v * 3] == neutral_[v * 3] && p[v * 3 + 1] == neutral_[v * 3 + 1] &&
           p[v * 3 + 2] == neutral_[v * 3 + 2];
  }

  void fail(ProbeResult& r, Part part, const std::string& why) {
    r.passed = false;
    if (part == Part::kFinite) r.finite = false;
    if (part == Part::kMotion) r.motion_ok = false;
    if (part == Part::kLocality) r.locality_ok = false;
    if (!r.failure.empty()) r.failure += "; ";
    r.failure += why;
  }

  // Neutral and deformed position of feature point `fp`, if it is a vertex.
  std::optional<std::pair<V3, V3>> fp_motion(int fp) const {
    const face::FeaturePoint& p = face_.feature_points[fp];
    if (!p.present || p.vertex < 0 || static_cast<size_t>(p.vertex) >= face_.vertex_count())
      return std::nullopt;
    const size_t v = static_cast<size_t>(p.vertex);
    return std::make_pair(vertex(neutral_, v), vertex(out_, v));
  }

  void check_translation(ProbeResult& r, const Route& route, double amount, double floor,
                         bool full_vector) {
    auto m = fp_motion(route.feature_point);
    if (!m) {
      fail(r, Part::kMotion, "its feature point is not a vertex");
      return;
    }
    const V3 moved = m->second - m->first;
    const V3 expected = route.axis * amount;
    r.expected = std::abs(amount);
    const double tol = std::max(settings_.displacement_tolerance * std::abs(amount), floor);
    r.error = full_vector ? norm(moved - expected) : std::abs(dot(moved, route.axis) - amount);
    r.along_expected = amount;
    r.along_measured = dot(moved, route.axis);
    r.tolerance = tol;
    r.fp_displacement = moved;
    if (r.error > tol)
      fail(r, Part::kMotion,
           fmt("feature point moved %.6g along the axis, expected %.6g", dot(moved, route.axis),
               amount) +
               fmt(" (error %.3g > tolerance %.3g)", r.error, tol));
  }

  void check_still(ProbeResult& r, int fp, double floor) {
    auto m = fp_motion(fp);
    if (!m) return;
    r.error = norm(m->second - m->first);
    r.along_measured = r.error;
    r.tolerance = floor;
    r.fp_displacement = m->second - m->first;
    if (r.error > floor)
      fail(r, Part::kMotion, fmt("the pupil centre moved %.3g (> %.3g)", r.error, floor));
  }

  // A second point on the same rigid body as `fp`, far from it.
  std::optional<size_t> partner(const Route& route) const {
    if (is_head(route.target)) {
      for (const char* name : {"11.4", "11.6", "10.1", "10.2"}) {
        const face::FeaturePoint* p = face_.feature_point(name);
        if (p && p->present && p->vertex >= 0) return static_cast<size_t>(p->vertex);
      }
      return std::nullopt;
    }
    const face::FeaturePoint& p = face_.feature_points[route.feature_point];
    if (!p.present || p.vertex < 0) return std::nullopt;
    const face::Part& part = face_.parts[face_.vertex_part[static_cast<size_t>(p.vertex)]];
    const V3 a = vertex(neutral_, static_cast<size_t>(p.vertex));
    size_t best = part.first_vertex;
    double best_d = -1;
    for (size_t v = part.first_vertex; v < part.first_vertex + part.vertex_count; ++v) {
      double d = norm(vertex(neutral_, v) - a);
      if (d > best_d) best_d = d, best = v;
    }
    return best;
  }

  void check_rotation(ProbeResult& r, const Route& route, double angle) {
    const int fp = is_head(route.target) ? *fapu::feature_point_index("9.3") : route.feature_point;
    auto m = fp_motion(fp);
    std::optional<size_t> other = partner(route);
    if (!m || !other) {
      fail(r, Part::kMotion, "no pair of vertices to measure the rotation on");
      return;
    }
    const V3 d0 = m->first - vertex(neutral_, *other);
    const V3 d1 = m->second - vertex(out_, *other);
    const V3 want = rotate(d0, route.axis, angle);
    const double perp = norm(d0 - route.axis * dot(d0, route.axis));
    const double err = norm(d1 - want);
    const double tol = settings_.rotation_tolerance * std::abs(angle) * perp + 4e-6 * norm(d0);
    r.expected = std::abs(angle) * perp;
    r.error = perp > 0 ? err / perp : err;
    r.along_expected = angle;
    r.along_measured = signed_angle(d0, d1, route.axis);
    r.tolerance = perp > 0 ? tol / perp : tol;
    r.fp_displacement = m->second - m->first;
    if (err > tol)
      fail(r, Part::kMotion,
           fmt("rotation off by %.3g rad for an angle of %.6g rad", r.error, angle));
  }

  void check_tongue_roll(ProbeResult& r, const Route& route, double angle) {
    const int fps[2] = {route.feature_point, route.feature_point + 1};
    auto a = fp_motion(fps[0]);
    auto b = fp_motion(fps[1]);
    if (!a || !b) {
      fail(r, Part::kMotion, "6.3 or 6.4 is not a vertex");
      return;
    }
    const V3 c = (a->first + b->first) * 0.5;
    const std::pair<V3, V3>* m[2] = {&*a, &*b};
    for (int i = 0; i < 2; ++i) {
      const V3 rel = m[i]->first - c;
      const V3 want = rotate(rel, route.axis, i == 0 ? angle : -angle) - rel;
      const V3 got = m[i]->second - m[i]->first;
      const double radius = norm(rel);
      const double err = norm(got - want);
      r.expected = std::max(r.expected, norm(want));
      r.error = std::max(r.error, radius > 0 ? err / radius : err);
      const double tol =
          settings_.rotation_tolerance * std::abs(angle) * radius + 1e-6 * face_size_;
      if (i == 0) {
        r.along_expected = angle;
        r.along_measured = signed_angle(rel, m[i]->second - c, route.axis);
        r.tolerance = radius > 0 ? tol / radius : tol;
        r.fp_displacement = got;
      }
      if (err > tol)
        fail(r, Part::kMotion,
             fmt("tongue border off by %.3g rad for a roll of %.6g rad", err / radius, angle));
    }
  }

  RegionMask allowed_regions(const Route& route) const {
    RegionMask m;
    auto add = [&](face::Region reg) { m.set(static_cast<size_t>(reg)); };
    const bool left = route.side != 1;
    switch (route.target) {
      case Target::kPoint:
      case Target::kTongueRoll: {
        const auto& points = driver_.deformer().design().points;
        int32_t cp = driver_.mapper().control_of(route.feature_point);
        if (cp >= 0) add(points[static_cast<size_t>(cp)].region);
        if (route.target == Target::kTongueRoll) {
          int32_t cp2 = driver_.mapper().control_of(route.feature_point + 1);
          if (cp2 >= 0) add(points[static_cast<size_t>(cp2)].region);
        }
        // The lip corners belong to both lips.
        const std::string_view name = fapu::feature_points()[route.feature_point].name;
        if (name == "2.4" || name == "2.5" || name == "8.3" || name == "8.4") {
          add(face::Region::kUpperMouth);
          add(face::Region::kLowerMouth);
        }
        break;
      }
      case Target::kJawOpen:
      case Target::kJawThrust:
      case Target::kJawShift:
        add(face::Region::kLowerMouth);
        add(face::Region::kTeethLower);
        add(face::Region::kTongue);
        break;
      case Target::kUpperLid:
      case Target::kLowerLid:
        add(left ? face::Region::kEyelidLeft : face::Region::kEyelidRight);
        break;
      case Target::kEyeYaw:
      case Target::kEyePitch:
      case Target::kEyeThrust:
      case Target::kPupil:
        add(left ? face::Region::kEyeballLeft : face::Region::kEyeballRight);
        break;
      default:
        m.set();
    }
    // Regions reached through passive control points, transitively.
    const auto& points = driver_.deformer().design().points;
    for (bool grew = true; grew;) {
      grew = false;
      for (const deform::ControlPoint& p : points) {
        if (p.role != deform::CpRole::kPassive || p.driver == face::Region::kCount) continue;
        const size_t from = static_cast<size_t>(p.driver), to = static_cast<size_t>(p.region);
        if (from < m.size() && to < m.size() && m.test(from) && !m.test(to)) {
          m.set(to);
          grew = true;
        }
      }
    }
    return m;
  }

  void check_locality(ProbeResult& r, const Route& route) {
    const RegionMask allowed = allowed_regions(route);
    const double limit = settings_.leak_tolerance * r.expected + 1e-6 * face_size_;
    r.leak_limit = limit;
    const std::vector<face::Region>& regions = settings_.reference_regions;
    // The skin triangles around a control point that moves are the FAP's too: its
    // one-ring may move (the fold guard makes it give way where a triangle between the
    // point and two still vertices would turn over).
    const uint32_t mark = ++near_mark_;
    for (const deform::ControlPoint& cp : driver_.deformer().design().points) {
      if (cp.role != deform::CpRole::kActive || cp.vertex < 0 ||
          !allowed.test(static_cast<size_t>(cp.region)))
        continue;
      const size_t v = static_cast<size_t>(cp.vertex);
      if (norm(vertex(out_, v) - vertex(neutral_, v)) == 0) continue;
      if (v >= face_.vertex_part.size() ||
          face_.parts[face_.vertex_part[v]].kind != face::PartKind::kSkin)
        continue;
      for (const uint32_t w : topology_->one_ring(static_cast<uint32_t>(v))) near_[w] = mark;
    }
    size_t worst = 0;
    for (size_t v = 0; v < face_.vertex_count(); ++v) {
      if (allowed.test(static_cast<size_t>(regions[v])) || near_[v] == mark || still(out_, v))
        continue;
      const double d = norm(vertex(out_, v) - vertex(neutral_, v));
      if (d > r.max_leak) r.max_leak = d, worst = v;
    }
    if (r.max_leak > limit) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "vertex %zu in region %s moved %.3g (> %.3g)", worst,
                    std::string(face::region_name(regions[worst])).c_str(), r.max_leak, limit);
      fail(r, Part::kLocality, buf);
    }
  }

  void check_flips(ProbeResult& r, const std::optional<V3>& axis, double angle) {
    r.flipped = count_flips(out_, axis, angle);
    if (r.flipped > 0) fail(r, Part::kFlips, std::to_string(r.flipped) + " skin triangles flipped");
  }

  Driver& driver_;
  const face::FaceModel& face_;
  ConformanceSettings settings_;
  std::span<const float> neutral_;
  std::vector<float> out_;
  std::vector<uint32_t> flip_triangles_;  // the skin's triangles that are not degenerate
  std::vector<V3> flip_normals_;          // their neutral normals (not normalised)
  face::Topology topology_scratch_;       // when the face's own is stale (face::current_topology)
  const face::Topology* topology_ = nullptr;
  std::vector<uint32_t> near_;  // marks
  uint32_t near_mark_ = 0;
  double face_size_ = 1;
};

}  // namespace

double conformance_range(int fap) {
  const fapu::FapInfo& info = fapu::fap(fap);
  if (fap == 47) return 300.0 * info.qp;
  if (info.motion == fapu::Motion::kRotate) return static_cast<double>(info.i_max) * info.qp;
  return info.i_max;
}

class FapProber::Impl : public Prober {
 public:
  using Prober::Prober;
};

FapProber::FapProber(Driver& driver, const ConformanceSettings& settings)
    : impl_(std::make_unique<Impl>(driver, settings)) {}
FapProber::~FapProber() = default;
ProbeResult FapProber::probe(int fap, double value) {
  return impl_->probe(fap, value);
}
ProbeResult FapProber::measure(int fap, double value, std::span<const float> positions) {
  return impl_->measure(fap, value, positions);
}
std::span<const float> FapProber::positions() const {
  return impl_->positions();
}
int FapProber::count_flips(std::span<const float> positions, const std::array<double, 3>& head_axis,
                           double head_angle) const {
  std::optional<V3> axis;
  if (head_angle != 0 && norm(head_axis) > 0) axis = head_axis;
  return impl_->count_flips(positions, axis, head_angle);
}

ProbeResult probe_fap(Driver& driver, int fap, double value, const ConformanceSettings& settings) {
  Prober p(driver, settings);
  return p.probe(fap, value);
}

std::vector<ProbeResult> probe_all(Driver& driver, const ConformanceSettings& settings) {
  Prober p(driver, settings);
  std::vector<ProbeResult> results;
  for (int f = 3; f <= fapu::kNumFaps; ++f)
    for (double k : settings.fractions) results.push_back(p.probe(f, k * conformance_range(f)));
  return results;
}

}  // namespace m4face::conformance
