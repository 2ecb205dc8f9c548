// Whether two UV buffers are the same bit for bit, for the tests of what must not change a buffer
// (thread counts, view culling within its pyramid, mesh clusters, the SIMD per-vertex pass).
#pragma once

#include <cstring>
#include <string>

#include "geometry/uv_buffer.h"

namespace envmap::test {

// Empty when a and b hold the same vertices (bytes), indices, face ranges and the counts that say
// what was culled, clipped and kept; else the first difference.
inline std::string difference(const UvBuffer& a, const UvBuffer& b) {
  if (a.vertices.size() != b.vertices.size())
    return "vertex counts " + std::to_string(a.vertices.size()) + " and " + std::to_string(b.vertices.size());
  for (size_t i = 0; i < a.vertices.size(); ++i)
    if (std::memcmp(&a.vertices[i], &b.vertices[i], sizeof(UvVertex)) != 0) return "vertex " + std::to_string(i);
  if (a.indices != b.indices) return "indices";
  for (size_t f = 0; f < 6; ++f)
    if (a.faces[f].first_index != b.faces[f].first_index || a.faces[f].index_count != b.faces[f].index_count)
      return "face range " + std::to_string(f);
  const UvStats &x = a.stats, &y = b.stats;
  if (x.culled != y.culled) return "culled " + std::to_string(x.culled) + " and " + std::to_string(y.culled);
  if (x.outside_view != y.outside_view)
    return "outside_view " + std::to_string(x.outside_view) + " and " + std::to_string(y.outside_view);
  if (x.clipped != y.clipped || x.subdivided != y.subdivided || x.single_face != y.single_face ||
      x.triangles_out != y.triangles_out)
    return "clipped, subdivided, single_face or triangles_out";
  return {};
}

}  // namespace envmap::test
