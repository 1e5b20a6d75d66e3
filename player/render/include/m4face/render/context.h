// What the renderer needs from a GL context: a way to resolve GL functions and a
// framebuffer to draw into. OffscreenContext (headless) and Window (GLFW) provide both.
#pragma once

#include <cstdint>

namespace m4face::render {

// Resolves a GL function name ("glDrawElements") on the current context; null if unknown.
using GetProcAddressFn = void* (*)(const char* name);

// Where a frame ends up. The renderer draws into its own 4x multisampled buffers and
// resolves into `framebuffer` (a GL framebuffer object name, 0 for the window's back
// buffer). When top_row_first is true the renderer draws the picture upside down (the
// projection flips y), so that glReadPixels of the target returns rows top to bottom with
// no extra copy; a multisample resolve itself cannot flip. When has_depth is true the
// framebuffer also has a depth buffer (24 bits or more) the renderer may use: without
// multisampling it then draws straight into it, saving a full-frame copy per frame.
struct Target {
  uint32_t framebuffer = 0;
  int width = 0;   // pixels
  int height = 0;  // pixels
  bool top_row_first = false;
  bool has_depth = false;
};

}  // namespace m4face::render
