// estimate_uv_buffer (uv_generator.h): constant time, from the mesh's counts and the options alone.
// The measured constants and what they assume are documented with the declaration.
#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry/uv_generator.h"
#include "uv_emitter.h"

namespace envmap {
namespace {

// Extra vertices and triangles of the triangles that cross a cube edge, per sqrt(triangles).
constexpr double kEdgeVerticesPerRoot = 64.0;
constexpr double kEdgeTrianglesPerRoot = 32.0;

size_t saturate(double x) {
  constexpr double kMax = static_cast<double>(std::numeric_limits<size_t>::max() / 2);
  return x >= kMax ? static_cast<size_t>(kMax) : static_cast<size_t>(x);
}

// Split levels a closed smooth mesh of `triangles` needs: its triangles cover the sphere of normals,
// each about an equilateral patch of 4 pi / triangles steradians; a reflection turns twice as far as
// the normal, so an edge's reflections are about twice the patch's edge apart.
int subdivision_levels(double triangles, const UvOptions& options) {
  if (triangles < 1.0 || options.max_subdivision_depth <= 0) return 0;
  const double pi = 3.14159265358979323846;
  const double edge = std::sqrt(16.0 * pi / (std::sqrt(3.0) * triangles));
  const double spread_deg = 2.0 * edge * 180.0 / pi;
  const double limit_deg = std::max(static_cast<double>(options.max_edge_angle_deg), 1e-3);
  if (spread_deg <= limit_deg) return 0;
  return std::min(options.max_subdivision_depth, static_cast<int>(std::ceil(std::log2(spread_deg / limit_deg))));
}

}  // namespace

UvEstimate estimate_uv_buffer(const Mesh& mesh, const UvOptions& options) {
  const double nv = static_cast<double>(mesh.vertex_count());
  const double nt = static_cast<double>(mesh.triangle_count());
  const int levels = subdivision_levels(nt, options);
  // Leaves of the subdivision; each has its own vertices wherever a corner is a split point.
  const double leaves = nt * std::pow(4.0, levels);
  const double split_vertices = levels > 0 ? 3.0 * leaves : 0.0;
  const double edge_vertices = kEdgeVerticesPerRoot * std::sqrt(leaves);
  const double extra = split_vertices + edge_vertices;
  UvEstimate e;
  e.vertices = saturate(nv + extra);
  e.indices = saturate(3.0 * (leaves + kEdgeTrianglesPerRoot * std::sqrt(leaves)));
  // Per mesh vertex: the world position (a moved mesh), the view-plane code (view culling), the used
  // flag and the lookup record; per triangle, its kept index; then the tasks' extra vertices and
  // index lists, which the merge copies into the output.
  const double per_vertex = static_cast<double>(sizeof(glm::vec3) + (options.view_culling ? 1 : 0) + 1 +
                                                sizeof(uv_detail::VertexLookup));
  e.scratch_bytes = saturate(nv * per_vertex + nt * sizeof(uint32_t) + extra * sizeof(UvVertex) +
                             static_cast<double>(e.indices) * sizeof(uint32_t));
  e.output_bytes = saturate(static_cast<double>(e.vertices) * sizeof(UvVertex) + static_cast<double>(e.indices) * sizeof(uint32_t));
  return e;
}

}  // namespace envmap
