// Internal to the UV generator: error-bounded refinement (UvOptions::max_direction_error). Before the
// generator's passes, every kept triangle is split where per-vertex interpolation of lookup directions
// strays from the true direction by more than the bound, with new vertices on the Phong surface
// through the mesh (geometry/phong_tessellation.h). The result is a world-space mesh that the
// generator then treats like any other (identity transform, no further refinement); its vertices'
// positions are the ones the UV buffer carries, so a client drawing the buffer draws the curved
// surface.
//
// No T-junctions, by construction: a split is decided per edge, never per triangle. An edge is
// known by its two end vertices; its midpoint (for a mesh edge, from that edge's two mesh vertices in
// index order, at a dyadic weight, so it lies on the edge's own Phong curve) and its split decision
// are computed from the edge's own data in one canonical order, so both triangles of the edge reach
// the same bits and the same decision; a split's new vertex is memoised under the pair of end
// indices, so the triangle across reuses it. Edges that do not split are never hashed: a mesh fine
// enough for the bound costs its decisions and nothing else. A triangle splits on the edges that
// split, in the generator's usual 1-, 2- or 4-way patterns, and recurses; the new inner edges are
// decided the same way.
//
// The decision at an edge (P, Q) with midpoint M on the surface: split when the angle between
// normalise(d(P) + d(Q)), what interpolation gives there, and d(M), the lookup direction at M with
// M's own normal, exceeds the bound; never when M's barycentric weights are not multiples of
// 2^-kMaxRefineLevel (the refinement grid), or M has no direction (the eye on it). Barycentric
// weights are dyadic, so they are exact and every decision is reproducible.
//
// A mesh triangle of a cluster that ClusterRefineBound passes (uv_refine_bound.h) is taken whole
// without its three tests: the bound proves each would say "no split", so the result is the same.
//
// Culling happens first, with the generator's own tests on the mesh triangle, so culled triangles
// cost nothing. A kept triangle whose vertex the generator would refuse (not finite, zero normal, the
// eye on it), or an index out of range, makes refinement give up: the generator then runs on the
// unrefined mesh and reports that vertex as it always does. The refined mesh is held to the call's
// limits (UvLimits: its vertices against max_vertices, its indices against max_indices, the cancel
// token polled every kPollBlock sub-triangles); it is single-threaded and so the same whatever the
// generator's thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <glm/vec3.hpp>

#include "common/result.h"
#include "geometry/mesh.h"
#include "geometry/mesh_clusters.h"
#include "geometry/transform.h"
#include "geometry/uv_generator.h"

namespace envmap::uv_detail {

// Edges down to 1/64 of their mesh triangle: at most 65 * 66 / 2 = 2145 points, and so at most 4096
// triangles (a triangulation of the grid's points), from each mesh triangle.
inline constexpr int kMaxRefineLevel = 6;

// Scratch the refinement reuses between calls.
struct RefineScratch {
  Mesh mesh;                                     // the refined mesh, world space
  std::vector<glm::vec3> units;                  // per refined vertex: its lookup direction
  std::unordered_map<uint64_t, uint32_t> edges;  // end pair -> midpoint vertex, for the edges that split
  uint64_t outside_view = 0, culled = 0;         // mesh triangles dropped before refinement
  uint64_t proven = 0;                           // kept mesh triangles taken whole by the cluster bound
  std::vector<uint8_t> cluster_within;           // per cluster: ClusterRefineBound::within
  size_t bytes() const;
};

enum class RefineOutcome { Refined, GaveUp };

// Fills scratch.mesh. An error only for a limit or a cancel; GaveUp where the generator's own checks
// must speak (see above). With clusters, scratch.cluster_within says which clusters' triangles skip
// their tests (one flag per cluster).
Result<RefineOutcome> refine_mesh(const Mesh& mesh, const ObjectTransform& transform, glm::vec3 eye,
                                  const UvOptions& options, const UvLimits& limits, RefineScratch& scratch,
                                  const MeshClusters* clusters = nullptr);

// The refinement bound in radians, as refinement compares against it.
float refine_bound_radians(const UvOptions& options);

}  // namespace envmap::uv_detail
