// validate_mesh: every class of bad input is caught, and the message names the first offender.
#include "geometry/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "geometry/mesh_builtin.h"

namespace envmap {
namespace {

// A tetrahedron: the smallest closed mesh.
Mesh tetrahedron() {
  Mesh m;
  m.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.normals = m.positions;
  m.indices = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
  return m;
}

// A mesh of n vertices and n - 2 triangles (a fan), all valid.
Mesh fan(size_t n) {
  Mesh m;
  for (size_t i = 0; i < n; ++i) {
    const float a = static_cast<float>(i);
    m.positions.emplace_back(std::cos(a), std::sin(a), 0.0f);
    m.normals.emplace_back(0.0f, 0.0f, 1.0f);
  }
  for (uint32_t i = 1; i + 1 < n; ++i) m.indices.insert(m.indices.end(), {0, i, i + 1});
  return m;
}

std::string message(const Mesh& m) {
  const Status s = validate_mesh(m);
  return s ? std::string("ok") : s.error().message;
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(ValidateMesh, AcceptsGoodMeshes) {
  EXPECT_EQ(message(tetrahedron()), "ok");
  EXPECT_EQ(message(Mesh{}), "ok");  // empty: nothing to draw, nothing wrong
  EXPECT_EQ(message(fan(1000)), "ok");
  // Normals need not be unit length.
  Mesh m = tetrahedron();
  m.normals[2] = {0.0f, 1e-9f, 0.0f};
  m.normals[3] = {1e9f, 0.0f, 0.0f};
  EXPECT_EQ(message(m), "ok");
}

TEST(ValidateMesh, AcceptsAMillionTriangles) {
  Result<Mesh> sphere = make_uv_sphere_with_triangles(1000000);
  ASSERT_TRUE(sphere);
  EXPECT_EQ(message(sphere.value()), "ok");
}

TEST(ValidateMesh, RejectsMismatchedArrays) {
  Mesh m = tetrahedron();
  m.normals.pop_back();
  EXPECT_EQ(message(m), "mesh: 4 positions but 3 normals");
  m = tetrahedron();
  m.normals.push_back({0, 0, 1});
  EXPECT_EQ(message(m), "mesh: 4 positions but 5 normals");
}

TEST(ValidateMesh, RejectsAnIndexCountThatIsNotAMultipleOfThree) {
  Mesh m = tetrahedron();
  m.indices.resize(7);
  EXPECT_EQ(message(m), "mesh: index count 7 is not a multiple of 3");
  m.indices.resize(13);
  EXPECT_EQ(message(m), "mesh: index count 13 is not a multiple of 3");
}

TEST(ValidateMesh, RejectsNonFinitePositions) {
  for (float bad : {kNaN, kInf, -kInf}) {
    for (int component = 0; component < 3; ++component) {
      Mesh m = tetrahedron();
      m.positions[3][component] = bad;
      EXPECT_EQ(message(m), "vertex 3: position is not finite");
    }
  }
}

TEST(ValidateMesh, RejectsBadNormals) {
  Mesh m = fan(20);
  m.normals[17] = {0.0f, 0.0f, 0.0f};
  EXPECT_EQ(message(m), "vertex 17: normal is zero");
  m.normals[17] = {-0.0f, 0.0f, -0.0f};
  EXPECT_EQ(message(m), "vertex 17: normal is zero");
  m.normals[17] = {0.0f, kNaN, 1.0f};
  EXPECT_EQ(message(m), "vertex 17: normal is not finite");
  m.normals[17] = {kInf, 0.0f, 0.0f};
  EXPECT_EQ(message(m), "vertex 17: normal is not finite");
  // Non-zero, but its squared length underflows float: normalising it would give Inf.
  m.normals[17] = {1e-20f, 0.0f, 0.0f};
  EXPECT_EQ(message(m), "vertex 17: normal is too short to normalise in float");
  m.normals[17] = {3e19f, 3e19f, 0.0f};
  EXPECT_EQ(message(m), "vertex 17: normal is too long to normalise in float");
}

TEST(ValidateMesh, NamesTheFirstOffendingVertex) {
  Mesh m = fan(50);
  m.normals[40] = glm::vec3(0.0f);
  m.positions[12].y = kNaN;
  m.normals[12] = glm::vec3(0.0f);
  EXPECT_EQ(message(m), "vertex 12: position is not finite");  // position before normal
  m.positions[12].y = 0.0f;
  EXPECT_EQ(message(m), "vertex 12: normal is zero");
}

TEST(ValidateMesh, RejectsIndicesOutOfRange) {
  Mesh m = fan(1000);
  m.indices[3 * 5 + 1] = 1234;
  EXPECT_EQ(message(m), "triangle 5: index 1234 out of range (mesh has 1000 vertices)");
  m.indices[3 * 5 + 1] = 1000;  // one past the end
  EXPECT_EQ(message(m), "triangle 5: index 1000 out of range (mesh has 1000 vertices)");
  m.indices[3 * 5 + 1] = 999;  // the last vertex is fine
  EXPECT_EQ(message(m), "ok");
  m.indices[3 * 900 + 2] = 0xffffffffu;
  m.indices[3 * 700] = 5000;
  EXPECT_EQ(message(m), "triangle 700: index 5000 out of range (mesh has 1000 vertices)");
}

TEST(ValidateMesh, RejectsIndicesIntoAnEmptyVertexArray) {
  Mesh m;
  m.indices = {0, 0, 0};
  EXPECT_EQ(message(m), "triangle 0: index 0 out of range (mesh has 0 vertices)");
}

TEST(ValidateMesh, ChecksArraysBeforeElements) {
  // A structural fault is reported before any element fault, whatever their positions.
  Mesh m = tetrahedron();
  m.positions[0].x = kNaN;
  m.indices.push_back(99);
  EXPECT_EQ(message(m), "mesh: index count 13 is not a multiple of 3");
}

}  // namespace
}  // namespace envmap
