#include "temp_file.h"

#include "file_location.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <vector>

namespace m4face::video::detail {

namespace fs = std::filesystem;

Result<std::string> create_temp_beside(const std::string& target) {
  const fs::path t(target);
  if (t.filename().empty()) {
    return make_error(ErrorKind::kUsage, "the output path names no file", file_location(target));
  }
  const fs::path dir = t.has_parent_path() ? t.parent_path() : fs::path(".");
  std::string pattern = (dir / ("." + t.filename().string() + ".XXXXXX.part")).string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const int fd = mkstemps(buf.data(), 5);
  if (fd < 0) {
    return make_error(
        ErrorKind::kIo,
        std::string("cannot create a file in the output folder: ") + std::strerror(errno),
        file_location(target));
  }
  // mkstemps creates the file 0600; the finished output should get the usual mode
  // (0666 minus the umask), like any file the user's shell would create.
  const mode_t mask = umask(0);
  umask(mask);
  fchmod(fd, 0666 & ~mask);
  close(fd);
  return std::string(buf.data());
}

Status rename_into_place(const std::string& from, const std::string& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) {
    return make_error(ErrorKind::kIo,
                      "cannot rename the finished output into place: " + ec.message(),
                      file_location(to));
  }
  return {};
}

void remove_quietly(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

}  // namespace m4face::video::detail
