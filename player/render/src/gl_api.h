// The GL entry points the renderer uses, loaded through the current context's
// get-proc-address (OSMesaGetProcAddress, eglGetProcAddress, glfwGetProcAddress). Nothing
// here links libGL or libOSMesa: if libGL's symbols won over OSMesa's, every GL call would
// silently do nothing (docs/design.md §4). The prototypes from glcorearb.h are only used in
// decltype, so a direct call to ::glXxx fails at link time instead of misbehaving.
#pragma once

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <string>

#include "m4face/fapu/result.h"
#include "m4face/render/context.h"

namespace m4face::render::detail {

// Only the functions the renderer, the offscreen context and the window use.
// clang-format off
#define M4FACE_GL_FUNCTIONS(X) \
  X(ActiveTexture) \
  X(AttachShader) \
  X(BindBuffer) \
  X(BindFramebuffer) \
  X(BindRenderbuffer) \
  X(BindTexture) \
  X(BindVertexArray) \
  X(BlendFuncSeparate) \
  X(BlitFramebuffer) \
  X(BufferData) \
  X(BufferSubData) \
  X(CheckFramebufferStatus) \
  X(Clear) \
  X(ClearColor) \
  X(CompileShader) \
  X(CreateProgram) \
  X(CreateShader) \
  X(CullFace) \
  X(DeleteBuffers) \
  X(DeleteFramebuffers) \
  X(DeleteProgram) \
  X(DeleteRenderbuffers) \
  X(DeleteShader) \
  X(DeleteTextures) \
  X(DeleteVertexArrays) \
  X(DepthFunc) \
  X(DepthMask) \
  X(Disable) \
  X(DrawArrays) \
  X(DrawElements) \
  X(Enable) \
  X(EnableVertexAttribArray) \
  X(FramebufferRenderbuffer) \
  X(FrontFace) \
  X(GenBuffers) \
  X(GenFramebuffers) \
  X(GenRenderbuffers) \
  X(GenTextures) \
  X(GenVertexArrays) \
  X(GetError) \
  X(GetIntegerv) \
  X(GetProgramInfoLog) \
  X(GetProgramiv) \
  X(GetShaderInfoLog) \
  X(GetShaderiv) \
  X(GetString) \
  X(GetUniformLocation) \
  X(LinkProgram) \
  X(PixelStorei) \
  X(ReadBuffer) \
  X(ReadPixels) \
  X(RenderbufferStorage) \
  X(RenderbufferStorageMultisample) \
  X(ShaderSource) \
  X(TexImage2D) \
  X(TexParameteri) \
  X(Uniform1f) \
  X(Uniform1i) \
  X(Uniform2f) \
  X(Uniform4fv) \
  X(UniformMatrix4fv) \
  X(UseProgram) \
  X(VertexAttribPointer) \
  X(Viewport)
// clang-format on

struct GlApi {
#define M4FACE_GL_MEMBER(name) decltype(&::gl##name) name = nullptr;
  M4FACE_GL_FUNCTIONS(M4FACE_GL_MEMBER)
#undef M4FACE_GL_MEMBER
};

// Resolves every function of M4FACE_GL_FUNCTIONS through get_proc on the current context,
// then checks that glGetString(GL_VERSION) answers (it returns null when the dispatch does
// not know the context). kUnsupported names the first missing function.
Status load_gl(GetProcAddressFn get_proc, GlApi& gl);

// "GL_VERSION / GL_RENDERER" of the current context, for messages.
std::string gl_description(const GlApi& gl);

}  // namespace m4face::render::detail
