// Cube-map faces, exactly as OpenGL defines them (ARB_texture_cube_map, §3.8.10):
//
//   major axis  face     sc    tc    ma
//   +x          0 (+X)   -rz   -ry   rx
//   -x          1 (-X)   +rz   -ry   rx
//   +y          2 (+Y)   +rx   +rz   ry
//   -y          3 (-Y)   +rx   -rz   ry
//   +z          4 (+Z)   +rx   -ry   rz
//   -z          5 (-Z)   -rx   -ry   rz
//
//   s = (sc/|ma| + 1)/2,  t = (tc/|ma| + 1)/2
//
// Tie rule (the one rule of the project; Mesa's rasterisers disagree, so we own it):
//   x wins over y and z, y wins over z.  |rx| >= |ry| && |rx| >= |rz|  -> an X face;
//   otherwise |ry| >= |rz| -> a Y face; otherwise a Z face.  The sign of the major component picks
//   + or -.  The cube clipper uses the same rule through its half-space tests (closed on the side of
//   the face that wins a tie, open on the other), so the six face regions partition every non-zero
//   direction exactly.
//
// Image convention: a face image's column i, row j (row 0 first in memory, the top of a PNG) covers
// s in [i/N, (i+1)/N), t in [j/N, (j+1)/N); its texel centre is ((i+0.5)/N, (j+0.5)/N). This is how
// glTexImage2D uploads rows, so a face image is a cube-map face as GL sees it.
#pragma once

#include <array>
#include <bitset>
#include <cmath>
#include <cstdint>
#include <string_view>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace envmap {

enum class CubeFace : uint8_t { PosX = 0, NegX = 1, PosY = 2, NegY = 3, PosZ = 4, NegZ = 5 };

inline constexpr int kCubeFaceCount = 6;
inline constexpr std::array<CubeFace, 6> kAllCubeFaces = {CubeFace::PosX, CubeFace::NegX, CubeFace::PosY,
                                                          CubeFace::NegY, CubeFace::PosZ, CubeFace::NegZ};

inline constexpr int face_index(CubeFace f) { return static_cast<int>(f); }

// A set of faces, bit face_index(f): which faces a camera changed, a view samples, an upload touches.
using FaceMask = std::bitset<kCubeFaceCount>;
inline constexpr int face_axis(CubeFace f) { return face_index(f) / 2; }  // 0 x, 1 y, 2 z
inline constexpr bool face_is_positive(CubeFace f) { return face_index(f) % 2 == 0; }

std::string_view face_name(CubeFace f);  // "+X", "-X", ...

// The face a direction falls on, by the tie rule above. r must be non-zero (asserted).
template <class T>
[[gnu::always_inline]] inline CubeFace select_face(const glm::vec<3, T>& r) {
  const T ax = std::abs(r.x), ay = std::abs(r.y), az = std::abs(r.z);
  if (ax >= ay && ax >= az) return r.x >= T(0) ? CubeFace::PosX : CubeFace::NegX;
  if (ay >= az) return r.y >= T(0) ? CubeFace::PosY : CubeFace::NegY;
  return r.z >= T(0) ? CubeFace::PosZ : CubeFace::NegZ;
}

// sc, tc and ma of the table for a given face (the face need not be r's own face: the clipper uses
// it for boundary points, whose r lies on the face's edge up to rounding).
template <class T>
[[gnu::always_inline]] inline glm::vec<3, T> face_sc_tc_ma(CubeFace f, const glm::vec<3, T>& r) {
  switch (f) {
    case CubeFace::PosX: return {-r.z, -r.y, r.x};
    case CubeFace::NegX: return {r.z, -r.y, r.x};
    case CubeFace::PosY: return {r.x, r.z, r.y};
    case CubeFace::NegY: return {r.x, -r.z, r.y};
    case CubeFace::PosZ: return {r.x, -r.y, r.z};
    case CubeFace::NegZ: return {-r.x, -r.y, r.z};
  }
  return {T(0), T(0), T(1)};
}

// (s, t) of direction r on face f, clamped to [0, 1]: points the clipper assigns to f lie in f's
// cone exactly, so anything outside [0, 1] is rounding. |ma| must be positive.
template <class T>
[[gnu::always_inline]] inline glm::vec<2, T> face_st(CubeFace f, const glm::vec<3, T>& r) {
  const glm::vec<3, T> c = face_sc_tc_ma(f, r);
  const T inv = T(1) / std::abs(c.z);
  const T s = (c.x * inv + T(1)) * T(0.5);
  const T t = (c.y * inv + T(1)) * T(0.5);
  // Comparisons rather than std::fmin/fmax, which compile to libm calls in the hot loop.
  auto clamp01 = [](T x) { return x < T(0) ? T(0) : (x > T(1) ? T(1) : x); };
  return {clamp01(s), clamp01(t)};
}

// |ma| of r for face f: the q of projective UVs.
template <class T>
[[gnu::always_inline]] inline T face_major(CubeFace f, const glm::vec<3, T>& r) {
  return std::abs(r[face_axis(f)]);
}

// The inverse of face_st: the direction (on the unit cube, |ma| = 1) that maps to (s, t) on f.
glm::vec3 face_direction(CubeFace f, glm::vec2 st);
glm::dvec3 face_direction(CubeFace f, glm::dvec2 st);

}  // namespace envmap
