// The factories of the context backends (one file each); context_select.cpp picks among them.
#pragma once

#include <memory>

#include "common/result.h"
#include "gl/context.h"

namespace envmap::gl {

Result<std::unique_ptr<Context>> create_egl_device_context(const ContextOptions& options);
Result<std::unique_ptr<Context>> create_egl_gbm_context(const ContextOptions& options);
Result<std::unique_ptr<Context>> create_egl_surfaceless_context(const ContextOptions& options);
Result<std::unique_ptr<Context>> create_osmesa_context(const ContextOptions& options);

}  // namespace envmap::gl
