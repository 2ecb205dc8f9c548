// egl-surfaceless: Mesa's surfaceless platform. Renders to FBOs only; with no GPU, Mesa picks
// llvmpipe. Where the client extension is missing but EGL_PLATFORM=surfaceless is set, the default
// display is that platform too (Mesa reads the variable in eglGetDisplay).
#include <cstdlib>
#include <cstring>

#include "backends.h"
#include "egl_common.h"

namespace envmap::gl {

Result<std::unique_ptr<Context>> create_egl_surfaceless_context(const ContextOptions& options) {
  EGLDisplay display = EGL_NO_DISPLAY;
  if (egl_has_client_extension("EGL_MESA_platform_surfaceless")) {
    Result<EGLDisplay> d = egl_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY);
    if (!d) return Error{"egl-surfaceless: " + d.error().message};
    display = d.value();
  } else {
    const char* platform = std::getenv("EGL_PLATFORM");
    if (platform == nullptr || std::strcmp(platform, "surfaceless") != 0)
      return Error{"egl-surfaceless: EGL client extension EGL_MESA_platform_surfaceless is missing",
                   ErrorKind::Unavailable};
    display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (display == EGL_NO_DISPLAY)
      return Error{"egl-surfaceless: " + egl_failure("eglGetDisplay(EGL_PLATFORM=surfaceless)")};
  }
  return EglContext::create("egl-surfaceless", display, options);
}

}  // namespace envmap::gl
