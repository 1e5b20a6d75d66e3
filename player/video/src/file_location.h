// Private: the Location of an error about a whole file.
#pragma once

#include <string>

#include "m4face/fapu/result.h"

namespace m4face::video::detail {

inline Location file_location(const std::string& path) {
  Location where;
  where.file = path;
  return where;
}

}  // namespace m4face::video::detail
