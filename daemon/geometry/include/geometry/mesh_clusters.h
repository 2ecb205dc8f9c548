// What the UV generator needs of a mesh that does not depend on the eye, built once per mesh (at
// scene selection) so that each pose skips whole clusters of triangles instead of testing each one:
//
// - clusters: runs of 4 to kMaxClusterTriangles consecutive triangles whose face normals stay
//   within about 32 degrees of the run's first, each with a bounding sphere and a cone holding its
//   face normals. One sphere-plane test rejects a cluster outside the view, one
//   cone test a cluster that faces away from the eye; only the survivors' triangles are read.
// - unit normals: each mesh normal normalised as the generator would, so that a pose with the
//   identity transform reads them instead of normalising every used vertex again.
// - the shape of each cluster's edges (their longest, the widest angle between their ends' normals,
//   how far their Phong curves bulge): with the eye, a bound on the direction error that
//   error-bounded refinement would find at their midpoints (uv_refine_bound.h), so that a cluster
//   fine enough for the bound skips refinement's per-edge tests.
//
// Clusters are runs of the mesh's own triangle order, not meshoptimizer's meshlets: meshlets
// reorder the triangles (and cap the vertices per meshlet at 255, a mesh shader's concern), so the
// buffer would no longer list triangles as the mesh does, and a daemon's buffer would differ from
// one made from the client's own copy of its mesh; keeping the order with meshlets would take a
// triangle list per cluster and a kept-triangle map per pose. Meshes are built and exported in
// coherent order (rings, grids, strips), where runs are as good; a mesh in scattered order gets
// short runs or wide cones and is culled triangle by triangle, as without clusters (the case
// meshlets would serve better). The bounds are computed in double and widened by margins, so that
// a rejected cluster holds only triangles the per-triangle test rejects too (see
// ClusterCuller); meshoptimizer's float bounds come without such margins.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "common/result.h"
#include "geometry/mesh.h"
#include "geometry/transform.h"
#include "geometry/view_pyramid.h"

namespace envmap {

// At most 64 triangles: about one cache line of cluster data per 3 KB of triangles and positions
// skipped, while a cluster still spans only a few degrees of a finely tessellated surface, so few
// clusters straddle the silhouette (where every triangle must be tested after all).
inline constexpr uint32_t kMaxClusterTriangles = 64;
// MeshCluster::cone_sine of a cluster without a cone: above 1, so no eye passes the cone tests.
inline constexpr float kNoCone = 2.0f;

struct MeshCluster {
  uint32_t first_triangle = 0;
  uint32_t triangle_count = 0;
  // A sphere holding every corner of the cluster's triangles, in object space (rounded outwards).
  glm::vec3 centre{0.0f};
  float radius = 0.0f;
  // Every face normal of the cluster lies within the half-angle theta of this unit axis;
  // cone_sine is sin(theta) plus a margin of about 0.1 degree (kConeMargin); kNoCone
  // when the normals spread too wide, or a triangle is too thin for its normal to be trusted: such
  // a cluster is never rejected for facing away.
  glm::vec3 cone_axis{0.0f};
  float cone_sine = kNoCone;
  // Over the edges (a, b) of the cluster's triangles, in object space, each rounded up: the longest
  // |b - a|; the widest angle between the ends' unit normals (radians); and the largest
  // |(b - a).n_a| + |(b - a).n_b|, which bounds how far the edge's Phong curve leaves its chord
  // (phong_tessellation.h: by alpha s (1 - s) times that at weight s).
  float edge_length = 0.0f;
  float normal_angle = 0.0f;
  float edge_lift = 0.0f;
};

class MeshClusters {
 public:
  static constexpr double kConeMargin = 2e-3;

  MeshClusters() = default;
  // Validates the mesh first (validate_mesh): the generator then skips checks that the mesh
  // passed here. Linear in the mesh; about 15 ms per million triangles on one core.
  static Result<MeshClusters> build(const Mesh& mesh);

  const std::vector<MeshCluster>& clusters() const { return clusters_; }
  // safe_normalize(normals[v]): bit for bit what the generator computes for an unmoved mesh.
  const std::vector<glm::vec3>& unit_normals() const { return unit_normals_; }
  // Whether these were built from a mesh of this shape. The generator refuses clusters that do not
  // match; it cannot tell a mesh edited in place since (the caller's contract: rebuild on change).
  bool matches(const Mesh& mesh) const {
    return mesh.vertex_count() == vertices_ && mesh.triangle_count() == triangles_;
  }
  size_t bytes() const {
    return clusters_.capacity() * sizeof(MeshCluster) + unit_normals_.capacity() * sizeof(glm::vec3);
  }

 private:
  std::vector<MeshCluster> clusters_;
  std::vector<glm::vec3> unit_normals_;
  size_t vertices_ = 0;
  size_t triangles_ = 0;
};

// The eye-dependent half, set up once per generate() call: the eye and the view's side planes
// taken into the mesh's object space (in double), so that clusters are tested where their bounds
// live, whatever the object transform.
//
// A cluster is rejected only when every point of its sphere is outside one side plane by a relative
// margin, or when every normal of its cone faces away from every point of its sphere by the cone's
// margin (and accepted without per-triangle back-face tests when every normal faces the eye by that
// margin): exact statements about the object-space triangles. The generator's per-triangle tests
// (in float, in world space) then reject each of those triangles too, except where float rounding of
// the transformed positions exceeds the margin: triangles thinner than about 1e-4 of their length
// are excluded from cones for that reason, and tests check bit-identical buffers on the built-in
// meshes under rotations, non-uniform scales and mirrors.
class ClusterCuller {
 public:
  ClusterCuller(const ObjectTransform& transform, glm::vec3 eye, const ViewPyramid* view, bool cull_backfaces);

  // Visit: test its triangles one by one. FacesEye: every triangle faces the eye (only the view
  // tests remain). OutsideView, FacesAway: drop it whole.
  enum class Verdict : uint8_t { Visit, FacesEye, OutsideView, FacesAway };
  Verdict test(const MeshCluster& cluster) const;

 private:
  struct Plane {
    double nx, ny, nz, offset, length;  // object-space normal (not unit), offset, |normal|
  };
  double ex_, ey_, ez_;  // the eye in object space
  double facing_sign_;   // -1 under a mirroring transform: world-space winding flips
  bool cull_;
  int planes_ = 0;
  Plane plane_[4]{};
};

}  // namespace envmap
