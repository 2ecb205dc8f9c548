// The GL entry points envmap uses, loaded once per context through the backend's GetProcAddress.
//
// Why a table and not libGLESv2: OSMesa is a complete desktop-GL library that exports glClear & co.
// itself, so linking it next to libGLESv2 would bind each call to whichever library loaded first.
// Loading through eglGetProcAddress / OSMesaGetProcAddress gives each backend the entry points of its
// own implementation. The subset below is GLES 2.0 core, which desktop GL 2.1+ (with FBOs, GL 3.0 or
// ARB_framebuffer_object) also provides under the same names, so one renderer runs on both.
#pragma once

#include <GLES2/gl2.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "common/result.h"

namespace envmap::gl {

// X(return type, name, parameter list) for every required entry point.
#define ENVMAP_GL_REQUIRED_FUNCTIONS(X)                                                                \
  X(GLenum, GetError, (void))                                                                          \
  X(const GLubyte*, GetString, (GLenum))                                                               \
  X(void, GetIntegerv, (GLenum, GLint*))                                                               \
  X(void, Viewport, (GLint, GLint, GLsizei, GLsizei))                                                  \
  X(void, ClearColor, (GLfloat, GLfloat, GLfloat, GLfloat))                                            \
  X(void, Clear, (GLbitfield))                                                                         \
  X(void, Enable, (GLenum))                                                                            \
  X(void, Disable, (GLenum))                                                                           \
  X(void, DepthFunc, (GLenum))                                                                         \
  X(void, DepthMask, (GLboolean))                                                                      \
  X(void, CullFace, (GLenum))                                                                          \
  X(void, PixelStorei, (GLenum, GLint))                                                                \
  X(void, ReadPixels, (GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*))                         \
  X(void, Finish, (void))                                                                              \
  X(void, Flush, (void))                                                                               \
  X(void, GenTextures, (GLsizei, GLuint*))                                                             \
  X(void, DeleteTextures, (GLsizei, const GLuint*))                                                    \
  X(void, BindTexture, (GLenum, GLuint))                                                               \
  X(void, ActiveTexture, (GLenum))                                                                     \
  X(void, TexImage2D, (GLenum, GLint, GLint, GLsizei, GLsizei, GLint, GLenum, GLenum, const void*))    \
  X(void, TexSubImage2D, (GLenum, GLint, GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, const void*)) \
  X(void, TexParameteri, (GLenum, GLenum, GLint))                                                      \
  X(void, GenFramebuffers, (GLsizei, GLuint*))                                                         \
  X(void, DeleteFramebuffers, (GLsizei, const GLuint*))                                                \
  X(void, BindFramebuffer, (GLenum, GLuint))                                                           \
  X(void, FramebufferTexture2D, (GLenum, GLenum, GLenum, GLuint, GLint))                               \
  X(void, FramebufferRenderbuffer, (GLenum, GLenum, GLenum, GLuint))                                   \
  X(GLenum, CheckFramebufferStatus, (GLenum))                                                          \
  X(void, GenRenderbuffers, (GLsizei, GLuint*))                                                        \
  X(void, DeleteRenderbuffers, (GLsizei, const GLuint*))                                               \
  X(void, BindRenderbuffer, (GLenum, GLuint))                                                          \
  X(void, RenderbufferStorage, (GLenum, GLenum, GLsizei, GLsizei))                                     \
  X(GLuint, CreateShader, (GLenum))                                                                    \
  X(void, ShaderSource, (GLuint, GLsizei, const GLchar* const*, const GLint*))                         \
  X(void, CompileShader, (GLuint))                                                                     \
  X(void, GetShaderiv, (GLuint, GLenum, GLint*))                                                       \
  X(void, GetShaderInfoLog, (GLuint, GLsizei, GLsizei*, GLchar*))                                      \
  X(void, DeleteShader, (GLuint))                                                                      \
  X(GLuint, CreateProgram, (void))                                                                     \
  X(void, AttachShader, (GLuint, GLuint))                                                              \
  X(void, BindAttribLocation, (GLuint, GLuint, const GLchar*))                                         \
  X(void, LinkProgram, (GLuint))                                                                       \
  X(void, GetProgramiv, (GLuint, GLenum, GLint*))                                                      \
  X(void, GetProgramInfoLog, (GLuint, GLsizei, GLsizei*, GLchar*))                                     \
  X(void, DeleteProgram, (GLuint))                                                                     \
  X(void, UseProgram, (GLuint))                                                                        \
  X(GLint, GetUniformLocation, (GLuint, const GLchar*))                                                \
  X(void, Uniform1i, (GLint, GLint))                                                                   \
  X(void, Uniform1f, (GLint, GLfloat))                                                                 \
  X(void, Uniform2fv, (GLint, GLsizei, const GLfloat*))                                                \
  X(void, Uniform3fv, (GLint, GLsizei, const GLfloat*))                                                \
  X(void, UniformMatrix3fv, (GLint, GLsizei, GLboolean, const GLfloat*))                               \
  X(void, UniformMatrix4fv, (GLint, GLsizei, GLboolean, const GLfloat*))                               \
  X(void, GenBuffers, (GLsizei, GLuint*))                                                              \
  X(void, DeleteBuffers, (GLsizei, const GLuint*))                                                     \
  X(void, BindBuffer, (GLenum, GLuint))                                                                \
  X(void, BufferData, (GLenum, GLsizeiptr, const void*, GLenum))                                       \
  X(void, BufferSubData, (GLenum, GLintptr, GLsizeiptr, const void*))                                  \
  X(void, VertexAttribPointer, (GLuint, GLint, GLenum, GLboolean, GLsizei, const void*))               \
  X(void, EnableVertexAttribArray, (GLuint))                                                           \
  X(void, DisableVertexAttribArray, (GLuint))                                                          \
  X(void, DrawElements, (GLenum, GLsizei, GLenum, const void*))                                        \
  X(void, DrawArrays, (GLenum, GLint, GLsizei))

enum class GlFlavour { Gles, Desktop };

// What the context turned out to be, filled by load_gl_api from glGetString and the extension list.
struct GlCaps {
  GlFlavour flavour = GlFlavour::Gles;
  int major = 2;  // context version
  int minor = 0;
  std::string version, renderer, vendor;
  bool uint_indices = false;          // OES_element_index_uint, GLES 3, or desktop
  bool npot_mipmaps = false;          // OES_texture_npot, GLES 3, or desktop
  bool depth24 = false;               // OES_depth24, GLES 3, or desktop
  bool texture_max_level = false;     // GL_TEXTURE_MAX_LEVEL exists (GLES 3, desktop)
  bool unpack_row_length = false;     // GL_UNPACK_ROW_LENGTH exists (GLES 3, desktop): sub-rectangle uploads
  bool seamless_cube_enable = false;  // desktop: glEnable(GL_TEXTURE_CUBE_MAP_SEAMLESS) is needed
  bool reset_status = false;          // a glGetGraphicsResetStatus* entry point was found
  // Pixel-buffer readback (GLES 3, desktop GL 3.2): glReadPixels into a GL_PIXEL_PACK_BUFFER returns
  // at once, a fence says when the copy is done, glMapBufferRange reads it. Every entry point below
  // (PixelBufferApi) was found.
  bool pixel_buffer_readback = false;
};

// GLsync is an opaque pointer (GLES3/gl3.h); the table keeps it as one so that this header needs only
// GLES 2's.
using GlSyncHandle = void*;

using GetProcFn = void* (*)(const char* name, void* user);

struct GlApi {
#define ENVMAP_GL_DECLARE(ret, name, params) ret(GL_APIENTRY* name) params = nullptr;
  ENVMAP_GL_REQUIRED_FUNCTIONS(ENVMAP_GL_DECLARE)
#undef ENVMAP_GL_DECLARE
  // Optional: GLES 3.2 glGetGraphicsResetStatus, GL_EXT_robustness ...EXT, ARB_robustness ...ARB.
  GLenum(GL_APIENTRY* GetGraphicsResetStatus)(void) = nullptr;
  // Optional: pixel-buffer readback (caps.pixel_buffer_readback), GLES 3.0 / desktop GL 3.2 core.
  void*(GL_APIENTRY* MapBufferRange)(GLenum, GLintptr, GLsizeiptr, GLbitfield) = nullptr;
  GLboolean(GL_APIENTRY* UnmapBuffer)(GLenum) = nullptr;
  GlSyncHandle(GL_APIENTRY* FenceSync)(GLenum, GLbitfield) = nullptr;
  GLenum(GL_APIENTRY* ClientWaitSync)(GlSyncHandle, GLbitfield, uint64_t) = nullptr;
  void(GL_APIENTRY* DeleteSync)(GlSyncHandle) = nullptr;
  GlCaps caps;
};

// Loads every entry point (a missing required one is an error naming it) and fills caps. The context
// must be current. `flavour` says how to read the version string and which extensions apply.
// gles2_only: a driver may return GLES 3.x for a 2.0 request (EGL allows any compatible version);
// this makes caps describe GLES 2.0 plus extensions, so the floor's code paths run anyway.
Status load_gl_api(GetProcFn get_proc, void* user, GlFlavour flavour, GlApi& api, bool gles2_only = false);

// Exact-token match in a space-separated extension string (GL or EGL): "GL_OES_depth24" does not
// match "GL_OES_depth24_extra".
bool has_extension_token(std::string_view extensions, std::string_view token);

// "GL_INVALID_ENUM", "GL_OUT_OF_MEMORY", ... or "GL error 0x....".
std::string gl_error_name(GLenum error);
// Drains glGetError; returns an error naming `what` and every pending error token, or ok.
Status check_gl(const GlApi& api, std::string_view what);

}  // namespace envmap::gl
