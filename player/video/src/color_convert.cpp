#include "color_convert.h"

#if M4FACE_HAVE_LIBYUV
#include <libyuv/convert.h>
#endif

extern "C" {
#include <libswscale/swscale.h>
}

namespace m4face::video::detail {

void RgbaToYuv420::SwsFree::operator()(SwsContext* c) const {
  sws_freeContext(c);
}

Result<RgbaToYuv420> RgbaToYuv420::create(const FrameFormat& format, bool reference) {
  RgbaToYuv420 c;
  c.format_ = format;
#if M4FACE_HAVE_LIBYUV
  if (!reference) return c;
#else
  (void)reference;
#endif
  c.sws_.reset(sws_getContext(format.width, format.height, AV_PIX_FMT_RGBA, format.width,
                              format.height, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr,
                              nullptr));
  if (!c.sws_) {
    return make_error(ErrorKind::kUnsupported, "cannot set up the RGBA to YUV conversion");
  }
  const int* coeffs = sws_getCoefficients(SWS_CS_ITU601);
  sws_setColorspaceDetails(c.sws_.get(), coeffs, 1, coeffs, 0, 0, 1 << 16, 1 << 16);
  return c;
}

RgbaToYuv420::RgbaToYuv420(RgbaToYuv420&&) noexcept = default;
RgbaToYuv420& RgbaToYuv420::operator=(RgbaToYuv420&&) noexcept = default;
RgbaToYuv420::~RgbaToYuv420() = default;

void RgbaToYuv420::convert(const uint8_t* rgba, uint8_t* const planes[3],
                           const int line_sizes[3]) const {
  const FrameFormat& f = format_;
  const uint8_t* src = rgba;
  int stride = static_cast<int>(f.stride());
  if (f.rows == RowOrder::kBottomUp) {
    // Start at the picture's top row (last in memory) and walk memory backwards.
    src = rgba + static_cast<ptrdiff_t>(f.height - 1) * f.stride();
    stride = -stride;
  }
#if M4FACE_HAVE_LIBYUV
  if (!sws_) {
    // libyuv's "ABGR" is the bytes R, G, B, A in memory: our RGBA.
    libyuv::ABGRToI420(src, stride, planes[0], line_sizes[0], planes[1], line_sizes[1], planes[2],
                       line_sizes[2], f.width, f.height);
    return;
  }
#endif
  const uint8_t* const src_planes[1] = {src};
  const int src_strides[1] = {stride};
  sws_scale(sws_.get(), src_planes, src_strides, 0, f.height, planes, line_sizes);
}

}  // namespace m4face::video::detail
