#include "m4face/face/symmetry.h"

#include <array>
#include <utility>

#include "m4face/fapu/tables.h"

namespace m4face::face {
namespace {

// Left point first. The eye corners cross over: the outer corner of the left eye is its
// left corner (3.7) and mirrors to the right corner of the right eye (3.12).
constexpr std::array<std::pair<std::string_view, std::string_view>, 32> kPairs = {{
    {"2.4", "2.5"},    {"2.6", "2.7"},   {"2.8", "2.9"},   {"2.11", "2.12"}, {"2.13", "2.14"},
    {"3.1", "3.2"},    {"3.3", "3.4"},   {"3.5", "3.6"},   {"3.7", "3.12"},  {"3.11", "3.8"},
    {"3.9", "3.10"},   {"3.13", "3.14"}, {"4.1", "4.2"},   {"4.3", "4.4"},   {"4.5", "4.6"},
    {"5.1", "5.2"},    {"5.3", "5.4"},   {"6.3", "6.4"},   {"8.3", "8.4"},   {"8.5", "8.6"},
    {"8.7", "8.8"},    {"8.10", "8.9"},  {"9.1", "9.2"},   {"9.5", "9.4"},   {"9.7", "9.6"},
    {"9.13", "9.14"},  {"10.1", "10.2"}, {"10.3", "10.4"}, {"10.5", "10.6"}, {"10.7", "10.8"},
    {"10.9", "10.10"}, {"11.3", "11.2"},
}};

}  // namespace

std::string_view mirror_feature_point(std::string_view name) {
  const auto index = fapu::feature_point_index(name);
  if (!index) return {};
  const std::string_view canonical = fapu::feature_points()[static_cast<size_t>(*index)].name;
  for (const auto& [l, r] : kPairs) {
    if (l == canonical) return r;
    if (r == canonical) return l;
  }
  return canonical;
}

bool is_midline_feature_point(std::string_view name) {
  const std::string_view m = mirror_feature_point(name);
  return !m.empty() && m == name;
}

}  // namespace m4face::face
