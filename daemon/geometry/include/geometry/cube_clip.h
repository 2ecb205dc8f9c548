// Cube clipping (docs/DESIGN.md §2): splits a triangle whose reflection directions fall on different cube
// faces into convex pieces, each inside one face, by clipping the flat triangle of directions
// conv(d0, d1, d2) against the faces' cones.
//
// How the pieces stay exact:
//  - A face's cone is four half-spaces bounded by the planes through the origin x=±y, x=±z, y=±z.
//    Each half-space is closed on the side of the face that wins a tie (cube_face.h) and open on the
//    other, so the six cones partition direction space and the pieces tile the triangle with no gap
//    or overlap; a point on a boundary appears once in each face it belongs to, each with that
//    face's (s, t).
//  - Every piece vertex is one of three kinds, and each kind is computed by one canonical formula:
//      corner   a triangle corner, copied;
//      edge     where a plane crosses a triangle edge: t = d(a)/(d(a) - d(b)) with the edge's ends
//               (a, b) in a canonical order (lexicographic on their data, not on the triangle's
//               winding), so the triangle across the edge computes the same bits;
//      interior where two planes meet inside the triangle (a cube-corner direction): solved from the
//               same two canonical planes whichever face's piece asks, so all pieces of one triangle
//               share it exactly.
//  - A piece vertex carries the mesh position, normal and direction at the same barycentric
//    weights, not normalised: the projective q of a clip point must interpolate linearly.
//
// Precondition for well-conditioned results: the corner directions are unit length (the generator
// normalises them) and pairwise within 90 degrees (the generator subdivides wider triangles first),
// or all inside one face. Then the flat triangle keeps at least 1/sqrt(3) from the origin and every
// interpolated direction is sound. Directions of other lengths work too, but two nearly parallel
// corners of different lengths put the triangle's plane near the origin, where cube-corner points
// become ill-conditioned.
#pragma once

#include <array>
#include <cstdint>

#include <glm/vec3.hpp>

#include "geometry/cube_face.h"

namespace envmap {

template <class T>
struct ClipCorner {
  glm::vec<3, T> position;
  glm::vec<3, T> normal;
  glm::vec<3, T> direction;  // the lookup direction: the reflection or its box projection; non-zero
};

template <class T>
struct ClipPoint {
  glm::vec<3, T> position;
  glm::vec<3, T> normal;        // interpolated, not normalised
  glm::vec<3, T> direction;     // interpolated, not normalised
  glm::vec<3, T> bary;          // weights of the three corners
  int8_t corner = -1;           // 0..2 when the point is a corner of the triangle, else -1
  bool on_cube_corner = false;  // inside the triangle where three faces meet: direction snapped to the
                                // cube-corner line, so (s, t) is exactly the face's corner
};

// A convex polygon inside one face; fan-triangulate from point 0. Winding is the triangle's.
inline constexpr int kMaxPiecePoints = 9;  // a triangle cut by a face's four planes has at most 7

template <class T>
struct ClipPiece {
  CubeFace face = CubeFace::PosX;
  int count = 0;
  std::array<ClipPoint<T>, kMaxPiecePoints> points;
};

template <class T>
struct ClipResult {
  int piece_count = 0;
  std::array<ClipPiece<T>, 6> pieces;  // at most one per face
};

// Clips the triangle (corners in its own winding order) into per-face pieces. Pieces with fewer
// than three distinct points (a face touched only at an edge or a point) are dropped.
template <class T>
void clip_triangle(const std::array<ClipCorner<T>, 3>& corners, ClipResult<T>& out);

extern template void clip_triangle<float>(const std::array<ClipCorner<float>, 3>&, ClipResult<float>&);
extern template void clip_triangle<double>(const std::array<ClipCorner<double>, 3>&, ClipResult<double>&);

}  // namespace envmap
