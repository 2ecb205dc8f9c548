// The UV buffer of a built-in UV sphere (`rings` rings, twice as many segments) seen from an eye, with
// or without back-face culling: the buffer the direction-error suites measure, made one way for all of
// them. A buffer that fails to generate fails the test (and comes back empty).
#pragma once

#include <gtest/gtest.h>

#include <glm/vec3.hpp>

#include "geometry/mesh_builtin.h"
#include "geometry/uv_generator.h"

namespace envmap::test {

inline UvBuffer uv_sphere_buffer(int rings, const glm::vec3& eye, bool cull_backfaces) {
  UvOptions options;
  options.cull_backfaces = cull_backfaces;
  UvGenerator generator;
  UvBuffer buffer;
  const Status s = generator.generate(make_uv_sphere({.rings = rings, .segments = 2 * rings}).value(),
                                      ObjectTransform(), eye, options, buffer);
  EXPECT_TRUE(s.ok()) << (s ? "" : s.error().message);
  return buffer;
}

}  // namespace envmap::test
