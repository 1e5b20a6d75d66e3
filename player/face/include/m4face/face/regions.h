// Functional regions (docs/method.md §2) computed from the feature points, for any face.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"

namespace m4face::face {

// "forehead" -> Region::kForehead, ...; nullopt for an unknown name.
std::optional<Region> region_from_name(std::string_view name);

// One vertex whose region the face file sets by hand.
struct RegionOverride {
  uint32_t vertex = 0;  // global vertex index
  Region region = Region::kRemainder;
};

// Assigns FaceModel::vertex_region (#V) from the parts and the feature points, then
// applies the overrides in order (a later one wins).
//
// Rules, first match wins: eyeball, teeth and tongue parts take their own region; every
// other vertex (skin and kOther parts) is classified by position in the face's frame:
// ears (box around 10.1/10.3/10.5/10.7/10.9 and mirror; only when those points exist),
// behind the ears or below the chin-to-jaw-corner line (neck) -> remainder, eyelids
// (ellipse around each eye from its corners, 3.13/3.9 and the brows), nose (trapezoid
// from 9.6/9.7, 9.13/9.14, 9.1/9.2, 9.15), upper and lower mouth (split along the middle
// of the inner lip contour 2.2-2.9, the lower mouth taking the chin and jaw down to the
// line mouth corner -> jaw corner 2.13/2.14; then every mouth vertex goes to the lip
// whose feature points it is nearer along the mesh, so the rows where closed lips touch
// land on their own lip, and the skin within 12% of the mouth's width of a corner
// 2.4/2.5/8.3/8.4 goes to the upper lip, so each commissure moves as one; last, inside the
// mouth (behind the corners) an upper-lip vertex lying below a lower-lip vertex it shares a
// triangle with goes to the lower lip, so no triangle joins the lips upside down and turns
// over when the mouth opens), forehead (above the
// eyelids up to the hairline 11.1, when 11.1 and 11.4 exist), cheeks (the rest of the front, by
// side), and the remainder.
//
// Errors: kMissing naming the first absent feature point that a rule needs (list:
// region_feature_points()); kOutOfRange naming an override whose vertex is not in the
// model. On error the model's regions are left unchanged. Feature point positions must be
// set (update_feature_point_positions).
Status compute_regions(FaceModel& face, std::span<const RegionOverride> overrides = {});

// The feature points compute_regions needs (ears and hairline points are optional).
std::span<const std::string_view> region_feature_points();

}  // namespace m4face::face
