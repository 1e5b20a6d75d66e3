// Eye clearance (eye_clearance.h; docs/method.md §4 "Eye clearance").
#include "eye_clearance.h"

#include <algorithm>
#include <cmath>

namespace m4face::deform {

double EyeClearance::carried_distance(double d, double t, double w) {
  if (d >= t) return d;
  if (d <= t - 2 * w) return t - w;
  const double s = d - t + 2 * w;
  return t - w + s * s / (4 * w);
}

EyeClearance::EyeClearance(const face::FaceModel& f, const RigidSetup& rigid,
                           std::span<const int8_t> plan) {
  const size_t nv = f.vertex_count();
  // The sphere: about the eye's rotation centre, through its farthest vertex outside the
  // cornea (the eyeball mesh is no perfect sphere: on the default head it reaches 0.7 mm
  // beyond the fitted one), so that it holds the whole globe in every gaze.
  std::array<bool, 2> has_eye{};
  std::array<double, 2> radius{};
  for (size_t v = 0; v < nv && v < rigid.motion.size(); ++v) {
    const VertexMotion m = rigid.motion[v];
    if (m != VertexMotion::kEyeLeft && m != VertexMotion::kEyeRight) continue;
    const size_t e = m == VertexMotion::kEyeLeft ? 0 : 1;
    has_eye[e] = true;
    const Vec3 r = Vec3{f.positions[3 * v], f.positions[3 * v + 1], f.positions[3 * v + 2]} -
                   rigid.eye_centre[e];
    const double d = norm(r);
    if (d > 0 && dot(r, rigid.eye_axis[e]) < d * std::cos(rigid.iris_angle[e]))
      radius[e] = std::max(radius[e], d);
  }
  for (size_t e = 0; e < 2; ++e) {
    centre_[e] = rigid.eye_centre[e];
    if (!(radius[e] > 0)) radius[e] = rigid.eye_radius[e];
    onset_[e] = kOnset * radius[e];
    inside_onset_[e] = kInsideOnset * radius[e];
    radius_[e] = radius[e];
    if (!(radius[e] > 0)) has_eye[e] = false;
  }
  for (size_t v = 0; v < nv && v < plan.size() && v < rigid.motion.size(); ++v) {
    if (plan[v] < 0 || rigid.motion[v] != VertexMotion::kDffd) continue;
    if (v >= f.vertex_part.size() || f.parts[f.vertex_part[v]].kind != face::PartKind::kSkin)
      continue;
    const Vec3 p{f.positions[3 * v], f.positions[3 * v + 1], f.positions[3 * v + 2]};
    int best = -1;
    double best_d = 0;
    for (size_t e = 0; e < 2; ++e) {
      if (!has_eye[e]) continue;
      const double d = norm(p - centre_[e]);
      if (d > kReach * radius[e]) continue;
      if (best < 0 || d < best_d) {
        best = static_cast<int>(e);
        best_d = d;
      }
    }
    if (best < 0) continue;
    const double r = radius[static_cast<size_t>(best)];
    // The threshold's square as run() computes distances, so that a vertex at rest is
    // exactly at it (not carried by a rounding).
    const Vec3 q = p - centre_[static_cast<size_t>(best)];
    const double d2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
    const double lim = r * (1 + kMargin + kOnset);
    const bool inside = d2 < lim * lim;
    // Deep inside at rest (the lids' linings behind the globe): hidden, and left alone.
    if (d2 < (1 - kDepth) * (1 - kDepth) * r * r) continue;
    entries_.push_back({static_cast<uint32_t>(v), static_cast<uint8_t>(best), plan[v], inside,
                        inside ? std::sqrt(d2) : lim, inside ? d2 : lim * lim});
  }
  changed_.assign(entries_.size(), 0);
}

template <class T>
size_t EyeClearance::run(T* x, size_t stride, const std::array<Vec3, 2>& offset) {
  changed_count_ = 0;
  plans_ = 0;
  const std::array<Vec3, 2> c{centre_[0] + offset[0], centre_[1] + offset[1]};
  for (const Entry& en : entries_) {
    T* p = x + stride * en.vertex;
    const Vec3& ce = c[en.eye];
    const double dx = double(p[0]) - ce[0], dy = double(p[1]) - ce[1], dz = double(p[2]) - ce[2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 >= en.threshold2) continue;
    const double d = std::sqrt(d2);
    // At the centre itself the direction is lost: the vertex goes straight forward.
    const double to =
        carried_distance(d, en.threshold, en.inside ? inside_onset_[en.eye] : onset_[en.eye]);
    if (d > 1e-9 * en.threshold) {
      const double s = to / d;
      p[0] = static_cast<T>(ce[0] + s * dx);
      p[1] = static_cast<T>(ce[1] + s * dy);
      p[2] = static_cast<T>(ce[2] + s * dz);
    } else {
      p[2] = static_cast<T>(ce[2] + to);
    }
    changed_[changed_count_++] = en.vertex;
    plans_ |= uint64_t{1} << en.plan;
  }
  return changed_count_;
}

template size_t EyeClearance::run<float>(float*, size_t, const std::array<Vec3, 2>&);
template size_t EyeClearance::run<double>(double*, size_t, const std::array<Vec3, 2>&);

}  // namespace m4face::deform
