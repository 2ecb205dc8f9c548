#include "geometry/cube_face.h"

#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

namespace envmap {
namespace {

TEST(CubeFace, MajorAxisPicksTheFace) {
  EXPECT_EQ(select_face(glm::vec3(2, 1, -1)), CubeFace::PosX);
  EXPECT_EQ(select_face(glm::vec3(-2, 1, -1)), CubeFace::NegX);
  EXPECT_EQ(select_face(glm::vec3(0.1f, 3, -1)), CubeFace::PosY);
  EXPECT_EQ(select_face(glm::vec3(0.1f, -3, -1)), CubeFace::NegY);
  EXPECT_EQ(select_face(glm::vec3(0.1f, 0.2f, 5)), CubeFace::PosZ);
  EXPECT_EQ(select_face(glm::vec3(0.1f, 0.2f, -5)), CubeFace::NegZ);
}

TEST(CubeFace, TieRuleIsXThenYThenZ) {
  EXPECT_EQ(select_face(glm::vec3(1, 1, 0)), CubeFace::PosX);
  EXPECT_EQ(select_face(glm::vec3(-1, 1, 0)), CubeFace::NegX);
  EXPECT_EQ(select_face(glm::vec3(1, 1, 1)), CubeFace::PosX);
  EXPECT_EQ(select_face(glm::vec3(-1, -1, -1)), CubeFace::NegX);
  EXPECT_EQ(select_face(glm::vec3(0, 1, 1)), CubeFace::PosY);
  EXPECT_EQ(select_face(glm::vec3(0, -1, 1)), CubeFace::NegY);
  EXPECT_EQ(select_face(glm::vec3(0.5f, 1, -1)), CubeFace::PosY);
}

// The table of docs/DESIGN.md, spot-checked at the centre and the corners of each face.
TEST(CubeFace, StFollowsTheOpenGlTable) {
  auto st = [](CubeFace f, glm::vec3 r) { return face_st(f, r); };
  EXPECT_EQ(st(CubeFace::PosX, {1, 0, 0}), glm::vec2(0.5f, 0.5f));
  // +X: sc = -rz, tc = -ry.
  EXPECT_EQ(st(CubeFace::PosX, {1, 1, 1}), glm::vec2(0.0f, 0.0f));
  EXPECT_EQ(st(CubeFace::PosX, {1, -1, -1}), glm::vec2(1.0f, 1.0f));
  // -X: sc = +rz, tc = -ry.
  EXPECT_EQ(st(CubeFace::NegX, {-1, 1, 1}), glm::vec2(1.0f, 0.0f));
  // +Y: sc = +rx, tc = +rz.
  EXPECT_EQ(st(CubeFace::PosY, {1, 1, 1}), glm::vec2(1.0f, 1.0f));
  // -Y: sc = +rx, tc = -rz.
  EXPECT_EQ(st(CubeFace::NegY, {1, -1, 1}), glm::vec2(1.0f, 0.0f));
  // +Z: sc = +rx, tc = -ry.
  EXPECT_EQ(st(CubeFace::PosZ, {1, 1, 1}), glm::vec2(1.0f, 0.0f));
  // -Z: sc = -rx, tc = -ry.
  EXPECT_EQ(st(CubeFace::NegZ, {1, 1, -1}), glm::vec2(0.0f, 0.0f));
}

TEST(CubeFace, DirectionInvertsSt) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (CubeFace f : kAllCubeFaces)
    for (int i = 0; i < 1000; ++i) {
      const glm::dvec2 st(u(rng), u(rng));
      const glm::dvec3 d = face_direction(f, st);
      EXPECT_EQ(select_face(d * 1.0000001), f) << face_name(f);
      const glm::dvec2 back = face_st(f, d);
      EXPECT_NEAR(back.x, st.x, 1e-12);
      EXPECT_NEAR(back.y, st.y, 1e-12);
      EXPECT_EQ(face_major(f, d), 1.0);
    }
}

TEST(CubeFace, StIsScaleInvariantAndClamped) {
  const glm::vec3 r(0.3f, -0.2f, 0.9f);
  EXPECT_EQ(face_st(CubeFace::PosZ, r), face_st(CubeFace::PosZ, r * 1000.0f));
  // Asked for a face the direction is (slightly) outside of, the result stays on the face's square.
  const glm::vec2 st = face_st(CubeFace::PosX, glm::vec3(1.0f, 1.001f, 0.0f));
  EXPECT_GE(st.y, 0.0f);
  EXPECT_LE(st.y, 1.0f);
}

TEST(CubeFace, Names) {
  EXPECT_EQ(face_name(CubeFace::PosX), "+X");
  EXPECT_EQ(face_name(CubeFace::NegZ), "-Z");
}

}  // namespace
}  // namespace envmap
