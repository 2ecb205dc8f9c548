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

// How many times the mesh's triangles error-bounded refinement makes (UvOptions::max_direction_error),
// for the same closed smooth mesh. Its edges' lookup directions are about 2 * edge apart (above);
// interpolating across such an arc misses its midpoint by about arc^2 / 8 radians, which is
// 14.5 / triangles, or 9.2 * face_size / triangles texels of a face (a texel is about (pi / 2) /
// face_size). Halving an edge quarters the error and quadruples the triangles, so meeting a bound T
// takes error / T times the triangles. The largest error of a mesh is about twice that typical one
// (the default 4030-triangle sphere, faces of 256: 1.17 texels at most), and a close eye turns
// lookup directions faster still: the estimate takes 40 * face_size / (triangles * T), at most the
// refinement grid's 4^kMaxRefineLevel (uv_refine.h).
double refinement_factor(double triangles, const UvOptions& options) {
  if (!(options.max_direction_error > 0.0f) || triangles < 1.0) return 1.0;
  constexpr double kErrorTexelsPerFaceTexel = 40.0;
  constexpr double kGridMultiple = 4096.0;  // 4^6
  const double typical = kErrorTexelsPerFaceTexel * static_cast<double>(options.layout.face_size) / triangles;
  return std::clamp(typical / static_cast<double>(options.max_direction_error), 1.0, kGridMultiple);
}

}  // namespace

UvEstimate estimate_uv_buffer(const Mesh& mesh, const UvOptions& options) {
  // Refinement hands the generator a refined mesh (identity transform, no further refinement), and
  // keeps it beside the buffer: its positions, normals, indices, lookup directions and edge table.
  const double refine = refinement_factor(static_cast<double>(mesh.triangle_count()), options);
  const double nv = static_cast<double>(mesh.vertex_count()) * refine;
  const double nt = static_cast<double>(mesh.triangle_count()) * refine;
  const double refine_scratch =
      refine > 1.0 ? nv * (2 * sizeof(glm::vec3) + sizeof(glm::vec3) + 48.0) + nt * 3 * sizeof(uint32_t) : 0.0;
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
  const double per_vertex =
      static_cast<double>(sizeof(glm::vec3) + (options.view_culling ? 1 : 0) + 1 + sizeof(uv_detail::VertexLookup));
  e.scratch_bytes = saturate(nv * per_vertex + nt * sizeof(uint32_t) + extra * sizeof(UvVertex) +
                             static_cast<double>(e.indices) * sizeof(uint32_t) + refine_scratch);
  e.output_bytes =
      saturate(static_cast<double>(e.vertices) * sizeof(UvVertex) + static_cast<double>(e.indices) * sizeof(uint32_t));
  return e;
}

}  // namespace envmap
