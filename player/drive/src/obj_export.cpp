#include "m4face/drive/obj_export.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <system_error>

namespace m4face::drive {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

Error io_error(const std::string& path, const std::string& what) {
  Location where;
  where.file = path;
  return make_error(ErrorKind::kIo, what, where);
}

}  // namespace

Status write_obj(const face::FaceModel& face, std::span<const float> positions,
                 std::span<const float> normals, const std::string& path) {
  const size_t n = face.vertex_count();
  if (positions.empty()) positions = face.positions;
  if (positions.size() != n * 3 || (!normals.empty() && normals.size() != n * 3))
    return make_error(ErrorKind::kUsage, "positions/normals must be #V by 3");
  const bool uvs = face.uvs.size() == n * 2;

  const std::string tmp = path + ".tmp";
  {
    std::unique_ptr<std::FILE, FileCloser> f(std::fopen(tmp.c_str(), "wb"));
    if (!f) return io_error(path, "cannot create " + tmp);
    std::FILE* out = f.get();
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
    if (std::fflush(out) != 0 || std::ferror(out)) {
      f.reset();
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      return io_error(path, "write error");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return io_error(path, "cannot rename the temporary file: " + ec.message());
  }
  return {};
}

}  // namespace m4face::drive
