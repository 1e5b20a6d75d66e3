// Private: temporary output files next to their target, renamed into place at the end.
#pragma once

#include <string>

#include "m4face/fapu/result.h"

namespace m4face::video::detail {

// Creates an empty, uniquely named file "<dir>/.<name>.XXXXXX.part" next to `target`
// and returns its path. kIo when the folder does not exist or is not writable.
Result<std::string> create_temp_beside(const std::string& target);

// Renames `from` to `to` (same folder, so atomic on POSIX). kIo on failure.
Status rename_into_place(const std::string& from, const std::string& to);

// Removes a file if it exists, ignoring errors (cleanup paths).
void remove_quietly(const std::string& path);

}  // namespace m4face::video::detail
