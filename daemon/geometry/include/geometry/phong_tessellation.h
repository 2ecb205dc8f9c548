// Phong tessellation (Boubekeur and Alexa, "Phong Tessellation", SIGGRAPH Asia 2008): the smooth
// surface through a triangle mesh with per-vertex normals that error-bounded refinement samples
// (UvOptions::max_direction_error). A point with barycentric weights w over corners p_i with unit
// normals n_i is the flat point p = sum w_i p_i, projected onto each corner's tangent plane,
// pi_i(p) = p - ((p - p_i) . n_i) n_i, blended with the same weights and mixed with the flat point by
// the shape factor alpha: (1 - alpha) p + alpha sum w_i pi_i(p). Its normal is the interpolated one,
// normalised. The surface passes through the corners, and along an edge it depends on that edge's
// two ends alone, so the two triangles of an edge agree on it: refined edges stay shared.
//
// Chosen over PN triangles because it needs nothing beyond positions and normals and costs a few dot
// products per point. The shape factor is 1/2, not the paper's 3/4: along an edge of chord L on a
// curve of curvature k, the two projections lift the midpoint by k L^2 / 4 on average, and half of
// that is the curve's own sagitta, k L^2 / 8, so alpha = 1/2 follows the surface the mesh was sampled
// from to second order, where 3/4 overshoots it by half the sagitta (the paper chose 3/4 for looks on
// very coarse meshes). With 1/2, refined frames keep improving as the bound tightens, where 3/4
// stalls (how far each strays from a sphere, and the frames' PSNR: docs/accuracy.md, "The Phong
// shape factor"). Where normals disagree wildly the surface is still finite (every term is), only
// less smooth.
#pragma once

#include <utility>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "geometry/vector_util.h"

namespace envmap {

inline constexpr float kPhongShapeFactor = 0.5f;

struct SurfacePoint {
  glm::vec3 position;
  glm::vec3 normal;  // unit
};

// The point of the edge (a, b) at weight t of b. Callers that share the edge pass its ends in one
// canonical order, so both triangles of the edge compute the same bits. False when the interpolated
// normal vanishes (opposite normals at the ends).
inline bool phong_edge_point(const SurfacePoint& a, const SurfacePoint& b, float t, SurfacePoint& out) {
  const float s = 1.0f - t;
  const glm::vec3 p = s * a.position + t * b.position;
  const glm::vec3 pa = p - glm::dot(p - a.position, a.normal) * a.normal;
  const glm::vec3 pb = p - glm::dot(p - b.position, b.normal) * b.normal;
  out.position = (1.0f - kPhongShapeFactor) * p + kPhongShapeFactor * (s * pa + t * pb);
  return safe_normalize(s * a.normal + t * b.normal, out.normal);
}

// The point of triangle (c0, c1, c2) at weights w (summing to one).
inline bool phong_triangle_point(const SurfacePoint& c0, const SurfacePoint& c1, const SurfacePoint& c2,
                                 const glm::vec3& w, SurfacePoint& out) {
  const glm::vec3 p = w.x * c0.position + w.y * c1.position + w.z * c2.position;
  glm::vec3 blended(0.0f);
  for (const auto& [c, weight] : {std::pair{&c0, w.x}, std::pair{&c1, w.y}, std::pair{&c2, w.z}})
    blended += weight * (p - glm::dot(p - c->position, c->normal) * c->normal);
  out.position = (1.0f - kPhongShapeFactor) * p + kPhongShapeFactor * blended;
  return safe_normalize(w.x * c0.normal + w.y * c1.normal + w.z * c2.normal, out.normal);
}

}  // namespace envmap
