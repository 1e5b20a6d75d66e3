// The renderer's GLSL sources (shaders.cpp) and the program compilation it shares with
// the overlay (overlay.cpp, whose shader is its own). The mesh shader is compiled four
// times (renderer.cpp, Renderer::Impl::init), after "#version 330 core" and the defines
// TEXTURED and GLOSSY; the others are whole programs.
#pragma once

#include "gl_api.h"
#include "m4face/fapu/result.h"

namespace m4face::render::detail {

// Attribute locations shared by the shaders.
enum : GLuint { kAttrPosition = 0, kAttrNormal = 1, kAttrColor = 2, kAttrUv = 3 };

extern const char* const kMeshVs;        // the face's parts: lighting per vertex (matte)
extern const char* const kMeshFs;        // ... and per pixel (glossy), the texture
extern const char* const kBackgroundVs;  // the background picture, a full-frame triangle
extern const char* const kBackgroundFs;
extern const char* const kMarkerVs;  // feature-point markers: round points
extern const char* const kMarkerFs;
extern const char* const kTextVs;  // their labels: quads in pixels, the font atlas
extern const char* const kTextFs;

// Compiles and links a program from its two sources; `name` is for the error message.
Result<GLuint> compile_program(const GlApi& gl, const char* name, const char* vs_src,
                               const char* fs_src);

}  // namespace m4face::render::detail
