// Shared checks for the cube clipper's tests and stress suite.
#pragma once

#include <array>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geometry/cube_clip.h"
#include "geometry/cube_face.h"

namespace envmap::test {

// (s, t) before the clamp of face_st: how far a point really is from its face's square.
inline glm::dvec2 raw_st(CubeFace f, const glm::dvec3& r) {
  const glm::dvec3 c = face_sc_tc_ma(f, r);
  return {(c.x / std::abs(c.z) + 1.0) * 0.5, (c.y / std::abs(c.z) + 1.0) * 0.5};
}

inline double area(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  return 0.5 * glm::length(glm::cross(b - a, c - a));
}

// Signed area of the piece in barycentric space, as a fraction of the triangle (fan from point 0).
template <class T>
double bary_area_fraction(const ClipPiece<T>& piece) {
  double twice = 0.0;
  const glm::dvec3 b0(piece.points[0].bary);
  for (int i = 1; i + 1 < piece.count; ++i) {
    const glm::dvec3 b1(piece.points[static_cast<size_t>(i)].bary), b2(piece.points[static_cast<size_t>(i + 1)].bary);
    // In the (w1, w2) chart the whole triangle has area 1/2.
    twice += (b1.y - b0.y) * (b2.z - b0.z) - (b2.y - b0.y) * (b1.z - b0.z);
  }
  return twice;  // twice the chart area = fraction of the triangle
}

// Area of the piece in position space from the points' own (float) positions.
template <class T>
double position_area(const ClipPiece<T>& piece) {
  double sum = 0.0;
  const glm::dvec3 p0(piece.points[0].position);
  for (int i = 1; i + 1 < piece.count; ++i)
    sum += area(p0, glm::dvec3(piece.points[static_cast<size_t>(i)].position),
                glm::dvec3(piece.points[static_cast<size_t>(i + 1)].position));
  return sum;
}

template <class T>
bool piece_is_finite(const ClipPiece<T>& piece) {
  for (int i = 0; i < piece.count; ++i) {
    const ClipPoint<T>& p = piece.points[static_cast<size_t>(i)];
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p.position[k]) || !std::isfinite(p.normal[k]) || !std::isfinite(p.direction[k]) ||
          !std::isfinite(p.bary[k]))
        return false;
  }
  return true;
}

// True when point `w` (barycentric) lies inside the convex piece, at least `margin` away from its edges.
template <class T>
bool strictly_inside(const ClipPiece<T>& piece, const glm::dvec3& w, double margin) {
  for (int i = 0; i < piece.count; ++i) {
    const glm::dvec3 a(piece.points[static_cast<size_t>(i)].bary);
    const glm::dvec3 b(piece.points[static_cast<size_t>((i + 1) % piece.count)].bary);
    const double cross = (b.y - a.y) * (w.z - a.z) - (b.z - a.z) * (w.y - a.y);
    const double len = std::hypot(b.y - a.y, b.z - a.z);
    if (!(cross > margin * len)) return false;
  }
  return true;
}

template <class T>
std::array<ClipCorner<T>, 3> corners_from(const std::array<glm::vec<3, T>, 3>& positions,
                                          const std::array<glm::vec<3, T>, 3>& directions) {
  std::array<ClipCorner<T>, 3> c;
  for (size_t i = 0; i < 3; ++i) c[i] = {positions[i], glm::vec<3, T>(T(0), T(0), T(1)), directions[i]};
  return c;
}

}  // namespace envmap::test
