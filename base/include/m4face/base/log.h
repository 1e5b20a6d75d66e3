// The libraries' logger: a callback the caller passes in a module's settings, as dav1d's
// Dav1dLogger is. No library prints, and none holds logging state of its own (no global
// stream, no verbosity flag): what a library tolerates it tells the caller's callback, and
// the caller decides where it goes (the `m4face` command prints "warning: ..." to stderr;
// a test collects the messages; an embedding program logs them its own way).
//
// A message is one line without its newline, usually "file:line:col: what (tolerated)".
// The callback runs on the thread that called into the library, and may be empty.
#pragma once

#include <functional>
#include <string>

namespace m4face {

using WarnFn = std::function<void(const std::string& message)>;

}  // namespace m4face
