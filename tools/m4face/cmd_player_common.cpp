// Stream input, duration and frame rate helpers of `m4face render` and `m4face play`.
#include "cmd_player_common.h"
#include "cli_output.h"
#include "face_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "interrupt.h"
#include "m4face/base/read_file.h"
#include "m4face/codec/stream.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_description.h"
#include "m4face/face/face_loader.h"
#include "m4face/face/mesh_io.h"
#include "m4face/interop/capture_stream.h"  // ARKit captures open as streams too

namespace m4face::cli {

Status check_side_file(const std::string& path, uint64_t max_bytes, const std::string& what) {
  auto size = regular_file_size(path, max_bytes, what);  // base/read_file.h's one check
  if (!size.ok()) return size.error();
  return {};
}

Result<StreamInput> StreamInput::open(const std::string& name, int64_t max_bytes) {
  int in = STDIN_FILENO;
  if (name != "-") {
    // A regular file (or a missing one, left for open_fap_stream to report) is read in
    // place; a FIFO, a device or a /dev/fd/N can be read only once, so it is copied.
    struct stat st {};
    if (::stat(name.c_str(), &st) != 0 || S_ISREG(st.st_mode) || S_ISDIR(st.st_mode))
      return StreamInput(name, name, false);
    in = ::open(name.c_str(), O_RDONLY | O_CLOEXEC);
    if (in < 0) return make_error(ErrorKind::kIo, name + ": cannot open: " + std::strerror(errno));
  }
  struct InClose {
    int fd;
    ~InClose() {
      if (fd != STDIN_FILENO) ::close(fd);
    }
  } in_close{in};
  const std::string shown = name == "-" ? std::string("stdin") : name;
  const char* dir = std::getenv("TMPDIR");
  std::string templ = std::string(dir && *dir ? dir : "/tmp") + "/m4face-stdin-XXXXXX";
  const int fd = mkstemp(templ.data());
  if (fd < 0) {
    return make_error(ErrorKind::kIo, templ + ": cannot create a temporary file for " + shown +
                                          ": " + std::strerror(errno));
  }
  StreamInput input(name, templ, true);  // removes the file from here on
  char buf[1 << 16];
  int64_t total = 0;
  for (;;) {
    if (interrupt_requested()) {
      ::close(fd);
      return interrupted_error();
    }
    const ssize_t n = ::read(in, buf, sizeof buf);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      return make_error(ErrorKind::kIo, name + ": cannot read " + shown + ": " + why);
    }
    total += n;
    if (total > max_bytes) {
      ::close(fd);
      return make_error(ErrorKind::kLimitExceeded,
                        name + ": more than " + std::to_string(max_bytes) +
                            " bytes, the limit of a stream read from a pipe or device");
    }
    for (ssize_t done = 0; done < n;) {
      const ssize_t w = ::write(fd, buf + done, static_cast<size_t>(n - done));
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) {
        const std::string why = std::strerror(errno);
        ::close(fd);
        return make_error(ErrorKind::kIo,
                          templ + ": cannot write the copy of " + shown + ": " + why);
      }
      done += w;
    }
  }
  if (::close(fd) != 0) {
    return make_error(ErrorKind::kIo,
                      templ + ": cannot write the copy of " + shown + ": " + std::strerror(errno));
  }
  return input;
}

StreamInput::StreamInput(StreamInput&& other) noexcept
    : name_(std::move(other.name_)), path_(std::move(other.path_)), temporary_(other.temporary_) {
  other.temporary_ = false;
}

StreamInput& StreamInput::operator=(StreamInput&& other) noexcept {
  if (this != &other) {
    if (temporary_) std::remove(path_.c_str());
    name_ = std::move(other.name_);
    path_ = std::move(other.path_);
    temporary_ = other.temporary_;
    other.temporary_ = false;
  }
  return *this;
}

StreamInput::~StreamInput() {
  if (temporary_) std::remove(path_.c_str());
}

Error StreamInput::rename(Error error) const {
  if (!temporary_) return error;
  if (error.where.file == path_) error.where.file = name_;
  for (size_t at = error.message.find(path_); at != std::string::npos;
       at = error.message.find(path_, at + name_.size())) {
    error.message.replace(at, path_.size(), name_);
  }
  return error;
}

std::string cache_dir_problem(const std::string& folder) {
  std::error_code ec;
  const auto status = std::filesystem::status(folder, ec);
  if (ec || !std::filesystem::exists(status) || std::filesystem::is_directory(status)) return {};
  return folder + " exists and is not a folder";
}

std::string coefficient_cache_dir(const std::string& option) {
  if (!option.empty()) return option;  // checked by --cache-dir's validator
  auto env = [](const char* name) {
    const char* v = std::getenv(name);
    return std::string(v ? v : "");
  };
  std::string dir, from;
  if (std::string d = env("M4FACE_CACHE_DIR"); !d.empty()) {
    dir = d, from = "M4FACE_CACHE_DIR";
  } else if (std::string x = env("XDG_CACHE_HOME"); !x.empty() && x[0] == '/') {
    dir = (std::filesystem::path(x) / "m4face").string(), from = "the cache folder";
  } else if (std::string h = env("HOME"); !h.empty()) {
    dir = (std::filesystem::path(h) / ".cache" / "m4face").string(), from = "the cache folder";
  }
  if (dir.empty()) return {};
  // A cache that cannot be written only costs time: said once, then run without it.
  if (std::string problem = cache_dir_problem(dir); !problem.empty()) {
    std::fprintf(stderr,
                 "m4face: warning: %s: %s; the deformation coefficients are computed again "
                 "on every run\n",
                 from.c_str(), problem.c_str());
    return {};
  }
  return dir;
}

Result<StreamLength> measure_stream(const std::string& path) {
  auto stream = interop::open_any_stream(path);
  if (!stream.ok()) return stream.error();
  drive::FrameClock clock((*stream)->info().fps);
  codec::FapFrame frame;
  StreamLength length;
  double last = 0;
  for (;;) {
    auto more = (*stream)->next(frame);
    if (!more.ok()) return more.error();
    if (!*more) break;
    last = clock.time_of(frame);
    ++length.frames;
  }
  if (length.frames == 0) {
    return make_error(ErrorKind::kInvalid, "the stream holds no frame",
                      Location{path, -1, -1, -1, {}});
  }
  length.stream_fps = clock.fps();
  length.duration_s = last + 1 / clock.fps();
  return length;
}

int64_t output_frame_count(double duration_s, double fps) {
  // The same test as FapSampler::sample: frame k exists while k / fps < end - 1e-9.
  const double end = duration_s - 1e-9;
  int64_t k = static_cast<int64_t>(std::ceil(end * fps));
  while (k > 1 && static_cast<double>(k - 1) / fps >= end) --k;
  while (static_cast<double>(k) / fps < end) ++k;
  return k < 1 ? 1 : k;
}

FrameRate frame_rate_fraction(double fps) {
  const double rounded = std::round(fps);
  if (std::fabs(fps - rounded) < 1e-9 && rounded >= 1) return {static_cast<int>(rounded), 1};
  const double ntsc = std::round(fps * 1001 / 1000);
  if (std::fabs(fps - ntsc * 1000 / 1001) < 1e-3) return {static_cast<int>(ntsc) * 1000, 1001};
  int num = static_cast<int>(std::lround(fps * 1000));
  int den = 1000;
  const int g = std::gcd(num, den);
  return {num / g, den / g};
}

namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// `mesh` and the files it names: for an OBJ its material libraries and their images
// (face::obj_named_files), for glTF its external buffers and images (gltf_named_files), for
// what Assimp reads (COLLADA, FBX, ...) the images its materials name (assimp_named_files).
void add_mesh_files(const std::string& mesh, std::vector<std::string>& files) {
  files.push_back(mesh);
  const std::string ext = lower_extension(mesh);
  std::vector<std::string> named;
  if (ext == ".obj") named = face::obj_named_files(mesh);
  if (ext == ".gltf" || ext == ".glb")
    named = face::gltf_named_files(mesh);
  else if (ext != ".obj")
    named = face::assimp_named_files(mesh);  // nothing for the OpenMesh formats
  for (std::string& file : named) files.push_back(std::move(file));
}

}  // namespace

std::vector<std::string> face_files(const std::string& face) {
  const std::string path = face.empty() ? face::default_face_path() : face;
  std::vector<std::string> files;
  if (lower_extension(path) != ".json") {
    add_mesh_files(path, files);
    return files;
  }
  files.push_back(path);
  auto text = read_regular_file(path, uint64_t{64} << 20, "face description");
  if (!text.ok()) return files;
  auto desc = face::parse_face_description(*text, path);
  if (!desc.ok()) return files;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  for (const face::PartDescription& part : desc->parts) {
    if (!part.mesh.empty()) add_mesh_files((dir / part.mesh).string(), files);
    if (!part.texture.empty()) files.push_back((dir / part.texture).string());
  }
  return files;
}

std::string output_is_input(const std::string& option, const std::string& output,
                            const std::vector<std::string>& files) {
  for (const std::string& in : files)
    if (!in.empty() && in != "-" && same_file(output, in))
      return option + " " + output + " is the input " + in +
             "; refusing to overwrite an input (choose another output)";
  return {};
}

}  // namespace m4face::cli
