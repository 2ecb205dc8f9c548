#include "geometry/mesh.h"

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

#include <glm/geometric.hpp>

namespace envmap {
namespace {

// Output buffers index vertices with uint32 and the clipper adds vertices of its own, so a mesh is
// kept to 2^31 vertices and 2^31 indices: every index, and every count, then fits in 31 bits.
constexpr size_t kMaxMeshElements = size_t{1} << 31;

bool finite3(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// The reason a normal cannot be used, or nullptr. Consumers normalise in float, so a normal whose
// squared length underflows (or overflows) float would come out as Inf/NaN (or zero): those are
// rejected along with exact zeros, which are by far the common case and get the plain message.
const char* normal_fault(const glm::vec3& n) {
  if (!finite3(n)) return "normal is not finite";
  if (n.x == 0.0f && n.y == 0.0f && n.z == 0.0f) return "normal is zero";
  const float length_squared = glm::dot(n, n);
  if (length_squared < std::numeric_limits<float>::min()) return "normal is too short to normalise in float";
  if (!std::isfinite(length_squared)) return "normal is too long to normalise in float";
  return nullptr;
}

Error vertex_error(size_t vertex, const char* what) { return Error{"vertex " + std::to_string(vertex) + ": " + what}; }

}  // namespace

Status validate_mesh(const Mesh& mesh) {
  const size_t vertex_count = mesh.positions.size();
  if (mesh.normals.size() != vertex_count)
    return Error{"mesh: " + std::to_string(vertex_count) + " positions but " + std::to_string(mesh.normals.size()) +
                 " normals"};
  if (vertex_count > kMaxMeshElements)
    return Error{"mesh: " + std::to_string(vertex_count) + " vertices, more than the limit of 2^31"};
  if (mesh.indices.size() % 3 != 0)
    return Error{"mesh: index count " + std::to_string(mesh.indices.size()) + " is not a multiple of 3"};
  if (mesh.indices.size() > kMaxMeshElements)
    return Error{"mesh: " + std::to_string(mesh.indices.size()) + " indices, more than the limit of 2^31"};

  // Vertices: one pass, position then normal, so the first offending element is named.
  for (size_t i = 0; i < vertex_count; ++i) {
    if (!finite3(mesh.positions[i])) return vertex_error(i, "position is not finite");
    if (const char* fault = normal_fault(mesh.normals[i])) return vertex_error(i, fault);
  }

  // Indices: the scan is a branch per index with no formatting, so 1M-triangle meshes stay cheap;
  // only the failing triangle is looked at again to build the message.
  const uint32_t* indices = mesh.indices.data();
  const size_t index_count = mesh.indices.size();
  for (size_t k = 0; k < index_count; ++k) {
    if (indices[k] < vertex_count) continue;
    return Error{"triangle " + std::to_string(k / 3) + ": index " + std::to_string(indices[k]) +
                 " out of range (mesh has " + std::to_string(vertex_count) + " vertices)"};
  }
  return ok_status();
}

}  // namespace envmap
