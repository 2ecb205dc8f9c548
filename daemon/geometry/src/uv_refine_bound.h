// Internal to the UV generator: a conservative bound on what error-bounded refinement
// (UvOptions::max_direction_error, uv_refine.h) would find at the edges of a mesh cluster, so that
// clusters fine enough for the bound skip its per-edge tests, and a mesh whose kept clusters all do
// skips refinement altogether (the generator's own passes, with clusters, make the same buffer).
//
// Refinement splits a mesh edge (a, b) when the angle between normalise(d_a + d_b) and d(1/2)
// exceeds the bound, where d(s) = 2 (n.l) n - l is the lookup direction along the edge's Phong
// curve x(s) (phong_tessellation.h), with n(s) = normalise((1 - s) n_a + s n_b) and
// l(s) = normalise(eye - x(s)). For a curve d(s) with |d''| <= K on [0, 1],
// |(d(0) + d(1)) / 2 - d(1/2)| <= K / 8, so the angle is at most asin(K / 8). From
// d'' = 2 ((n.l)'' n + 2 (n.l)' n' + (n.l) n'') - l'' with unit n and l:
//   |d''| <= 4 |n''| + 3 |l''| + 8 |n'| |l'| + 4 |n'|^2.
// The normals' chord y = (1 - s) n_a + s n_b, for an angle theta between the ends, has
// |y|^2 = 1 - 2 s (1 - s) (1 - cos theta) >= cos^2(theta / 2), and n = y / |y| runs along a great
// circle at the rate w = sin(theta) / |y|^2, so |n'| = w <= 2 tan(theta / 2) and
// |n''| = |w' t - w^2 n| <= w^2 + 4 sin(theta) sin^2(theta / 2) / cos^4(theta / 2). For
// u = y / |y| in general: |u'| <= |y'| / |y| and |u''| <= 2 |y''| / |y| + 3 |y'|^2 / |y|^2. The Phong
// curve is x(s) = a + s D + s (1 - s) B with D = b - a and B = alpha ((D.n_b) n_b - (D.n_a) n_a), so
// with V = |D| + |B| and R the least distance from the eye to the curve, |l'| <= V / R and
// |l''| <= 4 |B| / R + 3 V^2 / R^2. A cluster supplies the largest |D|, theta and
// |D.n_a| + |D.n_b| over its edges (MeshCluster), and its bounding sphere gives R (the curve stays
// within |B| / 4 of the chord, the chord within the sphere). An object transform with linear part A
// scales lengths by at most sigma_max(A), the lift |D.n| by at most sigma_max as well (normals go by
// A's inverse transpose), and angles between normals by at most sigma_max / sigma_min; both come
// from Gershgorin bounds on the eigenvalues of A^T A, exact for rotations and axis scales.
//
// The bound holds for exact arithmetic; refinement decides in float. A cluster passes only when the
// bound plus a margin far above float rounding (1e-5 radians, and 1e-6 of the scene's extent over
// R) is within the refinement bound (the trigonometric terms by polynomial upper bounds, asin(x) by
// x pi / 3 below 1/2: cheap enough to test every cluster per pose), so that every float decision at its edges is "no split".
// Box projection bends directions in ways this bound does not cover: there no cluster passes.
#pragma once

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "geometry/mesh_clusters.h"
#include "geometry/transform.h"

namespace envmap::uv_detail {

class ClusterRefineBound {
 public:
  // bound_radians: the refinement bound as refinement computes it (float). `box` on: no cluster passes.
  ClusterRefineBound(const ObjectTransform& transform, glm::vec3 eye, float bound_radians, bool box);
  // True when no edge of the cluster's triangles splits at the top level of refinement: the
  // triangles go into the refined mesh whole.
  bool within(const MeshCluster& cluster) const;

 private:
  glm::dmat3 linear_{1.0};
  glm::dvec3 translation_{0.0};
  glm::dvec3 eye_{0.0};
  double eye_length_ = 0.0;
  double sigma_max_ = 1.0;  // length scale bound
  double kappa_ = 1.0;      // angle scale bound between normals; 0 = never passes
  double bound_ = 0.0;
};

}  // namespace envmap::uv_detail
