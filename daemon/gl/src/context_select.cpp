// Chooses the backend, once: by name, or "auto" in the documented order (gl/context.h).
#include <array>
#include <string>

#include "backends.h"
#include "gl/context.h"
#include "gl/log.h"

namespace envmap::gl {
namespace {

using Factory = Result<std::unique_ptr<Context>> (*)(const ContextOptions&);

struct Backend {
  std::string_view name;
  Factory create;
};

constexpr std::array<Backend, 4> kBackends = {{
    {"egl-device", create_egl_device_context},
    {"egl-gbm", create_egl_gbm_context},
    {"egl-surfaceless", create_egl_surfaceless_context},
    {"osmesa", create_osmesa_context},
}};

constexpr std::array<std::string_view, 4> kNames = {kBackends[0].name, kBackends[1].name, kBackends[2].name,
                                                     kBackends[3].name};

}  // namespace

std::span<const std::string_view> backend_names() { return kNames; }

std::string Context::describe() const {
  std::string s = std::string(backend_name()) + ": " + api_.caps.version + " (" + api_.caps.renderer + ")";
  if (robust_) s += ", robust";
  return s;
}

Result<std::unique_ptr<Context>> create_context(const ContextOptions& options) {
  if (options.backend != "auto") {
    for (const Backend& b : kBackends)
      if (b.name == options.backend) return b.create(options);
    std::string known;
    for (const Backend& b : kBackends) known += (known.empty() ? "" : ", ") + std::string(b.name);
    return Error{"unknown GL backend '" + options.backend + "' (known: auto, " + known + ")"};
  }
  std::string failures;
  for (size_t i = 0; i < kBackends.size(); ++i) {
    Result<std::unique_ptr<Context>> ctx = kBackends[i].create(options);
    if (ctx) {
      log(LogLevel::Debug, "GL context: " + ctx.value()->describe());
      return ctx;
    }
    failures += (failures.empty() ? "" : "; ") + ctx.error().message;
    const std::string next = i + 1 < kBackends.size() ? "trying " + std::string(kBackends[i + 1].name) : "no backend left";
    log(LogLevel::Info, ctx.error().message + "; " + next);
  }
  return Error{"no GL backend could be created: " + failures};
}

}  // namespace envmap::gl
