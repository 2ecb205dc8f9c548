// osmesa: Mesa's off-screen software renderer (llvmpipe behind it), a desktop GL compatibility
// context. Removed upstream in Mesa 25.1, so it is a build option; Debian 12 still ships it.
// OSMesa reports no error codes: a failed call is named, and that is all it tells.
#include <GL/osmesa.h>

#include <vector>

#include "backends.h"
#include "common/log.h"

namespace envmap::gl {
namespace {

void* osmesa_proc(const char* name, void* /*user*/) { return reinterpret_cast<void*>(OSMesaGetProcAddress(name)); }

class OsmesaContext final : public Context {
 public:
  ~OsmesaContext() override {
    if (context_ != nullptr) {
      if (OSMesaGetCurrentContext() == context_) OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
      OSMesaDestroyContext(context_);
    }
  }
  std::string_view backend_name() const override { return "osmesa"; }
  Status make_current() override {
    if (OSMesaGetCurrentContext() == context_) return ok_status();
    // The 1x1 colour buffer is never drawn to: every frame goes to a framebuffer object.
    if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, 1, 1))
      return Error{"osmesa: OSMesaMakeCurrent failed"};
    return ok_status();
  }

  static Result<std::unique_ptr<Context>> create() {
    std::unique_ptr<OsmesaContext> ctx(new OsmesaContext());
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           24,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_COMPAT_PROFILE,
                           0};
    ctx->context_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (ctx->context_ == nullptr)
      return Error{"osmesa: OSMesaCreateContextAttribs(RGBA, compatibility profile) failed"};
    ctx->buffer_.assign(4, 0);
    if (Status s = ctx->make_current(); !s) return s.error();
    if (Status s = load_gl_api(osmesa_proc, nullptr, GlFlavour::Desktop, ctx->api_); !s)
      return Error{"osmesa: " + s.error().message};
    if (ctx->api_.caps.major < 2) return Error{"osmesa: desktop GL " + ctx->api_.caps.version + " is below 2.0"};
    return std::unique_ptr<Context>(std::move(ctx));
  }

 private:
  OsmesaContext() = default;
  OSMesaContext context_ = nullptr;
  std::vector<unsigned char> buffer_;
};

}  // namespace

bool osmesa_built() { return true; }

Result<std::unique_ptr<Context>> create_osmesa_context(const ContextOptions& /*options*/) {
  return OsmesaContext::create();
}

}  // namespace envmap::gl
