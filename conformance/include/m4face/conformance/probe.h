// The conformance property of the FAP driver (docs/method.md §7, issue 6), as measuring code
// shared by the tests and `m4face check --face` (face.h builds on it): drive one low-level FAP
// alone at a value and check what the face does.
//
// The expectation comes from the standard's definition (standard_routing(), built from
// fapu::fap_table(), and the face's FAPUs), never from the driver's own routing, so a
// driver with a wrong sign or a wrong FAPU fails.
//
// Checks for FAP f at value v (FAP units):
// 1. Feature-point motion. Translations (FP moves v x FAPU along the FAP's axis): the
//    displacement vector matches within max(2% of its length, 0.02 x FAPU x 1024) for
//    points moved directly; jaw opening and the eyelids (realised as rotations about a
//    hinge or the eyeball centre) are checked along the axis only. Unidirectional FAPs
//    at v < 0 expect no motion. Rotations (eyeballs, head): a vector between two points
//    of the rotating part turns by v x 1e-5 rad about the FAP's axis, within 1% of the
//    angle. Tongue roll: 6.3 and 6.4 turn by +-angle about +z through their midpoint,
//    within 1% of the angle. Pupil dilation: the pupil centre (3.5 / 3.6) stays put.
// 2. Locality: no vertex outside the FAP's regions moves more than 1% of the expected
//    feature-point displacement. The FAP's regions: its control point's region (both
//    mouth regions for the lip corners 2.4, 2.5, 8.3, 8.4, which belong to both lips), or
//    the regions a rigid motion carries (jaw: lower mouth, lower teeth, tongue; eyelid,
//    eyeball: that side's), plus every region reached through passive control points,
//    plus the skin one-ring of every active control point of those regions that moves:
//    the triangles around a moving point are its FAP's (where one of them lies between
//    the point and two vertices of a still region, the fold guard makes them give way
//    rather than let it turn over).
// 3. Sanity: every position is finite and no triangle of a skin part flips: its normal
//    turns by 90 degrees or more (under a head rotation: from the neutral normal turned by
//    every fraction of the head's angle, since the neck turns partly).
#pragma once

#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "m4face/drive/driver.h"

namespace m4face::conformance {

using drive::Driver;

struct ConformanceSettings {
  // Values tried, as fractions of conformance_range(fap).
  std::vector<double> fractions = {-1, -0.5, -0.125, -1.0 / 64, 1.0 / 64, 0.125, 0.5, 1};
  double displacement_tolerance = 0.02;  // relative, translations
  double near_zero_fapu0 = 0.02;         // absolute floor, in FAPU x 1024 (FAPU0)
  double rotation_tolerance = 0.01;      // relative to the angle
  double leak_tolerance = 0.01;          // relative to the feature point's displacement
  bool check_flips = true;               // check 3's triangle flips (NaN is always checked)
  // Check 2's regions of each vertex; empty: the face's own (FaceModel::vertex_region).
  // The face checks pass the regions the rules give without the face file's overrides,
  // so that an override moving skin into a region that a FAP moves shows as a leak.
  std::vector<face::Region> reference_regions;
};

// The largest |value| (FAP units) the conformance property drives FAP `fap` (3..68) to:
// the table's intra range i_max for translations (the values real streams use; spec §1.2);
// for rotations i_max x QP, the representable amplitude (eyeballs +-1.536 rad as in Greta,
// head +-3.16 rad); tongue roll 300 x QP 512 = 1.536 rad (the [M] range 0..300 of spec
// §1.3b, in quantised units).
double conformance_range(int fap);

struct ProbeResult {
  int fap = 0;
  double value = 0;  // FAP units
  bool passed = true;
  bool skipped = false;  // the face cannot show this FAP (reason in `failure`)
  std::string failure;   // what failed, with numbers; empty when passed
  double expected = 0;   // |expected feature-point displacement|, model units
  double error = 0;      // |measured - expected| (translations) or angle error (rad)
  double max_leak = 0;   // largest displacement outside the allowed regions
  int flipped = 0;       // skin triangles flipped
  // The same, check by check (passed is their conjunction).
  bool finite = true;       // check 3, NaN: every position finite
  bool motion_ok = true;    // check 1
  bool locality_ok = true;  // check 2
  // Check 1 signed, for plots: the feature point's displacement along the FAP's axis
  // (translations, model units; the pupil: how far its centre moved) or the angle turned
  // about the axis (rotations, rad), as the definition expects it and as measured, and
  // the tolerance on `error`.
  double along_expected = 0;
  double along_measured = 0;
  double tolerance = 0;
  double leak_limit = 0;                    // check 2's bound on max_leak
  std::array<double, 3> fp_displacement{};  // the measured feature point's motion
};

// probe_fap() for many calls on one driver: the scratch arrays and the skin's one-rings
// are built once. positions() are the last probe's vertex positions.
class FapProber {
 public:
  FapProber(Driver& driver, const ConformanceSettings& settings = {});
  ~FapProber();
  FapProber(const FapProber&) = delete;
  FapProber& operator=(const FapProber&) = delete;
  ProbeResult probe(int fap, double value);
  // What probe(fap, value) returns when the driver's apply of `fap` alone at `value` gave
  // `positions` (#V by 3): a pose computed once serves every check that drives that value.
  ProbeResult measure(int fap, double value, std::span<const float> positions);
  std::span<const float> positions() const;
  // Check 3's flips on `positions` (#V by 3) against the neutral face: skin triangles
  // turned by 90 degrees or more, allowing any fraction of a head rotation by `head_angle`
  // (rad) about the unit `head_axis` (none when the angle is 0).
  int count_flips(std::span<const float> positions, const std::array<double, 3>& head_axis = {},
                  double head_angle = 0) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// Drives `fap` alone at `value` through driver.apply(FapValues) and checks it. Reuses the
// driver's deformer; allocates scratch arrays per call.
ProbeResult probe_fap(Driver& driver, int fap, double value,
                      const ConformanceSettings& settings = {});

// Every FAP 3..68 at every fraction of its range, in FAP order. Scratch
// arrays are allocated once.
std::vector<ProbeResult> probe_all(Driver& driver, const ConformanceSettings& settings = {});

}  // namespace m4face::conformance
