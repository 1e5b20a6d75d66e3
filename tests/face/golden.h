// One golden-image comparison for the face tests (test_face_golden, test_face_looks,
// test_complete_looks): the picture is compared with tests/face/golden/NAME.png, per
// channel within `tolerance`, and at most `max_pixels_over` of the pixels (a fraction) may
// differ by more. M4FACE_UPDATE_GOLDEN=1 rewrites the golden instead (look at it before
// committing it).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <string>

#include "m4face/render/image.h"

namespace m4face::test {

inline std::string face_golden_path(const std::string& name) {
  return std::string(M4FACE_SOURCE_DIR) + "/tests/face/golden/" + name + ".png";
}

inline void expect_matches_golden(const render::Image& img, const std::string& name, int tolerance,
                                  double max_pixels_over) {
  if (std::getenv("M4FACE_UPDATE_GOLDEN")) {
    ASSERT_TRUE(render::write_png(face_golden_path(name), img).ok());
    return;
  }
  auto want = render::read_png(face_golden_path(name));
  ASSERT_TRUE(want.ok()) << want.error().to_string();
  const render::ImageDiff d = render::compare_images(img, want.value(), tolerance);
  ASSERT_TRUE(d.same_size) << name;
  EXPECT_LE(d.pixels_over,
            static_cast<int64_t>(max_pixels_over * static_cast<double>(img.width * img.height)))
      << name << ": max diff " << d.max_abs_diff << ", mean " << d.mean_abs_diff;
}

}  // namespace m4face::test
