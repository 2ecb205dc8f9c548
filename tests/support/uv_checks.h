// Shared checks on a UvBuffer for the generator's tests and stress suite.
#pragma once

#include <cmath>
#include <string>

#include <glm/geometric.hpp>

#include "geometry/uv_buffer.h"

namespace envmap::test {

inline bool finite3(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Empty string when the buffer is well formed, else what is wrong with it: every value finite, every
// (u, v) inside its face's inner rectangle, q > 0 and uvq / q == uv, indices in range and grouped
// by face with the faces' vertices.
inline std::string buffer_problem(const UvBuffer& b) {
  const float tol = 1e-6f;
  for (size_t i = 0; i < b.vertices.size(); ++i) {
    const UvVertex& v = b.vertices[i];
    const std::string at = "vertex " + std::to_string(i) + ": ";
    if (!finite3(v.position) || !finite3(v.normal) || !finite3(v.uvq) || !std::isfinite(v.uv.x) ||
        !std::isfinite(v.uv.y))
      return at + "non-finite value";
    if (v.face > 5) return at + "bad face";
    const AtlasLayout::UvRect r = b.layout.inner_rect_uv(static_cast<CubeFace>(v.face));
    if (v.uv.x < r.min.x - tol || v.uv.y < r.min.y - tol || v.uv.x > r.max.x + tol || v.uv.y > r.max.y + tol)
      return at + "uv outside its face's rectangle";
    if (!(v.uvq.z > 0.0f)) return at + "q is not positive";
    if (std::abs(v.uvq.x / v.uvq.z - v.uv.x) > 1e-5f || std::abs(v.uvq.y / v.uvq.z - v.uv.y) > 1e-5f)
      return at + "projective uv disagrees with affine uv";
    if (std::abs(glm::length(v.normal) - 1.0f) > 1e-4f) return at + "normal is not unit length";
  }
  uint32_t expected_first = 0;
  for (int f = 0; f < 6; ++f) {
    const FaceRange& range = b.faces[static_cast<size_t>(f)];
    if (range.first_index != expected_first || range.index_count % 3 != 0) return "face ranges are not contiguous";
    for (uint32_t k = range.first_index; k < range.first_index + range.index_count; ++k) {
      if (b.indices[k] >= b.vertices.size()) return "index out of range";
      if (b.vertices[b.indices[k]].face != static_cast<uint32_t>(f)) return "index in the wrong face's range";
    }
    expected_first += range.index_count;
  }
  if (expected_first != b.indices.size()) return "face ranges do not cover the indices";
  if (b.stats.triangles_out * 3 != b.indices.size()) return "triangles_out disagrees with the index count";
  return {};
}

inline double triangle_area(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  return 0.5 * glm::length(glm::cross(b - a, c - a));
}

inline double buffer_area(const UvBuffer& b) {
  double sum = 0.0;
  for (size_t t = 0; t + 2 < b.indices.size(); t += 3)
    sum +=
        triangle_area(glm::dvec3(b.vertices[b.indices[t]].position), glm::dvec3(b.vertices[b.indices[t + 1]].position),
                      glm::dvec3(b.vertices[b.indices[t + 2]].position));
  return sum;
}

}  // namespace envmap::test
