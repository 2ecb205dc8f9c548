// Chooses the backend, once: by name (then, with fallback, the rest of the order), or "auto" in the
// documented order; and records what failed first, so a fallback is never silent (gl/context.h).
#include <array>
#include <string>

#include "backends.h"
#include "common/log.h"
#include "driver_pinning.h"
#include "gl/context.h"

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

bool BackendSelection::fell_back() const {
  if (failed.empty()) return false;
  if (requested != "auto") return true;  // the named one is the first that failed
  for (const BackendAttempt& a : failed)
    if (!a.unavailable) return true;
  return false;
}

std::string BackendSelection::fallback_reason() const {
  if (!fell_back()) return "";
  std::string reason;
  for (const BackendAttempt& a : failed)
    reason += (reason.empty() ? "" : "; ") + a.error + (a.unavailable ? " (not on this machine)" : "");
  return reason;
}

Result<std::unique_ptr<Context>> create_context(const ContextOptions& options) {
  const bool is_auto = options.backend == "auto";
  size_t first = 0;
  if (!is_auto) {
    while (first < kBackends.size() && kBackends[first].name != options.backend) ++first;
    if (first == kBackends.size()) {
      std::string known;
      for (const Backend& b : kBackends) known += (known.empty() ? "" : ", ") + std::string(b.name);
      return Error{"unknown GL backend '" + options.backend + "' (known: auto, " + known + ")"};
    }
  }
  // A named backend without fallback is tried alone; otherwise the rest of the order follows it.
  const size_t last = is_auto || options.fallback ? kBackends.size() : first + 1;
  BackendSelection selection{.requested = options.backend, .failed = {}};
  for (size_t i = first; i < last; ++i) {
    Result<std::unique_ptr<Context>> ctx = kBackends[i].create(options);
    pin_gl_driver_for_leak_check();  // a failed attempt may have loaded a driver too
    if (ctx) {
      ctx.value()->selection_ = selection;
      if (selection.fell_back())
        log(LogLevel::Warning, "GL backend fallback: asked for " + options.backend + ", running " +
                                   std::string(kBackends[i].name) + " after: " + selection.fallback_reason());
      log(LogLevel::Debug, "GL context: " + ctx.value()->describe());
      return ctx;
    }
    const Error& e = ctx.error();
    selection.failed.push_back({std::string(kBackends[i].name), e.message, e.kind == ErrorKind::Unavailable});
    if (last - first == 1) return e;  // the named backend alone: its own error, as it came
    const std::string next = i + 1 < last ? "trying " + std::string(kBackends[i + 1].name) : "no backend left";
    log(LogLevel::Info, e.message + "; " + next);
  }
  std::string failures;
  for (const BackendAttempt& a : selection.failed) failures += (failures.empty() ? "" : "; ") + a.error;
  const std::string asked = is_auto ? "" : " (asked for " + options.backend + ", fallback on)";
  return Error{"no GL backend could be created" + asked + ": " + failures};
}

}  // namespace envmap::gl
