// Per-vertex reflection vectors in world space (docs/DESIGN.md §2) and box projection.
#pragma once

#include <cmath>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "geometry/vector_util.h"

namespace envmap {

// v = 2(n.l)n - l with l = (e - x)/|e - x|. n must be unit length and e != x (callers check both:
// the generator reports the offending vertex). The result is unit length up to rounding.
template <class T>
glm::vec<3, T> reflect_eye(const glm::vec<3, T>& x, const glm::vec<3, T>& n, const glm::vec<3, T>& eye) {
  const glm::vec<3, T> l = glm::normalize(eye - x);
  return T(2) * glm::dot(n, l) * n - l;
}

// The room box of parallax correction: a cube map captured at `centre` inside the box [min, max].
struct BoxProjection {
  glm::vec3 min{-1.0f};
  glm::vec3 max{1.0f};
  glm::vec3 centre{0.0f};
  friend bool operator==(const BoxProjection&, const BoxProjection&) = default;
};

// Box projection ("parallax-corrected" lookup): the direction from the capture centre to where the
// ray x + t*r (t > 0) leaves the box. For x outside the box, or r == 0, returns r unchanged: there is
// no exit point to correct towards.
template <class T>
glm::vec<3, T> box_project(const BoxProjection& box, const glm::vec<3, T>& x, const glm::vec<3, T>& r) {
  const glm::vec<3, T> lo(box.min), hi(box.max), c(box.centre);
  for (int i = 0; i < 3; ++i)
    if (!(x[i] >= lo[i] && x[i] <= hi[i])) return r;
  T t_exit = std::numeric_limits<T>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (r[i] > T(0))
      t_exit = std::fmin(t_exit, (hi[i] - x[i]) / r[i]);
    else if (r[i] < T(0))
      t_exit = std::fmin(t_exit, (lo[i] - x[i]) / r[i]);
  }
  if (!std::isfinite(t_exit)) return r;
  const glm::vec<3, T> d = x + t_exit * r - c;
  return glm::dot(d, d) > T(0) ? d : r;
}

// The direction a surface point samples the environment with: its reflection, box-projected when a
// box is given, normalised. The UV generator and the cubemap-vertex mode both use this one function,
// so the CPU-UV and native cube-map paths interpolate the same per-vertex vectors. n must be unit
// length. False when the direction does not exist (the eye on the point, non-finite input).
// Always inlined: it is the body of the generator's per-vertex loop, and a call there keeps the
// loop's iterations from overlapping (measured: 10 % of UV generation spent in the call).
template <class T>
[[gnu::always_inline]] inline bool lookup_direction(const glm::vec<3, T>& x, const glm::vec<3, T>& n,
                                                    const glm::vec<3, T>& eye, const BoxProjection* box,
                                                    glm::vec<3, T>& out) {
  glm::vec<3, T> l;
  if (!safe_normalize(eye - x, l)) return false;
  glm::vec<3, T> r = T(2) * glm::dot(n, l) * n - l;
  if (box) r = box_project(*box, x, r);
  return safe_normalize(r, out);
}

}  // namespace envmap
