// Built instead of backend_osmesa.cpp when ENVMAP_WITH_OSMESA is off or OSMesa was not found: the
// backend still exists by name and says why it cannot work.
#include "backends.h"

namespace envmap::gl {

bool osmesa_built() { return false; }

Result<std::unique_ptr<Context>> create_osmesa_context(const ContextOptions& /*options*/) {
  return Error{"osmesa: built without OSMesa (configure with ENVMAP_WITH_OSMESA=on and libosmesa6-dev)",
               ErrorKind::Unavailable};
}

}  // namespace envmap::gl
