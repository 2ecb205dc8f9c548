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
//
// What "asked for" means, and when the backend that runs is a fallback (BackendSelection):
//   - a named backend is asked for by name. It runs or start-up fails, unless `fallback` is on: then
//     the backends after it in the auto order are tried, and any of them running is a fallback;
//   - "auto" asks for the first backend of its order whose device is on this machine. A backend that
//     reports ErrorKind::Unavailable (no EGL device but software ones, no render node, no extension,
//     OSMesa not built) is passed over and is not a fallback; one that is there and fails (a driver
//     that does not load, eglInitialize failing) makes whatever runs after it a fallback. So a machine
//     without a GPU running llvmpipe through egl-surfaceless is no fallback, while a GPU kiosk whose
//     egl-gbm fails and that renders on llvmpipe, or a fresh install whose egl-surfaceless fails and
//     that renders on OSMesa, is one.
// A fallback is logged as a warning naming every backend tried and why it failed; the daemon also
// puts it in its STATUS= line and its version 2 hello_reply.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.h"
#include "gl/gl_api.h"

namespace envmap::gl {

struct ContextOptions {
  std::string backend = "auto";  // a name from backend_names() or "auto"
  // A named backend that fails gives way to the ones after it in the auto order (a fallback).
  bool fallback = false;
  // egl-device: a device index ("0"); egl-gbm: a render-node path. Empty: the first that works.
  std::string device;
  bool allow_gles3 = true;  // false pins GLES 2.0 (tests of the floor)
  bool robustness = true;   // ask for reset notification where the extension exists
};

// One backend that create_context tried before the one that runs.
struct BackendAttempt {
  std::string backend;       // "egl-gbm"
  std::string error;         // its error, which names the backend: "egl-gbm: /dev/dri/renderD128: ..."
  bool unavailable = false;  // ErrorKind::Unavailable: not on this machine, rather than broken
};

// How the backend of a context was chosen (the rules at the top of this file).
struct BackendSelection {
  std::string requested = "auto";      // "auto" or the backend name asked for
  std::vector<BackendAttempt> failed;  // in the order tried, before the one that runs
  // A named backend failed, or under "auto" one that is on this machine failed.
  bool fell_back() const;
  // Empty without a fallback; else every backend tried and why, "; "-separated.
  std::string fallback_reason() const;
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
  // What was asked for and what failed before this backend (set by create_context).
  const BackendSelection& selection() const { return selection_; }

 protected:
  Context() = default;
  GlApi api_;
  bool robust_ = false;

 private:
  friend Result<std::unique_ptr<Context>> create_context(const ContextOptions& options);
  BackendSelection selection_;
};

// The backend names in "auto" order, osmesa included even when built without it.
std::span<const std::string_view> backend_names();
bool osmesa_built();

// Creates a context with the named backend (then, with `fallback`, the ones after it), or with the
// first backend that works for "auto"; each failure is logged with what is tried next, a fallback as a
// warning. When more than one was tried, the error of the last resort names every backend and why it
// failed; a named backend alone fails with its own error.
Result<std::unique_ptr<Context>> create_context(const ContextOptions& options = {});

}  // namespace envmap::gl
