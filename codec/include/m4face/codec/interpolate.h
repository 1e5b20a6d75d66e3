// Default values for FAPs that a frame does not transmit (spec §7.1), used when no FIT
// (FAP Interpolation Table) is given.
#pragma once

#include "m4face/codec/fap_frame.h"

namespace m4face::codec {

struct InterpolationSettings {
  // Also fill FAPs whose mask is kAbsent (not only kInterpolate).
  bool fill_absent = false;
  // Left/right symmetry over fapu::lr_counterpart's 23 pairs: a fillable FAP takes the
  // value of its transmitted counterpart (the pairs' positive directions mirror each
  // other, so a straight copy is symmetric motion) [V-faps FAPs::interpolateLR].
  bool left_right = true;
  // Inner/outer lips [X FAPFile::adjustFAPs]: 4<->51, 5<->52, 6<->53, 7<->54, 8<->55,
  // 9<->56, 10<->57, 11<->58 both ways, 12->59 and 13->60 inner to outer only.
  bool inner_outer_lips = true;
};

// Fills the frame's fillable FAPs (mask kInterpolate, and kAbsent with fill_absent) that
// have a present counterpart: the value is copied and the mask becomes kPresent. The
// left/right rule is tried before the lip rule, and the two are repeated until nothing
// changes, so a value can travel e.g. 6 -> 7 -> 54. FAPs 1 and 2 are never filled.
// Returns the number of FAPs filled. Allocates nothing; safe on any frame.
int interpolate_faps(FapFrame& frame, const InterpolationSettings& settings = {});

}  // namespace m4face::codec
