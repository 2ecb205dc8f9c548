// Shared by the GL suites: a context of a named backend, or a skip with the reason when the machine
// has none (no GL is not a failure of the code under test).
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "gl/context.h"

namespace envmap::gl::testing {

// The backends every GL suite runs on: llvmpipe through EGL surfaceless, and OSMesa where built.
inline const char* const kTestBackends[] = {"egl-surfaceless", "osmesa"};

inline std::unique_ptr<Context> try_context(const std::string& backend, std::string& why) {
  ContextOptions options;
  options.backend = backend;
  Result<std::unique_ptr<Context>> ctx = create_context(options);
  if (!ctx) {
    why = ctx.error().message;
    return nullptr;
  }
  return std::move(ctx.value());
}

// Test-name suffix of a backend parameter ("egl-surfaceless" -> "egl_surfaceless").
inline std::string backend_test_name(const ::testing::TestParamInfo<const char*>& param) {
  std::string name = param.param;
  for (char& c : name)
    if (c == '-') c = '_';
  return name;
}

}  // namespace envmap::gl::testing

// Declares `std::unique_ptr<Context> var` or skips the test naming the backend and its error.
#define ENVMAP_CONTEXT_OR_SKIP(var, backend)                                                           \
  std::string var##_why;                                                                               \
  std::unique_ptr<::envmap::gl::Context> var = ::envmap::gl::testing::try_context(backend, var##_why); \
  if (!var) GTEST_SKIP() << "no GL context from " << (backend) << ": " << var##_why
