#include "m4face/render/image.h"

#include "m4face/base/read_file.h"
#include "m4face/face/mesh_io.h"

#include <png.h>

#include <unistd.h>
#include <algorithm>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace m4face::render {
namespace {

Location in_file(const std::string& file) {
  Location where;
  where.file = file;
  return where;
}

}  // namespace

Status write_png(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<size_t>(image.width) * image.height * 4) {
    return make_error(ErrorKind::kUsage,
                      "image size " + std::to_string(image.width) + "x" +
                          std::to_string(image.height) + " does not match its " +
                          std::to_string(image.rgba.size()) + " bytes",
                      in_file(path));
  }
  const std::string tmp = path + ".tmp-" + std::to_string(getpid());
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGBA;
  if (!png_image_write_to_file(&png, tmp.c_str(), 0, image.rgba.data(), 0, nullptr)) {
    std::string why = png.message;
    png_image_free(&png);
    std::remove(tmp.c_str());
    return make_error(ErrorKind::kIo, "cannot write PNG: " + why, in_file(path));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return make_error(ErrorKind::kIo, "cannot rename " + tmp + " to the PNG: " + why,
                      in_file(path));
  }
  return {};
}

Result<Image> decode_png(std::span<const uint8_t> bytes, const std::string& name, int max_side) {
  // The face module's decoder: one PNG reader for everything, the fuzzed one.
  auto t = face::decode_png(bytes, name, std::max(max_side, 1));
  if (!t.ok()) return t.error();
  Image image;
  image.width = t->width;
  image.height = t->height;
  image.rgba = std::move(t->rgba);
  return image;
}

Result<Image> read_png(const std::string& path, int max_side, uint64_t max_bytes) {
  auto bytes = read_whole_file(path, max_bytes, "PNG image");
  if (!bytes.ok()) {
    return bytes.error();
  }
  const std::string& b = bytes.value();
  return decode_png({reinterpret_cast<const uint8_t*>(b.data()), b.size()}, path, max_side);
}

ImageDiff compare_images(const Image& a, const Image& b, int tolerance) {
  ImageDiff d;
  d.same_size = a.width == b.width && a.height == b.height && a.rgba.size() == b.rgba.size();
  if (!d.same_size) {
    return d;
  }
  int64_t sum = 0;
  for (size_t p = 0; p < a.rgba.size(); p += 4) {
    bool over = false;
    for (size_t c = 0; c < 4; ++c) {
      int diff = std::abs(int(a.rgba[p + c]) - int(b.rgba[p + c]));
      sum += diff;
      d.max_abs_diff = diff > d.max_abs_diff ? diff : d.max_abs_diff;
      over = over || diff > tolerance;
    }
    d.pixels_over += over ? 1 : 0;
  }
  d.mean_abs_diff = a.rgba.empty() ? 0.0 : double(sum) / double(a.rgba.size());
  return d;
}

}  // namespace m4face::render
