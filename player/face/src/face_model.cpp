// FaceModel helpers and the names of parts and regions.
#include "m4face/face/face_model.h"

namespace m4face::face {

std::string_view part_kind_name(PartKind k) {
  switch (k) {
    case PartKind::kSkin:
      return "skin";
    case PartKind::kEyeLeft:
      return "eye_left";
    case PartKind::kEyeRight:
      return "eye_right";
    case PartKind::kTeethUpper:
      return "teeth_upper";
    case PartKind::kTeethLower:
      return "teeth_lower";
    case PartKind::kTongue:
      return "tongue";
    case PartKind::kOther:
      return "other";
  }
  return "other";
}

std::string_view region_name(Region r) {
  switch (r) {
    case Region::kForehead:
      return "forehead";
    case Region::kNose:
      return "nose";
    case Region::kEyeballLeft:
      return "eyeball_left";
    case Region::kEyeballRight:
      return "eyeball_right";
    case Region::kEyelidLeft:
      return "eyelid_left";
    case Region::kEyelidRight:
      return "eyelid_right";
    case Region::kCheekLeft:
      return "cheek_left";
    case Region::kCheekRight:
      return "cheek_right";
    case Region::kUpperMouth:
      return "upper_mouth";
    case Region::kLowerMouth:
      return "lower_mouth";
    case Region::kTeethUpper:
      return "teeth_upper";
    case Region::kTeethLower:
      return "teeth_lower";
    case Region::kTongue:
      return "tongue";
    case Region::kEars:
      return "ears";
    case Region::kRemainder:
      return "remainder";
    case Region::kCount:
      break;
  }
  return "remainder";
}

int FaceModel::find_part(PartKind kind) const {
  for (size_t i = 0; i < parts.size(); ++i)
    if (parts[i].kind == kind) return static_cast<int>(i);
  return -1;
}

const FeaturePoint* FaceModel::feature_point(std::string_view fp_name) const {
  auto i = fapu::feature_point_index(fp_name);
  if (!i) return nullptr;
  return &feature_points[static_cast<size_t>(*i)];
}

}  // namespace m4face::face
