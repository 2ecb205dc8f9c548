#include "geometry/cube_face.h"

namespace envmap {

std::string_view face_name(CubeFace f) {
  static constexpr std::array<std::string_view, 6> kNames = {"+X", "-X", "+Y", "-Y", "+Z", "-Z"};
  return kNames[static_cast<size_t>(face_index(f))];
}

namespace {

// Inverts the table: sc = 2s - 1, tc = 2t - 1, |ma| = 1, then places sc, tc and ma on their axes.
template <class T>
glm::vec<3, T> direction_of(CubeFace f, glm::vec<2, T> st) {
  const T sc = T(2) * st.x - T(1);
  const T tc = T(2) * st.y - T(1);
  switch (f) {
    case CubeFace::PosX: return {T(1), -tc, -sc};
    case CubeFace::NegX: return {T(-1), -tc, sc};
    case CubeFace::PosY: return {sc, T(1), tc};
    case CubeFace::NegY: return {sc, T(-1), -tc};
    case CubeFace::PosZ: return {sc, -tc, T(1)};
    case CubeFace::NegZ: return {-sc, -tc, T(-1)};
  }
  return {T(0), T(0), T(1)};
}

}  // namespace

glm::vec3 face_direction(CubeFace f, glm::vec2 st) { return direction_of(f, st); }
glm::dvec3 face_direction(CubeFace f, glm::dvec2 st) { return direction_of(f, st); }

}  // namespace envmap
