#include "egl_common.h"

#include <dlfcn.h>

#include <cstdio>
#include <map>
#include <mutex>
#include <utility>

#include "common/log.h"

namespace envmap::gl {
namespace {

// EGL displays are per-process singletons: two contexts on one display must not terminate it under
// each other, so references are counted here (EGL_KHR_display_reference is not in Debian 12's Mesa).
std::mutex& display_mutex() {
  static std::mutex m;
  return m;
}
std::map<EGLDisplay, int>& display_refs() {
  static std::map<EGLDisplay, int> refs;
  return refs;
}

Status reference_display(EGLDisplay display) {
  std::lock_guard lock(display_mutex());
  int& refs = display_refs()[display];
  if (refs == 0) {
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) {
      display_refs().erase(display);
      return Error{egl_failure("eglInitialize")};
    }
  }
  ++refs;
  return ok_status();
}

void unreference_display(EGLDisplay display) {
  std::lock_guard lock(display_mutex());
  auto it = display_refs().find(display);
  if (it == display_refs().end()) return;
  if (--it->second == 0) {
    eglTerminate(display);
    display_refs().erase(it);
  }
}

// Core entry points through eglGetProcAddress need EGL_KHR_get_all_proc_addresses (Mesa has it);
// elsewhere they come from the GLES library by name.
struct ProcLoader {
  bool all_through_egl = false;
  void* gles_library = nullptr;
};

void* load_proc(const char* name, void* user) {
  auto* loader = static_cast<ProcLoader*>(user);
  if (loader->all_through_egl) return reinterpret_cast<void*>(eglGetProcAddress(name));
  if (loader->gles_library) {
    if (void* p = dlsym(loader->gles_library, name)) return p;
  }
  return reinterpret_cast<void*>(eglGetProcAddress(name));
}

struct Attempt {
  int gles_major;
  bool robust;
};

}  // namespace

std::string egl_error_name(EGLint error) {
  switch (error) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    case EGL_BAD_DEVICE_EXT: return "EGL_BAD_DEVICE_EXT";
    default: break;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "EGL error 0x%04x", static_cast<unsigned>(error));
  return buf;
}

std::string egl_failure(std::string_view call) {
  return std::string(call) + " failed: " + egl_error_name(eglGetError());
}

std::string egl_client_extensions() {
  const char* s = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (s == nullptr) {
    eglGetError();  // EGL_BAD_DISPLAY where client extensions are unsupported; not an error for us
    return {};
  }
  return s;
}

bool egl_has_client_extension(std::string_view token) { return has_extension_token(egl_client_extensions(), token); }

Result<EGLDisplay> egl_platform_display(EGLenum platform, void* native_display) {
  if (!egl_has_client_extension("EGL_EXT_platform_base"))
    return Error{"EGL client extension EGL_EXT_platform_base is missing"};
  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_display == nullptr) return Error{"eglGetPlatformDisplayEXT is missing"};
  EGLDisplay display = get_display(platform, native_display, nullptr);
  if (display == EGL_NO_DISPLAY) return Error{egl_failure("eglGetPlatformDisplayEXT")};
  return display;
}

EglContext::~EglContext() {
  if (display_ != EGL_NO_DISPLAY) {
    if (eglGetCurrentContext() == context_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (surface_ != EGL_NO_SURFACE) eglDestroySurface(display_, surface_);
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
    if (display_referenced_) unreference_display(display_);
  }
  if (release_native_) release_native_();
}

Status EglContext::make_current() {
  if (eglGetCurrentContext() == context_) return ok_status();
  if (!eglMakeCurrent(display_, surface_, surface_, context_))
    return Error{backend_ + ": " + egl_failure("eglMakeCurrent")};
  return ok_status();
}

Result<std::unique_ptr<Context>> EglContext::create(std::string_view backend, EGLDisplay display,
                                                    const ContextOptions& options,
                                                    std::function<void()> release_native) {
  std::unique_ptr<EglContext> ctx(new EglContext());
  ctx->backend_ = std::string(backend);
  ctx->display_ = display;
  ctx->release_native_ = std::move(release_native);
  const std::string prefix = ctx->backend_ + ": ";

  if (Status s = reference_display(display); !s) return Error{prefix + s.error().message};
  ctx->display_referenced_ = true;

  const char* ext_c = eglQueryString(display, EGL_EXTENSIONS);
  const std::string ext = ext_c ? ext_c : "";
  const bool surfaceless = has_extension_token(ext, "EGL_KHR_surfaceless_context");
  const bool robustness_ext = has_extension_token(ext, "EGL_EXT_create_context_robustness");
  const bool gles3_ext = has_extension_token(ext, "EGL_KHR_create_context");
  if (!eglBindAPI(EGL_OPENGL_ES_API)) return Error{prefix + egl_failure("eglBindAPI(EGL_OPENGL_ES_API)")};

  Attempt attempts[4];
  int n = 0;
  const bool want_robust = options.robustness && robustness_ext;
  const bool try_gles3 = options.allow_gles3 && gles3_ext;
  if (try_gles3 && want_robust) attempts[n++] = {3, true};
  if (try_gles3) attempts[n++] = {3, false};
  if (want_robust) attempts[n++] = {2, true};
  attempts[n++] = {2, false};

  std::string tried;
  EGLConfig config = nullptr;
  for (int i = 0; i < n; ++i) {
    const Attempt& a = attempts[i];
    const EGLint renderable = a.gles_major >= 3 ? EGL_OPENGL_ES3_BIT_KHR : EGL_OPENGL_ES2_BIT;
    // Surface type 0 matches every config: we never draw to a surface unless we need the pbuffer.
    const EGLint config_attribs[] = {
        EGL_RENDERABLE_TYPE, renderable, EGL_SURFACE_TYPE, surfaceless ? 0 : EGL_PBUFFER_BIT,
        EGL_RED_SIZE,        8,          EGL_GREEN_SIZE,   8,
        EGL_BLUE_SIZE,       8,          EGL_NONE};
    EGLint count = 0;
    const std::string what = std::string("GLES ") + std::to_string(a.gles_major) + (a.robust ? " robust" : "");
    if (!eglChooseConfig(display, config_attribs, &config, 1, &count) || count < 1) {
      tried += (tried.empty() ? "" : "; ") + what + ": no config (" + egl_error_name(eglGetError()) + ")";
      continue;
    }
    EGLint context_attribs[8];
    int k = 0;
    context_attribs[k++] = EGL_CONTEXT_CLIENT_VERSION;
    context_attribs[k++] = a.gles_major;
    if (a.robust) {
      context_attribs[k++] = EGL_CONTEXT_OPENGL_ROBUST_ACCESS_EXT;
      context_attribs[k++] = EGL_TRUE;
      context_attribs[k++] = EGL_CONTEXT_OPENGL_RESET_NOTIFICATION_STRATEGY_EXT;
      context_attribs[k++] = EGL_LOSE_CONTEXT_ON_RESET_EXT;
    }
    context_attribs[k++] = EGL_NONE;
    ctx->context_ = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
    if (ctx->context_ != EGL_NO_CONTEXT) {
      ctx->robust_ = a.robust;
      if (!tried.empty()) log(LogLevel::Info, prefix + "created " + what + " after: " + tried);
      break;
    }
    tried += (tried.empty() ? "" : "; ") + what + ": " + egl_failure("eglCreateContext");
  }
  if (ctx->context_ == EGL_NO_CONTEXT) return Error{prefix + "no context: " + tried};

  if (!surfaceless) {
    const EGLint pbuffer_attribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
    ctx->surface_ = eglCreatePbufferSurface(display, config, pbuffer_attribs);
    if (ctx->surface_ == EGL_NO_SURFACE)
      return Error{prefix + "no EGL_KHR_surfaceless_context and " + egl_failure("eglCreatePbufferSurface")};
  }
  if (!eglMakeCurrent(display, ctx->surface_, ctx->surface_, ctx->context_))
    return Error{prefix + egl_failure("eglMakeCurrent")};

  static ProcLoader loader = [] {
    ProcLoader l;
    l.all_through_egl = egl_has_client_extension("EGL_KHR_get_all_proc_addresses");
    if (!l.all_through_egl) l.gles_library = dlopen("libGLESv2.so.2", RTLD_NOW | RTLD_LOCAL);
    return l;
  }();
  if (!loader.all_through_egl && !has_extension_token(ext, "EGL_KHR_get_all_proc_addresses") &&
      loader.gles_library == nullptr)
    return Error{prefix +
                 "eglGetProcAddress cannot load core GL functions (no EGL_KHR_get_all_proc_addresses) and "
                 "libGLESv2.so.2 does not open"};
  if (Status s = load_gl_api(load_proc, &loader, GlFlavour::Gles, ctx->api_, !options.allow_gles3); !s)
    return Error{prefix + s.error().message};
  return std::unique_ptr<Context>(std::move(ctx));
}

}  // namespace envmap::gl
