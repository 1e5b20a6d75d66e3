// A small procedural head for fast tests: built in code, no files.
#pragma once

#include "m4face/face/face_model.h"

namespace m4face::face {

// Builds the procedural test head: about 2,400 vertices, in millimetres (unit_mm = 1),
// MPEG-4 frame (y up, looking along +z, its left on +x), the pupils at y = 0.
//
// Parts, in this order: "skin" (kSkin: head, neck stump, ears, eyelids, separate upper
// and lower lips around a mouth slit with lips rolling into the mouth), "eye_left",
// "eye_right" (UV spheres, radius 12 mm, front pole on the pupil, iris and pupil as vertex
// colours), "teeth_upper", "teeth_lower" (bands along a parabolic dental arch),
// "tongue" and "mouth" (kOther: the mouth cavity, facing inward, open at the front).
// All 84 feature points are present: every one is a vertex except 7.1 (top of the spine,
// inside the neck) and 11.5 (hair thickness over 11.4; the head has no hair), which are
// positions. Regions are computed with compute_regions, FAPUs with fapu::compute_fapus;
// FAPU0s come out near IRISD0 10, ES0 62, ENS0 45, MNS0 18, MW0 51 mm.
// Deterministic: every call returns the same model, bit for bit.
FaceModel make_procedural_head();

}  // namespace m4face::face
