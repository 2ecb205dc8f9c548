// ObjectTransform: the normal matrix is the inverse transpose, singular and non-finite models fail.
#include "geometry/transform.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/matrix.hpp>

namespace envmap {
namespace {

void ExpectMat3Near(const glm::mat3& actual, const glm::mat3& expected, float tolerance) {
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(actual[c][r], expected[c][r], tolerance) << "column " << c << " row " << r;
}

std::string message(const glm::mat4& model) {
  Result<ObjectTransform> t = ObjectTransform::from_model(model);
  return t ? std::string("ok") : t.error().message;
}

TEST(ObjectTransform, DefaultIsIdentity) {
  const ObjectTransform t;
  EXPECT_TRUE(t.is_identity());
  EXPECT_EQ(t.model(), glm::mat4(1.0f));
  EXPECT_EQ(t.normal_matrix(), glm::mat3(1.0f));
}

TEST(ObjectTransform, IdentityModelIsFlaggedExactly) {
  Result<ObjectTransform> identity = ObjectTransform::from_model(glm::mat4(1.0f));
  ASSERT_TRUE(identity);
  EXPECT_TRUE(identity->is_identity());
  EXPECT_EQ(identity->normal_matrix(), glm::mat3(1.0f));

  glm::mat4 almost(1.0f);
  almost[2][2] = std::nextafter(1.0f, 2.0f);
  Result<ObjectTransform> near_identity = ObjectTransform::from_model(almost);
  ASSERT_TRUE(near_identity);
  EXPECT_FALSE(near_identity->is_identity());

  // A translation changes positions, so it is not the identity, but normals stay put.
  Result<ObjectTransform> moved = ObjectTransform::from_model(glm::translate(glm::mat4(1.0f), {1.0f, -2.0f, 3.0f}));
  ASSERT_TRUE(moved);
  EXPECT_FALSE(moved->is_identity());
  EXPECT_EQ(moved->normal_matrix(), glm::mat3(1.0f));
  EXPECT_EQ(moved->model()[3], glm::vec4(1.0f, -2.0f, 3.0f, 1.0f));
}

TEST(ObjectTransform, NonUniformScaleInvertsTheScale) {
  Result<ObjectTransform> t = ObjectTransform::from_model(glm::scale(glm::mat4(1.0f), {2.0f, 4.0f, 0.5f}));
  ASSERT_TRUE(t);
  ExpectMat3Near(t->normal_matrix(), glm::mat3(glm::vec3(0.5f, 0, 0), glm::vec3(0, 0.25f, 0), glm::vec3(0, 0, 2.0f)),
                 1e-7f);
  // The normal of the plane x + y = 0 under that scale: the plane becomes x/2 + y/4 = 0.
  const glm::vec3 n = glm::normalize(t->normal_matrix() * glm::vec3(1, 1, 0));
  const glm::vec3 expected = glm::normalize(glm::vec3(0.5f, 0.25f, 0.0f));
  EXPECT_NEAR(glm::length(n - expected), 0.0f, 1e-6f);
}

TEST(ObjectTransform, NormalsStayPerpendicularToTransformedTangents) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int trial = 0; trial < 200; ++trial) {
    glm::mat4 model(1.0f);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) model[c][r] = u(rng) * 3.0f;
    model[3] = glm::vec4(u(rng), u(rng), u(rng), 1.0f);
    Result<ObjectTransform> t = ObjectTransform::from_model(model);
    if (!t) continue;  // a rare random near-singular draw
    const glm::dmat3 linear{glm::mat3(model)};
    const glm::mat3 expected(glm::transpose(glm::inverse(linear)));
    float largest = 1.0f;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) largest = std::max(largest, std::abs(expected[c][r]));
    ExpectMat3Near(t->normal_matrix(), expected, 1e-6f * largest);
    const glm::vec3 n = glm::normalize(glm::vec3(u(rng), u(rng), u(rng)));
    const glm::vec3 tangent = glm::normalize(glm::cross(n, glm::vec3(u(rng), u(rng), u(rng))));
    const glm::dvec3 moved_tangent = linear * glm::dvec3(tangent);
    const glm::dvec3 moved_normal(t->normal_matrix() * n);
    EXPECT_NEAR(glm::dot(glm::normalize(moved_tangent), glm::normalize(moved_normal)), 0.0, 1e-4) << "trial " << trial;
  }
}

TEST(ObjectTransform, SmallButWellShapedScalesPass) {
  // The singularity test is relative to the scale: a tiny object is fine, a flattened one is not.
  Result<ObjectTransform> tiny = ObjectTransform::from_model(glm::scale(glm::mat4(1.0f), glm::vec3(1e-5f)));
  ASSERT_TRUE(tiny) << tiny.error().message;
  EXPECT_NEAR(tiny->normal_matrix()[1][1], 1e5f, 1.0f);
  Result<ObjectTransform> rotated = ObjectTransform::from_model(glm::rotate(glm::mat4(1.0f), 1.0f, {1.0f, 2.0f, 3.0f}));
  ASSERT_TRUE(rotated);
  ExpectMat3Near(rotated->normal_matrix(), glm::mat3(rotated->model()), 1e-6f);  // rotations are their own
}

TEST(ObjectTransform, RejectsSingularMatrices) {
  const std::string singular = "model matrix: the 3x3 part is singular or nearly so";
  EXPECT_EQ(message(glm::scale(glm::mat4(1.0f), {1.0f, 1.0f, 0.0f})).substr(0, singular.size()), singular);
  EXPECT_EQ(message(glm::mat4(0.0f)).substr(0, singular.size()), singular);
  // Two columns almost parallel: det / scale is 1e-8.
  glm::mat4 sheared(1.0f);
  sheared[1] = glm::vec4(1.0f, 1e-8f, 0.0f, 0.0f);
  EXPECT_EQ(message(sheared).substr(0, singular.size()), singular);
  // A projection-style flattening onto a plane.
  glm::mat4 flatten(1.0f);
  flatten[2] = glm::vec4(1.0f, 1.0f, 0.0f, 0.0f);
  EXPECT_EQ(message(flatten).substr(0, singular.size()), singular);
  EXPECT_EQ(message(glm::scale(glm::mat4(1.0f), {1.0f, 1.0f, 0.0f})),
            "model matrix: the 3x3 part is singular or nearly so (|det| / product of column lengths = 0), so no normal "
            "matrix exists");
}

TEST(ObjectTransform, RejectsAScaleWhoseInverseOverflowsFloat) {
  EXPECT_EQ(message(glm::scale(glm::mat4(1.0f), glm::vec3(1e-39f))),
            "model matrix: the 3x3 part is too small in scale: its inverse overflows float");
}

TEST(ObjectTransform, RejectsNonFiniteEntries) {
  glm::mat4 m(1.0f);
  m[3][1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(message(m), "model matrix: entry (column 3, row 1) is not finite");
  m = glm::mat4(1.0f);
  m[0][2] = -std::numeric_limits<float>::infinity();
  EXPECT_EQ(message(m), "model matrix: entry (column 0, row 2) is not finite");
}

}  // namespace
}  // namespace envmap
