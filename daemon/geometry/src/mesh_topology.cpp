#include "geometry/mesh_topology.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <unordered_map>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <glm/vec4.hpp>

namespace envmap {
namespace {

uint64_t position_key_hash(const glm::vec3& p) {
  std::array<uint32_t, 3> bits{};
  std::memcpy(bits.data(), &p, sizeof bits);
  uint64_t h = 1469598103934665603ull;
  for (uint32_t b : bits) h = (h ^ b) * 1099511628211ull;
  return h;
}

struct PositionEqual {
  bool operator()(const glm::vec3& a, const glm::vec3& b) const { return std::memcmp(&a, &b, sizeof a) == 0; }
};
struct PositionHash {
  size_t operator()(const glm::vec3& p) const { return static_cast<size_t>(position_key_hash(p)); }
};

}  // namespace

MeshTopology analyse_topology(const Mesh& mesh) {
  MeshTopology t;
  if (mesh.positions.empty()) return t;
  t.bounds_min = t.bounds_max = mesh.positions[0];
  for (const glm::vec3& p : mesh.positions) {
    t.bounds_min = glm::min(t.bounds_min, p);
    t.bounds_max = glm::max(t.bounds_max, p);
  }
  // Weld by position bits.
  std::unordered_map<glm::vec3, uint32_t, PositionHash, PositionEqual> first;
  first.reserve(mesh.positions.size());
  std::vector<uint32_t> weld(mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    weld[i] = first.emplace(mesh.positions[i], static_cast<uint32_t>(i)).first->second;

  std::vector<uint64_t> edges;  // directed, (a << 32) | b
  edges.reserve(mesh.indices.size());
  double volume = 0.0;
  const size_t nt = mesh.triangle_count();
  for (size_t k = 0; k < nt; ++k) {
    const uint32_t* ix = &mesh.indices[3 * k];
    if (ix[0] >= weld.size() || ix[1] >= weld.size() || ix[2] >= weld.size()) return t;  // not a mesh to cull
    const uint32_t a = weld[ix[0]], b = weld[ix[1]], c = weld[ix[2]];
    if (a == b || b == c || c == a) continue;  // welded to a line or a point: no surface
    edges.push_back(uint64_t{a} << 32 | b);
    edges.push_back(uint64_t{b} << 32 | c);
    edges.push_back(uint64_t{c} << 32 | a);
    const glm::dvec3 p0(mesh.positions[ix[0]]), p1(mesh.positions[ix[1]]), p2(mesh.positions[ix[2]]);
    volume += glm::dot(p0, glm::cross(p1, p2));
  }
  if (edges.empty()) return t;
  std::sort(edges.begin(), edges.end());
  // Each directed edge once (no two triangles run the same way along it)...
  if (std::adjacent_find(edges.begin(), edges.end()) != edges.end()) return t;
  // ...and its reverse present (the neighbour across it runs the other way).
  for (uint64_t e : edges) {
    const uint64_t reverse = (e << 32) | (e >> 32);
    if (!std::binary_search(edges.begin(), edges.end(), reverse)) return t;
  }
  t.closed = true;
  t.outward = volume > 0.0;
  return t;
}

bool backfaces_hidden(const MeshTopology& topology, const ObjectTransform& transform, glm::vec3 eye) {
  if (!topology.closed || !topology.outward) return false;
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (int corner = 0; corner < 8; ++corner) {
    const glm::vec3 p((corner & 1) ? topology.bounds_max.x : topology.bounds_min.x,
                      (corner & 2) ? topology.bounds_max.y : topology.bounds_min.y,
                      (corner & 4) ? topology.bounds_max.z : topology.bounds_min.z);
    const glm::vec3 w(transform.model() * glm::vec4(p, 1.0f));
    lo = glm::min(lo, w);
    hi = glm::max(hi, w);
  }
  // Widened by a millionth of the box's size (and a floor), so that rounding of the moved corners
  // never puts a surface point outside the box the eye is tested against.
  const glm::vec3 margin = 1e-6f * (hi - lo) + glm::vec3(1e-6f);
  lo -= margin;
  hi += margin;
  const bool inside =
      eye.x >= lo.x && eye.x <= hi.x && eye.y >= lo.y && eye.y <= hi.y && eye.z >= lo.z && eye.z <= hi.z;
  // A mirrored transform (negative determinant) turns the winding, and so outward, around.
  const bool mirrored = glm::determinant(glm::mat3(transform.model())) < 0.0f;
  return !inside && !mirrored;
}

}  // namespace envmap
