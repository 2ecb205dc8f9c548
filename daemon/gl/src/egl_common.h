// What the three EGL backends share: error names, extension probes, display reference counting, and
// the context creation (GLES 3 then GLES 2, robust where possible, surfaceless or a 1x1 pbuffer).
#pragma once

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "common/result.h"
#include "gl/context.h"

namespace envmap::gl {

// "EGL_BAD_MATCH", ... or "EGL error 0x....".
std::string egl_error_name(EGLint error);
// The name of eglGetError() now, for messages: "eglInitialize: EGL_NOT_INITIALIZED".
std::string egl_failure(std::string_view call);

// Client extensions (EGL_EXT_client_extensions); empty when the EGL has none.
std::string egl_client_extensions();
bool egl_has_client_extension(std::string_view token);

// eglGetPlatformDisplayEXT, or an error naming the missing extension.
Result<EGLDisplay> egl_platform_display(EGLenum platform, void* native_display);

// An EGL context on an initialised display. Owns the display reference (terminated when the last
// context on it goes: EGL displays are per-process singletons) and whatever native object the
// platform needed (a GBM device and its fd), released last.
class EglContext final : public Context {
 public:
  ~EglContext() override;
  std::string_view backend_name() const override { return backend_; }
  Status make_current() override;

  // Initialises `display` and creates the context on it; `release_native` runs after the display is
  // released (or on failure).
  static Result<std::unique_ptr<Context>> create(std::string_view backend, EGLDisplay display,
                                                 const ContextOptions& options,
                                                 std::function<void()> release_native = {});

 private:
  EglContext() = default;
  std::string backend_;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  EGLSurface surface_ = EGL_NO_SURFACE;  // a 1x1 pbuffer only without EGL_KHR_surfaceless_context
  bool display_referenced_ = false;
  std::function<void()> release_native_;
};

}  // namespace envmap::gl
