// The commands' outputs (-o), checked before any work and written so that nothing the
// user had is lost: an output that is also an input is refused; a symbolic link is
// followed (the file it points to is replaced, the link stays); a FIFO or a device is
// written in place, never replaced by a regular file; "-" is stdout. Also: files removed
// when a catchable signal ends the process, and the check that stdout took what was
// written to it.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "m4face/fapu/result.h"

namespace m4face::cli {

struct OutputTarget {
  std::string given;       // as on the command line
  std::string path;        // the file to write: `given` with symbolic links followed
  bool to_stdout = false;  // "-"
  bool direct = false;     // an existing FIFO or device: written in place (see use_stdout)
  // Where the writer should write: "-" for stdout and direct targets, else `path`.
  std::string writer_path() const { return to_stdout || direct ? std::string("-") : path; }
};

// Checks an output file named by -o against the command's inputs (paths as given; "-"
// and empty ones are skipped). kUsage errors: an empty name, an existing folder, a name
// that is one of the inputs (the same file, also through links), more than 40 links.
Result<OutputTarget> resolve_output(const std::string& given,
                                    const std::vector<std::string>& inputs);

// For a direct target: opens it for writing and makes it the process's stdout, so that
// a writer given "-" writes into it. Nothing for other targets. kIo when it cannot be
// opened.
Status use_stdout_for(const OutputTarget& target);

// True when `a` and `b` name the same existing file.
bool same_file(const std::string& a, const std::string& b);

// Files removed by the process when SIGINT, SIGTERM, SIGHUP or SIGQUIT ends it (the
// handler removes them, restores the default action and raises the signal again). For
// commands that block in reads and writes (encode, decode); render and export poll
// interrupt_requested() (interrupt.h) instead. One alive at a time.
class RemoveOnSignal {
 public:
  static constexpr int kMaxFiles = 8;
  RemoveOnSignal();
  ~RemoveOnSignal();
  RemoveOnSignal(const RemoveOnSignal&) = delete;
  RemoveOnSignal& operator=(const RemoveOnSignal&) = delete;
  // Adds a path (at most kMaxFiles, each shorter than 4096 bytes; others are ignored).
  void add(const std::string& path);
};

// Flushes stdout (C and C++ streams); kIo naming "stdout" and the reason when the data
// could not be written (a full disk, /dev/full, a closed pipe).
Status flush_stdout();

}  // namespace m4face::cli
