#include "m4face/drive/obj_export.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace m4face::drive {
namespace {

Error io_error(const std::string& path, const std::string& what) {
  Location where;
  where.file = path;
  return make_error(ErrorKind::kIo, what, where);
}

// The OBJ text; false on a write error (errno says why).
bool put_obj(const face::FaceModel& face, std::span<const float> positions,
             std::span<const float> normals, std::FILE* out) {
  const size_t n = face.vertex_count();
  const bool uvs = face.uvs.size() == n * 2;
  std::fprintf(out, "# m4face deformed face \"%s\": %zu vertices, %zu parts, model units (%g mm)\n",
               face.name.c_str(), n, face.parts.size(), face.unit_mm);
  for (const face::Part& part : face.parts) {
    std::fprintf(out, "o %s\n", part.name.empty() ? "part" : part.name.c_str());
    const size_t end = static_cast<size_t>(part.first_vertex) + part.vertex_count;
    for (size_t v = part.first_vertex; v < end && v < n; ++v)
      std::fprintf(out, "v %.9g %.9g %.9g\n", positions[v * 3], positions[v * 3 + 1],
                   positions[v * 3 + 2]);
    if (uvs)
      for (size_t v = part.first_vertex; v < end && v < n; ++v)
        std::fprintf(out, "vt %.9g %.9g\n", face.uvs[v * 2], face.uvs[v * 2 + 1]);
    if (!normals.empty())
      for (size_t v = part.first_vertex; v < end && v < n; ++v)
        std::fprintf(out, "vn %.6g %.6g %.6g\n", normals[v * 3], normals[v * 3 + 1],
                     normals[v * 3 + 2]);
    const size_t tend = static_cast<size_t>(part.first_triangle) + part.triangle_count;
    for (size_t t = part.first_triangle; t < tend && t < face.triangle_count(); ++t) {
      std::fputc('f', out);
      for (int k = 0; k < 3; ++k) {
        const uint32_t i = face.triangles[t * 3 + k] + 1;
        if (uvs && !normals.empty())
          std::fprintf(out, " %u/%u/%u", i, i, i);
        else if (uvs)
          std::fprintf(out, " %u/%u", i, i);
        else if (!normals.empty())
          std::fprintf(out, " %u//%u", i, i);
        else
          std::fprintf(out, " %u", i);
      }
      std::fputc('\n', out);
    }
  }
  return std::fflush(out) == 0 && !std::ferror(out);
}

std::string why(int err) {
  return err ? std::strerror(err) : "unknown error";
}

}  // namespace

Status write_obj(const face::FaceModel& face, std::span<const float> positions,
                 std::span<const float> normals, const std::string& path) {
  const size_t n = face.vertex_count();
  if (positions.empty()) positions = face.positions;
  if (positions.size() != n * 3 || (!normals.empty() && normals.size() != n * 3))
    return make_error(ErrorKind::kUsage, "positions/normals must be #V by 3");
  if (path == "-") {
    errno = 0;
    if (!put_obj(face, positions, normals, stdout))
      return io_error("-", "cannot write to stdout: " + why(errno));
    return {};
  }
  // A unique temporary name per call (mkstemps), so that concurrent writers never mix.
  const std::filesystem::path target(path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : ".";
  std::string tmp = (dir / ("." + target.filename().string() + ".XXXXXX.tmp")).string();
  const int fd = mkstemps(tmp.data(), 4);
  if (fd < 0) return io_error(path, "cannot create a temporary file in its folder: " + why(errno));
  const mode_t mask = umask(0);  // the usual mode of a new file, not mkstemp's 0600
  umask(mask);
  fchmod(fd, 0666 & ~mask);
  std::FILE* f = fdopen(fd, "wb");
  if (!f) {
    const int e = errno;
    ::close(fd);
    std::remove(tmp.c_str());
    return io_error(path, "cannot write " + tmp + ": " + why(e));
  }
  errno = 0;
  bool ok = put_obj(face, positions, normals, f);
  int e = errno;
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    e = errno;
  }
  if (!ok) {
    std::remove(tmp.c_str());
    return io_error(path, "write error: " + why(e));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    e = errno;
    std::remove(tmp.c_str());
    return io_error(path, "cannot rename " + tmp + " into place: " + why(e));
  }
  return {};
}

}  // namespace m4face::drive
