// consumer FAP PNG: decodes the .fap stream FAP, drives the installed default head with its
// last frame and renders that face, front view, into PNG (320x320). Prints the head's path,
// the number of frames and how much of the picture the face covers (at least 10%). Exit 1 with the
// library's error on any failure.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/face/face_loader.h"
#include "m4face/render/image.h"
#include "m4face/render/renderer.h"

namespace {
int fail(const m4face::Error& e) {
  std::fprintf(stderr, "consumer: %s\n", e.to_string().c_str());
  return 1;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace m4face;
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer FAP PNG\n");
    return 2;
  }
  const std::string head = std::string(DEFAULT_HEAD_DIR) + "/face.json";
  auto face = face::load_face(head);
  if (!face.ok()) return fail(face.error());
  std::printf("head %s: %zu vertices\n", head.c_str(), face->vertex_count());

  auto driver = drive::Driver::create(face.value());
  if (!driver.ok()) return fail(driver.error());
  std::vector<float> positions(face->positions.size());
  std::vector<float> normals(face->positions.size());

  auto stream = codec::open_fap_stream(argv[1]);
  if (!stream.ok()) return fail(stream.error());
  codec::FapFrame frame;
  int frames = 0;
  for (;;) {
    auto more = stream.value()->next(frame);
    if (!more.ok()) return fail(more.error());
    if (!more.value()) break;
    driver.value()->apply(frame, positions, normals);
    ++frames;
  }
  if (frames == 0) return fail(make_error(ErrorKind::kMissing, "the stream has no frames"));
  std::printf("frames %d\n", frames);

  render::DrawOptions options;
  auto image = render::render_still(face.value(), positions, options, 320, 320);
  if (!image.ok()) return fail(image.error());
  // The face must cover a good part of the picture: count pixels unlike the corners.
  const render::Image& img = image.value();
  const uint8_t* corner = img.pixel(0, 0);
  size_t face_pixels = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.pixel(x, y);
      if (p[0] != corner[0] || p[1] != corner[1] || p[2] != corner[2]) ++face_pixels;
    }
  const double cover =
      static_cast<double>(face_pixels) / (static_cast<double>(img.width) * img.height);
  std::printf("face covers %.0f%% of the picture\n", 100 * cover);
  if (cover < 0.1) return fail(make_error(ErrorKind::kInvalid, "the picture is (nearly) empty"));
  if (Status s = render::write_png(argv[2], image.value()); !s) return fail(s.error());
  std::printf("wrote %s\n", argv[2]);
  return 0;
}
