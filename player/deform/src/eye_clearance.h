// Rule (issue 16, the eyeball's edge always under the lids): skin never goes into an
// eyeball. docs/method.md §4 "Eye clearance".
//
// The DFFD moves the skin around the eye by translations: a cheek raise (lift_l_cheek /
// lift_r_cheek, FAPs 41/42, which joy and disgust send) carries the lower lid's skin and
// the cheek under it straight up through its passive points, while the eyeball stays where
// it is. On the default head joy moved the skin below the outer eye corners up to 5.8 mm
// into the eyeball's sphere (lift_cheek alone at 600: 7.7 mm), and there the grey eyeball
// showed through the skin; the procedural head, 3.4 mm. On a real face the lid and the cheek
// slide over the globe: the skin rides up and bulges out over it.
//
// So after the DFFD, the lid rotation and the fold guard, and before the rigid motion, each
// skin vertex that the DFFD moves and that lies near an eyeball is kept out of it: with d
// its distance from the eyeball's centre c (the sphere fitted to the eye part, rigid.h;
// moved forward by eye thrust), R the sphere's radius, d0 the vertex's neutral distance,
//
//     T  = min(R + margin + onset, d0)     the distance below which the vertex is carried
//     d' = d                                              if d >= T
//          T - onset + (d - T + 2 onset)^2 / (4 onset)    if T - 2 onset < d < T
//          T - onset                                      otherwise
//     v' = c + d' (v - c) / d                 (along the sphere's normal through v)
//
// margin = 0.03 R and onset = 0.05 R (0.44 and 0.74 mm on the default head): a vertex
// outside the sphere at rest never comes closer than R + margin, and one that the face
// already has inside it (the MakeHuman lids fold in behind the eyeball) sinks at most
// `onset` deeper. d' is C1 in d (a quadratic ramp, the slope going from 1 to 0), so a FAP
// ramp stays smooth; it is the identity at the neutral face and for any vertex farther
// than T, so a frame that brings no skin near an eye changes nothing. Moving along the
// radius keeps a triangle's orientation as seen from the centre: the rule turns nothing over.
//
// Only skin (PartKind::kSkin) moved by the DFFD is touched, and only vertices within
// kReach R of an eye centre at rest are looked at (farther ones would have to travel more
// than kReach - 1 radii). A face without eyeball vertices has no spheres and nothing to do.
// One instance per Deformer; apply() allocates nothing.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "geometry.h"
#include "m4face/face/face_model.h"
#include "rigid.h"

namespace m4face::deform {

class EyeClearance {
 public:
  static constexpr double kMargin = 0.03;  // of the eyeball's radius
  static constexpr double kOnset = 0.05;   // of the eyeball's radius
  // The onset of a vertex already nearer than R + margin + onset at rest, of the radius.
  static constexpr double kInsideOnset = 0.01;
  // Vertices deeper than this (of the radius) inside the sphere at rest are left alone.
  static constexpr double kDepth = 0.1;
  static constexpr double kReach = 2.5;  // radii: vertices farther at rest are not looked at

  EyeClearance() = default;
  // `plan`: #V, the region plan whose DFFD moves the vertex (< 64), or -1 (never touched).
  EyeClearance(const face::FaceModel& f, const RigidSetup& rigid, std::span<const int8_t> plan);

  // Carries the vertices of `x` (#V positions, `stride` values apart, x y z first) out of
  // the eyeballs, whose centres are moved by `offset` (eye thrust). Returns how many it
  // moved; changed() lists them, plans() their plans (bit i: plan i).
  size_t apply(float* x, size_t stride, const std::array<Vec3, 2>& offset) {
    return run(x, stride, offset);
  }
  size_t apply(double* x, size_t stride, const std::array<Vec3, 2>& offset) {
    return run(x, stride, offset);
  }
  std::span<const uint32_t> changed() const { return {changed_.data(), changed_count_}; }
  uint64_t plans() const { return plans_; }
  bool empty() const { return entries_.empty(); }
  // The sphere of eye e (0: the face's left) at rest: its centre and radius R.
  const Vec3& centre(size_t e) const { return centre_[e]; }
  double radius(size_t e) const { return radius_[e]; }

  // The rule's distance map d -> d' for threshold t and onset w (the formula above).
  static double carried_distance(double d, double t, double w);

 private:
  template <class T>
  size_t run(T* x, size_t stride, const std::array<Vec3, 2>& offset);

  struct Entry {
    uint32_t vertex;
    uint8_t eye;
    int8_t plan;
    bool inside;        // nearer than R + margin + onset at rest
    double threshold;   // T
    double threshold2;  // T^2
  };
  std::vector<Entry> entries_;
  std::array<Vec3, 2> centre_{};
  std::array<double, 2> radius_{}, onset_{}, inside_onset_{};
  std::vector<uint32_t> changed_;  // capacity #entries
  size_t changed_count_ = 0;
  uint64_t plans_ = 0;
};

}  // namespace m4face::deform
