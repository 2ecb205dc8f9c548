// Indexed triangle meshes with per-vertex normals, in object space.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "common/result.h"

namespace envmap {

struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  // one per position; need not be unit length, must be non-zero
  std::vector<uint32_t> indices;   // three per triangle, counter-clockwise seen from outside

  size_t vertex_count() const { return positions.size(); }
  size_t triangle_count() const { return indices.size() / 3; }
};

// Checks everything that comes from outside: matching array sizes, an index count that is a
// multiple of three, every index in range, every position and normal finite, every normal
// non-zero. The error names the first offending element ("vertex 17: normal is zero").
Status validate_mesh(const Mesh& mesh);

}  // namespace envmap
