#include "uv_refine_bound.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include "geometry/phong_tessellation.h"

namespace envmap::uv_detail {
namespace {

// Far above the float rounding of refinement's decision (unit vectors, an atan2 of their cross and
// dot products: errors of a few 1e-7 radians).
constexpr double kAbsoluteMargin = 1e-5;
// Per unit of the scene's extent over the eye's distance: a float position's rounding, as it moves
// the view direction.
constexpr double kRelativeMargin = 1e-6;
// Edges whose ends' normals differ by more than this (radians) never pass: the bound's tangent terms
// grow without limit towards opposite normals, and such a mesh needs refinement anyway.
constexpr double kWidestNormalAngle = 1.0;

}  // namespace

ClusterRefineBound::ClusterRefineBound(const ObjectTransform& transform, glm::vec3 eye, float bound_radians, bool box)
    : eye_(eye), eye_length_(glm::length(glm::dvec3(eye))), bound_(box ? -1.0 : static_cast<double>(bound_radians)) {
  if (transform.is_identity()) return;
  const glm::dmat4 model(transform.model());
  linear_ = glm::dmat3(model);
  translation_ = glm::dvec3(model[3]);
  // Eigenvalues of A^T A lie in Gershgorin's discs; their square roots are A's singular values.
  const glm::dmat3 m = glm::transpose(linear_) * linear_;
  double hi = 0.0, lo = INFINITY;
  for (int i = 0; i < 3; ++i) {
    double off = 0.0;
    for (int j = 0; j < 3; ++j)
      if (j != i) off += std::fabs(m[j][i]);
    hi = std::max(hi, m[i][i] + off);
    lo = std::min(lo, m[i][i] - off);
  }
  // Relative slack for the rounding of the products above.
  hi *= 1.0 + 1e-12;
  lo *= 1.0 - 1e-12;
  if (!(lo > 0.0) || !std::isfinite(hi)) {
    kappa_ = 0.0;
    return;
  }
  sigma_max_ = std::sqrt(hi);
  kappa_ = sigma_max_ / std::sqrt(lo);
}

bool ClusterRefineBound::within(const MeshCluster& c) const {
  if (!(bound_ > 0.0) || !(kappa_ > 0.0)) return false;
  const double theta = kappa_ * double{c.normal_angle};
  if (!(theta <= kWidestNormalAngle)) return false;
  const double length = sigma_max_ * double{c.edge_length};
  const double lift = double{kPhongShapeFactor} * sigma_max_ * double{c.edge_lift};  // >= |B|
  const glm::dvec3 centre = linear_ * glm::dvec3(c.centre) + translation_;
  const double radius = sigma_max_ * double{c.radius};
  const double reach = glm::length(eye_ - centre);
  const double distance = reach - radius - lift / 4.0;  // R: from the eye to any edge's Phong curve
  if (!(distance > 0.0)) return false;
  // The trigonometric terms by polynomial bounds (cos x >= 1 - x^2 / 2, sin x <= x), which for
  // theta <= 1 cost a few per mille of the bound and no library calls: tan(theta / 2) <= h / c2 and
  // sin(theta) sin^2(theta / 2) / cos^4(theta / 2) <= theta h^2 / c2^4, with h = theta / 2 and
  // c2 = 1 - h^2 / 2 <= cos(theta / 2). n(s) runs along a great circle at the rate
  // w = sin(theta) / |y|^2, so n'' = w' t - w^2 n.
  const double h = theta / 2.0, c2 = 1.0 - h * h / 2.0, c4 = (c2 * c2) * (c2 * c2);
  const double n1 = 2.0 * h / c2;
  const double n2 = n1 * n1 + 4.0 * theta * h * h / c4;
  const double v = length + lift;
  const double l1 = v / distance, l2 = 4.0 * lift / distance + 3.0 * v * v / (distance * distance);
  const double k = 4.0 * n2 + 3.0 * l2 + 8.0 * n1 * l1 + 4.0 * n1 * n1;
  const double chord = k / 8.0;
  // asin is convex on [0, 1]: asin(x) <= x asin(1/2) / (1/2) = x pi / 3 for x <= 1/2.
  if (!(chord <= 0.5)) return false;
  const double error = chord * (std::numbers::pi / 3.0);
  // |centre| <= |eye| + reach: the scene's extent, for the rounding of float positions.
  const double margin = kAbsoluteMargin + kRelativeMargin * (2.0 * eye_length_ + reach + radius) / distance;
  return error + margin <= bound_;
}

}  // namespace envmap::uv_detail
