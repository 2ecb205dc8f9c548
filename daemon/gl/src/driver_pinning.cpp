#include "driver_pinning.h"

#if defined(__SANITIZE_ADDRESS__)
#define ENVMAP_LEAK_CHECKED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ENVMAP_LEAK_CHECKED 1
#endif
#endif

#ifdef ENVMAP_LEAK_CHECKED
#include <dlfcn.h>
#include <link.h>

#include <string>
#include <string_view>
#include <vector>
#endif

namespace envmap::gl {

#ifdef ENVMAP_LEAK_CHECKED

void pin_gl_driver_for_leak_check() {
  // The modules of Mesa and LLVM that the GL libraries load at run time (what lsan.supp names).
  static constexpr std::string_view kDriverModules[] = {"_dri.so",   "libEGL_mesa", "libgallium",
                                                        "libOSMesa", "libglapi",    "libLLVM"};
  std::vector<std::string> loaded;
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* out) {
        const std::string_view name = info->dlpi_name != nullptr ? info->dlpi_name : "";
        for (std::string_view module : kDriverModules)
          if (name.find(module) != std::string_view::npos)
            static_cast<std::vector<std::string>*>(out)->emplace_back(name);
        return 0;
      },
      &loaded);
  // Outside the iteration, which holds the loader's lock. RTLD_NOLOAD only promotes a module that is
  // already loaded to RTLD_NODELETE; the handle is never closed, which is the point.
  for (const std::string& path : loaded) dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
}

#else

void pin_gl_driver_for_leak_check() {}

#endif

}  // namespace envmap::gl
