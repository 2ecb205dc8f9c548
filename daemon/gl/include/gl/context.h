// A headless GL context behind one small interface, its backend chosen once at start-up.
//
// Backends, in the order "auto" tries them (hardware first, then software):
//   egl-device       EGL_EXT_platform_device + EGL_EXT_device_enumeration (headless NVIDIA, any
//                    EGL device; Mesa's software device is skipped unless asked for by index)
//   egl-gbm          EGL on GBM over a DRM render node /dev/dri/renderD* (kiosk GPUs)
//   egl-surfaceless  EGL_MESA_platform_surfaceless (Mesa; llvmpipe where there is no GPU)
//   osmesa           OSMesa, pure software, desktop GL compatibility profile (optional at build
//                    time; a build without it keeps a backend that says so)
// Every EGL backend asks for GLES 3 first and falls back to GLES 2 (the floor), with a robust
// context (EGL_EXT_create_context_robustness, lose-context-on-reset) where the extension exists.
// Rendering goes to framebuffer objects; no backend creates a window or a real surface.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "geometry/result.h"
#include "gl/gl_api.h"

namespace envmap::gl {

struct ContextOptions {
  std::string backend = "auto";  // a name from backend_names() or "auto"
  // egl-device: a device index ("0"); egl-gbm: a render-node path. Empty: the first that works.
  std::string device;
  bool allow_gles3 = true;       // false pins GLES 2.0 (tests of the floor)
  bool robustness = true;        // ask for reset notification where the extension exists
};

class Context {
 public:
  virtual ~Context() = default;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  virtual std::string_view backend_name() const = 0;
  // Makes the context current on the calling thread (callers do so before each frame, so several
  // contexts in one process stay correct).
  virtual Status make_current() = 0;

  const GlApi& gl() const { return api_; }
  // Created with lose-context-on-reset notification, so a reset is reported by
  // glGetGraphicsResetStatus.
  bool robust() const { return robust_; }
  // "egl-surfaceless: OpenGL ES 3.2 Mesa 22.3.6 (llvmpipe ...), robust"
  std::string describe() const;

 protected:
  Context() = default;
  GlApi api_;
  bool robust_ = false;
};

// The backend names in "auto" order, osmesa included even when built without it.
std::span<const std::string_view> backend_names();
bool osmesa_built();

// Creates a context with the named backend, or with the first backend that works for "auto"; each
// failure of "auto" is logged with what is tried next. The error of the last resort names every
// backend and why it failed.
Result<std::unique_ptr<Context>> create_context(const ContextOptions& options = {});

}  // namespace envmap::gl
