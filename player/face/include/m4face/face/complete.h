// Completing a face: procedural eyeballs, teeth, a tongue and a dark mouth cavity for a
// face that comes without them (a user's skin-only head), fitted to its own feature
// points and FAPUs. Load-time code: runs once after assemble_face.
#pragma once

#include <string>
#include <vector>

#include "m4face/face/face_model.h"
#include "m4face/face/mesh_io.h"
#include "m4face/fapu/result.h"

namespace m4face::face {

struct CompleteOptions {
  bool eyes = true;    // "eye_left", "eye_right"
  bool teeth = true;   // "teeth_upper", "teeth_lower"
  bool tongue = true;  // "tongue"
  bool mouth = true;   // "mouth" (the cavity, kind other)
  WarnFn warn;         // parts that could not be fitted, and why
};

// Adds what the face lacks and returns the names of the parts added, in the order added
// (the names above, or with "_completed" appended when the face has a part of that name
// already). The players call it after load_face unless --no-complete. A part is added when:
//   - eyes: the face has no part of that eye's kind, and its eye is a hole (looking back
//     from just in front of the pupil 3.5 / 3.6, no skin or other part faces the viewer
//     within an eyeball's depth). The eyeball is a sphere whose front pole is the pupil
//     point, its radius about 1.2 IRISD0 and at least half the eye's width (3.7-3.11),
//     made smaller where a lid vertex would otherwise lie inside it (the edge stays under
//     the lids); iris IRISD0 across (clamped to the sphere), pupil a third of it, as
//     vertex colours on rings that the pupil FAPs 29/30 move. 3.5 / 3.6 become its front
//     pole vertex.
//   - teeth: no part of that kind. Crowns (incisors to the first molar) and a gum ribbon
//     along an arch behind the inner lips (2.2-2.5), flat across the incisors, sized by MW0
//     and as tall as MNS0 allows, upper in front of the lower, moved back and narrowed
//     until no crown comes within a millimetre of the skin. 9.8 / 9.10 (upper) and 9.11 /
//     9.9 (lower) become their midline vertices when absent or given as positions only.
//   - tongue: no tongue part. An ellipsoid on the floor of the mouth behind the lower
//     teeth, shrunk to stay inside the skin; 6.1-6.4 become its tip, body and borders.
//   - mouth: looking back through the lips' opening (between 2.2 and 2.3) the first skin
//     or other surface is a back face or nothing (the mouth is see-through). An inward-
//     facing shell behind the lips, each vertex pulled in to stay inside the skin and
//     given the region of the skin vertex nearest to it (so it moves as that skin does:
//     the floor with the lower lip and chin when the jaw opens). First the skin's triangles
//     that span the lips' hole (a coarse face's: corners on the inner lips' contour or deep
//     behind it, an edge longer than 0.6 of half the inner lips' width) are taken out of
//     the skin, so that the open jaw does not stretch them across the mouth in front of the
//     teeth (which are fitted to the skin without them). The skin's own walls inside
//     the lips' opening (near the mouth, behind the inner lips, facing its centre line) are
//     then shaded toward the cavity's colours with depth (their vertex colours change).
// Needs the FAPUs and the eye and mouth feature points (2.2-2.5, 3.1-3.14, 8.3/8.4, 9.15):
// a face without them (a bare mesh loaded for inspection) is left as it is, with a
// warning per part. The added vertices get their parts' regions; the face's own vertices
// keep theirs (and their colours but for the mouth's inner walls; their triangles but for
// those spanning the lips' hole); normals are recomputed.
// Deterministic. Errors: kLimitExceeded when the face has too many parts or vertices to take more.
Result<std::vector<std::string>> complete_face(FaceModel& face,
                                               const CompleteOptions& options = {});

}  // namespace m4face::face
