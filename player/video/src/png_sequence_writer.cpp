#include "m4face/video/png_sequence_writer.h"

#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>
#include <vector>

#include "file_location.h"
#include "temp_file.h"

namespace m4face::video {

using namespace detail;

namespace {

struct PngFailure {
  char message[256] = {};
};

extern "C" void on_png_error(png_structp png, png_const_charp msg) {
  auto* failure = static_cast<PngFailure*>(png_get_error_ptr(png));
  std::snprintf(failure->message, sizeof failure->message, "%s", msg);
  png_longjmp(png, 1);
}

extern "C" void on_png_warning(png_structp, png_const_charp) {}

// Plain C-style on purpose: setjmp/longjmp must not cross objects with destructors.
// Returns true on success; otherwise `failure` says why.
bool write_png_file(std::FILE* file, const FrameFormat& f, int compression, png_bytep* rows,
                    PngFailure* failure) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, failure, on_png_error, on_png_warning);
  if (!png) {
    std::snprintf(failure->message, sizeof failure->message, "out of memory");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, file);
  png_set_compression_level(png, compression);
  png_set_filter(png, 0, PNG_FILTER_SUB);  // adaptive filtering costs as much as zlib itself
  png_set_IHDR(png, info, static_cast<png_uint_32>(f.width), static_cast<png_uint_32>(f.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_set_filler(png, 0, PNG_FILLER_AFTER);  // the input rows carry alpha; drop it
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

struct PngSequenceWriter::Impl {
  std::string dir;
  PngSequenceSettings settings;
  std::vector<png_bytep> rows;  // one pointer per picture row, top first
  int64_t frames = 0;
  bool finished = false;
  bool failed = false;
  std::vector<std::filesystem::path> created;  // folders open() made, the deepest first

  ~Impl() {
    if (finished) return;
    for (int64_t i = 0; i < frames; ++i) remove_quietly(frame_path(i));
    std::error_code ec;
    for (const auto& d : created) std::filesystem::remove(d, ec);  // only when left empty
  }

  std::string frame_path(int64_t index) const {
    char name[32];
    std::snprintf(name, sizeof name, "%06lld.png", static_cast<long long>(index));
    return (std::filesystem::path(dir) / (settings.prefix + name)).string();
  }

  Status write_frame(const uint8_t* rgba) {
    if (finished || failed) {
      return make_error(ErrorKind::kUsage, "write_frame after finish or an error",
                        file_location(dir));
    }
    const FrameFormat& f = settings.frame;
    for (int y = 0; y < f.height; ++y) {
      const int mem_row = f.rows == RowOrder::kTopDown ? y : f.height - 1 - y;
      rows[static_cast<size_t>(y)] = const_cast<png_bytep>(rgba + mem_row * f.stride());
    }
    const std::string target = frame_path(frames);
    Result<std::string> tmp = create_temp_beside(target);
    if (!tmp) {
      failed = true;
      return tmp.error();
    }
    std::FILE* file = std::fopen(tmp->c_str(), "wb");
    if (!file) {
      failed = true;
      remove_quietly(*tmp);
      return make_error(ErrorKind::kIo, std::string("cannot write: ") + std::strerror(errno),
                        file_location(target));
    }
    PngFailure failure;
    const bool ok = write_png_file(file, f, settings.compression, rows.data(), &failure);
    const bool closed = std::fclose(file) == 0;
    if (!ok || !closed) {
      failed = true;
      remove_quietly(*tmp);
      return make_error(ErrorKind::kIo,
                        std::string("cannot write PNG: ") + (ok ? "close failed" : failure.message),
                        file_location(target));
    }
    if (Status s = rename_into_place(*tmp, target); !s) {
      failed = true;
      remove_quietly(*tmp);
      return s;
    }
    ++frames;
    return {};
  }
};

PngSequenceWriter::PngSequenceWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PngSequenceWriter::~PngSequenceWriter() = default;

Result<std::unique_ptr<PngSequenceWriter>> PngSequenceWriter::open(
    const std::string& dir, const PngSequenceSettings& settings) {
  const FrameFormat& f = settings.frame;
  if (f.width < 1 || f.height < 1 || f.width > 16384 || f.height > 16384) {
    return make_error(ErrorKind::kUsage, "PNG frame size must be 1..16384 per side",
                      file_location(dir));
  }
  if (settings.compression < 0 || settings.compression > 9) {
    return make_error(ErrorKind::kUsage, "PNG compression must be 0..9", file_location(dir));
  }
  if (settings.prefix.find('/') != std::string::npos) {
    return make_error(ErrorKind::kUsage, "the PNG file prefix must not contain '/'",
                      file_location(dir));
  }
  std::error_code ec;
  // The folders that do not exist yet, removed again if the run does not finish.
  std::vector<std::filesystem::path> created;
  for (std::filesystem::path p = std::filesystem::path(dir).lexically_normal();
       !p.empty() && !std::filesystem::exists(p, ec); p = p.parent_path()) {
    if (p.filename().empty()) {  // "a/b/": the same folder once more
      if (p.parent_path() == p) break;
      continue;
    }
    created.push_back(p);
    if (p.parent_path() == p) break;
  }
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    return make_error(ErrorKind::kIo,
                      "cannot create the PNG folder" + (ec ? ": " + ec.message() : std::string()),
                      file_location(dir));
  }
  auto impl = std::make_unique<Impl>();
  impl->dir = dir;
  impl->settings = settings;
  impl->rows.resize(static_cast<size_t>(f.height));
  impl->created = std::move(created);
  return std::unique_ptr<PngSequenceWriter>(new PngSequenceWriter(std::move(impl)));
}

Status PngSequenceWriter::write_frame(const uint8_t* rgba) {
  return impl_->write_frame(rgba);
}

Status PngSequenceWriter::finish() {
  if (impl_->finished || impl_->failed) {
    return make_error(ErrorKind::kUsage, "finish after finish or an error",
                      file_location(impl_->dir));
  }
  impl_->finished = true;
  return {};
}

const FrameFormat& PngSequenceWriter::format() const {
  return impl_->settings.frame;
}
int64_t PngSequenceWriter::frames_written() const {
  return impl_->frames;
}
std::string PngSequenceWriter::frame_path(int64_t index) const {
  return impl_->frame_path(index);
}

}  // namespace m4face::video
