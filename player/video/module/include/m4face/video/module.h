// The m4face program's side of the video module. The program does not link FFmpeg, SDL2 or
// libyuv (about 160 shared libraries, 65 ms to load): it opens libm4face_video.so with
// dlopen the first time a command needs audio or video (module_shim.cpp stands in for the
// module's free and static functions), so that `m4face --version`, `info` and every command
// without media start without them. Programs that link m4face::video (find_package) do not
// use this: they link the library itself.
#pragma once

#include <string>

#include "m4face/base/result.h"

namespace m4face::video {

// Opens the module once; every later call (from any thread) waits for the first one and
// returns its result. The error names the file and says why (dlopen's message, or a module
// from another build). `render` calls it on the MP4 writer's thread at its start, so that
// the load overlaps the GL context and the face.
Status load_video_module();

// Where the module is looked for: $M4FACE_MODULE_DIR when set, else the folder the build
// and `cmake --install` put it in, relative to the running program.
std::string video_module_path();

// The same for any module of the program (the speech module uses it too): the path of
// `file_name` in that folder, and dlopen of it (RTLD_LAZY | RTLD_LOCAL, kept open for the
// life of the process), or an Error naming the file with dlopen's reason.
std::string program_module_path(const std::string& file_name);
Result<void*> open_program_module(const std::string& file_name, const std::string& what);

}  // namespace m4face::video
