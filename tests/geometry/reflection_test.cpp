#include "geometry/reflection.h"

#include <random>

#include <gtest/gtest.h>

namespace envmap {
namespace {

double angle(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

TEST(Reflection, MirrorsTheEyeDirectionAboutTheNormal) {
  const glm::vec3 r = reflect_eye(glm::vec3(0), glm::vec3(0, 0, 1), glm::vec3(1, 0, 1));
  EXPECT_NEAR(r.x, -std::sqrt(0.5f), 1e-6f);
  EXPECT_NEAR(r.y, 0.0f, 1e-6f);
  EXPECT_NEAR(r.z, std::sqrt(0.5f), 1e-6f);
  // Head-on, the reflection points back at the eye.
  const glm::vec3 back = reflect_eye(glm::vec3(0), glm::vec3(0, 1, 0), glm::vec3(0, 5, 0));
  EXPECT_NEAR(back.y, 1.0f, 1e-6f);
}

TEST(Reflection, BoxProjectionAimsAtTheWallPoint) {
  const BoxProjection box{glm::vec3(-5), glm::vec3(5), glm::vec3(0)};
  // From (1, 0, 0) along +x the ray leaves at (5, 0, 0): seen from the centre, still +x.
  EXPECT_EQ(box_project(box, glm::vec3(1, 0, 0), glm::vec3(1, 0, 0)), glm::vec3(5, 0, 0));
  // From (0, 4, 0) along +x it leaves at (5, 4, 0).
  EXPECT_EQ(box_project(box, glm::vec3(0, 4, 0), glm::vec3(1, 0, 0)), glm::vec3(5, 4, 0));
  // Outside the box there is nothing to correct.
  EXPECT_EQ(box_project(box, glm::vec3(9, 0, 0), glm::vec3(1, 0, 0)), glm::vec3(1, 0, 0));
}

TEST(Reflection, LookupDirectionRefusesTheEyeOnThePoint) {
  glm::vec3 d;
  EXPECT_FALSE(lookup_direction(glm::vec3(1), glm::vec3(0, 0, 1), glm::vec3(1), nullptr, d));
  ASSERT_TRUE(lookup_direction(glm::vec3(0), glm::vec3(0, 0, 1), glm::vec3(0, 0, 1e-30f), nullptr, d));
  EXPECT_NEAR(d.z, 1.0f, 1e-6f);
}

// Float against double on the same float inputs, at scales from 1e-6 to 1e6, grazing eyes and eyes
// almost touching the surface: the float reflection stays within 1e-6 rad (0.0003 texel at 512).
TEST(Reflection, FloatAgreesWithDoubleAtEveryScale) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const float scale = std::pow(10.0f, 6.0f * u(rng));
    const glm::vec3 x = scale * glm::vec3(u(rng), u(rng), u(rng));
    glm::vec3 n;
    ASSERT_TRUE(safe_normalize(glm::vec3(u(rng), u(rng), u(rng)) + glm::vec3(0, 0, 0.01f), n));
    glm::vec3 t;
    ASSERT_TRUE(safe_normalize(glm::cross(n, glm::vec3(0.3f, 0.5f, 0.7f)), t));
    glm::vec3 eye;
    switch (i % 3) {
      case 0: eye = x + scale * 3.0f * glm::vec3(u(rng), u(rng), u(rng)); break;
      case 1: eye = x + scale * (t + 1e-5f * u(rng) * n); break;           // grazing
      default: eye = x + scale * (1e-4f * n + 1e-5f * u(rng) * t); break;  // almost touching
    }
    if (eye == x) continue;
    const glm::vec3 rf = reflect_eye(x, n, eye);
    const glm::dvec3 rd = reflect_eye(glm::dvec3(x), glm::dvec3(n), glm::dvec3(eye));
    ASSERT_TRUE(std::isfinite(rf.x) && std::isfinite(rf.y) && std::isfinite(rf.z));
    worst = std::max(worst, angle(glm::dvec3(rf), rd));
  }
  std::printf("worst float-vs-double reflection angle: %.3g rad\n", worst);
  EXPECT_LT(worst, 1e-6);
}

}  // namespace
}  // namespace envmap
