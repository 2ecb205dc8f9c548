// egl-gbm: EGL on a GBM device over a DRM render node (/dev/dri/renderD128...), for kiosk GPUs with
// no display server. Render nodes need no DRM master, so this works next to a running compositor.
#include <fcntl.h>
#include <gbm.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "backends.h"
#include "egl_common.h"

namespace envmap::gl {
namespace {

std::vector<std::string> render_nodes() {
  std::vector<std::string> nodes;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev/dri", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("renderD", 0) == 0) nodes.push_back(entry.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  return nodes;
}

}  // namespace

Result<std::unique_ptr<Context>> create_egl_gbm_context(const ContextOptions& options) {
  const std::string prefix = "egl-gbm: ";
  if (!egl_has_client_extension("EGL_KHR_platform_gbm") && !egl_has_client_extension("EGL_MESA_platform_gbm"))
    return Error{prefix + "EGL client extension EGL_KHR_platform_gbm is missing", ErrorKind::Unavailable};
  const std::vector<std::string> nodes =
      options.device.empty() ? render_nodes() : std::vector<std::string>{options.device};
  if (nodes.empty()) return Error{prefix + "no DRM render node under /dev/dri", ErrorKind::Unavailable};

  std::string tried;
  for (const std::string& node : nodes) {
    const int fd = ::open(node.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) {
      tried += (tried.empty() ? "" : "; ") + node + ": " + std::strerror(errno);
      continue;
    }
    gbm_device* gbm = gbm_create_device(fd);
    if (gbm == nullptr) {
      ::close(fd);
      tried += (tried.empty() ? "" : "; ") + node + ": gbm_create_device failed";
      continue;
    }
    auto release = [gbm, fd] {
      gbm_device_destroy(gbm);
      ::close(fd);
    };
    Result<EGLDisplay> d = egl_platform_display(EGL_PLATFORM_GBM_KHR, gbm);
    if (!d) {
      release();
      tried += (tried.empty() ? "" : "; ") + node + ": " + d.error().message;
      continue;
    }
    // From here the context owns the GBM device: its destructor (or a failed create) releases it.
    Result<std::unique_ptr<Context>> ctx = EglContext::create("egl-gbm", d.value(), options, release);
    if (ctx) return ctx;
    tried += (tried.empty() ? "" : "; ") + node + ": " + ctx.error().message;
  }
  return Error{prefix + tried};
}

}  // namespace envmap::gl
