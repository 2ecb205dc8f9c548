// egl-device: EGL_EXT_platform_device over EGL_EXT_device_enumeration, the headless path of NVIDIA's
// driver (and of Mesa's render nodes). Without an explicit index, software devices
// (EGL_MESA_device_software) are skipped: "auto" then reaches egl-surfaceless, which is the same
// llvmpipe under a clearer name.
#include <cstdlib>
#include <string>

#include "backends.h"
#include "common/log.h"
#include "egl_common.h"

namespace envmap::gl {

Result<std::unique_ptr<Context>> create_egl_device_context(const ContextOptions& options) {
  const std::string prefix = "egl-device: ";
  for (const char* token : {"EGL_EXT_device_enumeration", "EGL_EXT_platform_device"})
    if (!egl_has_client_extension(token)) {
      // EGL_EXT_device_base implies enumeration (it is enumeration + query).
      if (std::string(token) == "EGL_EXT_device_enumeration" && egl_has_client_extension("EGL_EXT_device_base"))
        continue;
      return Error{prefix + "EGL client extension " + token + " is missing", ErrorKind::Unavailable};
    }
  auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto query_device_string =
      reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (query_devices == nullptr) return Error{prefix + "eglQueryDevicesEXT is missing", ErrorKind::Unavailable};

  constexpr EGLint kMaxDevices = 16;
  EGLDeviceEXT devices[kMaxDevices];
  EGLint count = 0;
  if (!query_devices(kMaxDevices, devices, &count)) return Error{prefix + egl_failure("eglQueryDevicesEXT")};
  if (count == 0) return Error{prefix + "no EGL devices", ErrorKind::Unavailable};

  int wanted = -1;
  if (!options.device.empty()) {
    char* end = nullptr;
    const long v = std::strtol(options.device.c_str(), &end, 10);
    if (end == options.device.c_str() || *end != '\0' || v < 0 || v >= count)
      return Error{prefix + "device '" + options.device + "' is not an index below " + std::to_string(count)};
    wanted = static_cast<int>(v);
  }

  std::string tried;
  bool attempted = false;  // a device other than a skipped software one was there
  for (EGLint i = 0; i < count; ++i) {
    if (wanted >= 0 && i != wanted) continue;
    const char* dext = query_device_string ? query_device_string(devices[i], EGL_EXTENSIONS) : nullptr;
    const bool software = dext && has_extension_token(dext, "EGL_MESA_device_software");
    if (software && wanted < 0) {
      tried += (tried.empty() ? "" : "; ") + std::string("device ") + std::to_string(i) + ": software, skipped";
      continue;
    }
    attempted = true;
    Result<EGLDisplay> d = egl_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i]);
    if (!d) {
      tried += (tried.empty() ? "" : "; ") + std::string("device ") + std::to_string(i) + ": " + d.error().message;
      continue;
    }
    Result<std::unique_ptr<Context>> ctx = EglContext::create("egl-device", d.value(), options);
    if (ctx) return ctx;
    tried += (tried.empty() ? "" : "; ") + std::string("device ") + std::to_string(i) + ": " + ctx.error().message;
  }
  // Only software devices, skipped: no device of this backend's kind is here (not a broken one).
  return Error{prefix + "no usable device (" + tried + ")", attempted ? ErrorKind::Failed : ErrorKind::Unavailable};
}

}  // namespace envmap::gl
