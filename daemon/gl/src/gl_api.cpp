#include "gl/gl_api.h"

#include <cstdio>
#include <string>

namespace envmap::gl {
namespace {

// Desktop-only enums, kept here so the GLES headers stay the only ones included.
constexpr GLenum kGuiltyContextReset = 0x8253;
constexpr GLenum kInnocentContextReset = 0x8254;
constexpr GLenum kUnknownContextReset = 0x8255;

// "OpenGL ES 3.2 Mesa 22.3.6" or "4.5 (Compatibility Profile) Mesa 22.3.6".
void parse_version(const std::string& v, GlFlavour flavour, int& major, int& minor) {
  const char* p = v.c_str();
  if (flavour == GlFlavour::Gles) {
    const std::string_view prefix = "OpenGL ES ";
    if (v.rfind(prefix, 0) == 0) p += prefix.size();
    // "OpenGL ES-CM 1.1" never reaches here: we only create GLES 2+ contexts.
  }
  if (std::sscanf(p, "%d.%d", &major, &minor) != 2) {
    major = 2;
    minor = 0;
  }
}

}  // namespace

bool has_extension_token(std::string_view extensions, std::string_view token) {
  if (token.empty()) return false;
  size_t pos = 0;
  while (pos < extensions.size()) {
    const size_t end = extensions.find(' ', pos);
    const std::string_view word =
        extensions.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos);
    if (word == token) return true;
    if (end == std::string_view::npos) break;
    pos = end + 1;
  }
  return false;
}

std::string gl_error_name(GLenum error) {
  switch (error) {
    case GL_NO_ERROR: return "GL_NO_ERROR";
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case 0x0503: return "GL_STACK_OVERFLOW";
    case 0x0504: return "GL_STACK_UNDERFLOW";
    case 0x0507: return "GL_CONTEXT_LOST";
    case kGuiltyContextReset: return "GL_GUILTY_CONTEXT_RESET";
    case kInnocentContextReset: return "GL_INNOCENT_CONTEXT_RESET";
    case kUnknownContextReset: return "GL_UNKNOWN_CONTEXT_RESET";
    default: break;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "GL error 0x%04x", static_cast<unsigned>(error));
  return buf;
}

Status check_gl(const GlApi& api, std::string_view what) {
  std::string errors;
  // Bounded: a lost context may report GL_CONTEXT_LOST forever.
  for (int i = 0; i < 16; ++i) {
    const GLenum e = api.GetError();
    if (e == GL_NO_ERROR) break;
    if (!errors.empty()) errors += ", ";
    errors += gl_error_name(e);
  }
  if (errors.empty()) return ok_status();
  return Error{std::string(what) + ": " + errors};
}

Status load_gl_api(GetProcFn get_proc, void* user, GlFlavour flavour, GlApi& api, bool gles2_only) {
  api = GlApi{};
#define ENVMAP_GL_LOAD(ret, name, params)                                            \
  api.name = reinterpret_cast<ret(GL_APIENTRY*) params>(get_proc("gl" #name, user)); \
  if (api.name == nullptr) return Error{"GL entry point gl" #name " is missing"};
  ENVMAP_GL_REQUIRED_FUNCTIONS(ENVMAP_GL_LOAD)
#undef ENVMAP_GL_LOAD

  GlCaps& caps = api.caps;
  caps.flavour = flavour;
  auto str = [&](GLenum e) {
    const GLubyte* s = api.GetString(e);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
  };
  caps.version = str(GL_VERSION);
  caps.renderer = str(GL_RENDERER);
  caps.vendor = str(GL_VENDOR);
  const std::string ext = str(GL_EXTENSIONS);
  parse_version(caps.version, flavour, caps.major, caps.minor);
  if (gles2_only && flavour == GlFlavour::Gles && caps.major > 2) {
    caps.major = 2;
    caps.minor = 0;
  }

  const bool desktop = flavour == GlFlavour::Desktop;
  const bool gles3 = !desktop && caps.major >= 3;
  caps.uint_indices = desktop || gles3 || has_extension_token(ext, "GL_OES_element_index_uint");
  caps.npot_mipmaps = desktop || gles3 || has_extension_token(ext, "GL_OES_texture_npot");
  caps.depth24 = desktop || gles3 || has_extension_token(ext, "GL_OES_depth24");
  caps.texture_max_level = desktop || gles3;
  // GLES 2 (even with GL_EXT_unpack_subimage) packs a sub-rectangle itself: the floor keeps one path.
  caps.unpack_row_length = desktop || gles3;
  caps.seamless_cube_enable = desktop && (caps.major > 3 || (caps.major == 3 && caps.minor >= 2) ||
                                          has_extension_token(ext, "GL_ARB_seamless_cube_map"));

  // Reset status: the core name where the version has it, else the extension's suffixed one.
  using ResetFn = GLenum(GL_APIENTRY*)(void);
  const bool core_reset = desktop ? (caps.major > 4 || (caps.major == 4 && caps.minor >= 5))
                                  : (caps.major > 3 || (caps.major == 3 && caps.minor >= 2));
  if (core_reset) api.GetGraphicsResetStatus = reinterpret_cast<ResetFn>(get_proc("glGetGraphicsResetStatus", user));
  if (!api.GetGraphicsResetStatus && has_extension_token(ext, desktop ? "GL_ARB_robustness" : "GL_EXT_robustness"))
    api.GetGraphicsResetStatus = reinterpret_cast<ResetFn>(
        get_proc(desktop ? "glGetGraphicsResetStatusARB" : "glGetGraphicsResetStatusEXT", user));
  caps.reset_status = api.GetGraphicsResetStatus != nullptr;

  // Pixel-buffer readback: core in GLES 3.0 and desktop GL 3.2 (ARB_sync is 3.2's fence).
  const bool pbo_core = desktop ? (caps.major > 3 || (caps.major == 3 && caps.minor >= 2)) : gles3;
  if (pbo_core) {
    api.MapBufferRange = reinterpret_cast<decltype(api.MapBufferRange)>(get_proc("glMapBufferRange", user));
    api.UnmapBuffer = reinterpret_cast<decltype(api.UnmapBuffer)>(get_proc("glUnmapBuffer", user));
    api.FenceSync = reinterpret_cast<decltype(api.FenceSync)>(get_proc("glFenceSync", user));
    api.ClientWaitSync = reinterpret_cast<decltype(api.ClientWaitSync)>(get_proc("glClientWaitSync", user));
    api.DeleteSync = reinterpret_cast<decltype(api.DeleteSync)>(get_proc("glDeleteSync", user));
  }
  caps.pixel_buffer_readback =
      api.MapBufferRange && api.UnmapBuffer && api.FenceSync && api.ClientWaitSync && api.DeleteSync;
  return check_gl(api, "querying the GL context");
}

}  // namespace envmap::gl
