// RGBA frames to the YUV 4:2:0 planes x264 takes (BT.601, limited range), for Mp4Writer.
// Two paths: libyuv's SIMD conversion (ABGRToI420; a 2x2 box for the chroma), about 15x
// faster than libswscale on this machine, and libswscale's (SWS_BILINEAR), the reference
// it is tested against (tests/video/test_color_convert.cpp) and the fallback when the
// build has no libyuv. They differ by at most a level or two on pictures like ours.
#pragma once

#include <cstdint>
#include <memory>

#include "m4face/fapu/result.h"
#include "m4face/video/frame_sink.h"

struct SwsContext;

namespace m4face::video::detail {

class RgbaToYuv420 {
 public:
  // `reference`: libswscale even when libyuv is there. kUnsupported if libswscale cannot
  // set up the conversion.
  static Result<RgbaToYuv420> create(const FrameFormat& format, bool reference = false);
  RgbaToYuv420(RgbaToYuv420&&) noexcept;
  RgbaToYuv420& operator=(RgbaToYuv420&&) noexcept;
  ~RgbaToYuv420();

  // `rgba`: one frame in `format`'s layout (rows top-down or bottom-up); writes the
  // picture top row first into the Y (width x height), U and V (width/2 x height/2)
  // planes with the given line sizes. Allocates nothing.
  void convert(const uint8_t* rgba, uint8_t* const planes[3], const int line_sizes[3]) const;
  bool uses_libyuv() const { return !sws_; }

 private:
  RgbaToYuv420() = default;
  FrameFormat format_;
  struct SwsFree {
    void operator()(SwsContext* c) const;
  };
  std::unique_ptr<SwsContext, SwsFree> sws_;
};

}  // namespace m4face::video::detail
