// Left/right symmetry of the 84 feature points.
#pragma once

#include <string_view>

namespace m4face::face {

// The feature point's mirror image across the face's midplane: "3.7" (left corner of the
// left eye) -> "3.12" (right corner of the right eye), "2.1" -> "2.1" for points on the
// midline, "" for a name that is not a feature point.
std::string_view mirror_feature_point(std::string_view name);

// True for the points that lie on the midline (x = 0 on a symmetric face): mirror of
// themselves.
bool is_midline_feature_point(std::string_view name);

}  // namespace m4face::face
