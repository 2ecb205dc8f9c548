#include "geometry/view_pyramid.h"

#include <limits>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <gtest/gtest.h>

namespace envmap {
namespace {

// A point at NDC (x, y) of the pose's perspective at depth `depth` along the view axis.
glm::vec3 point_at_ndc(const Pose& p, float x, float y, float depth) {
  const glm::vec3 f = glm::normalize(p.target - p.eye);
  const glm::vec3 r = glm::normalize(glm::cross(f, p.up));
  const glm::vec3 u = glm::cross(r, f);
  const float ty = std::tan(glm::radians(p.vfov_deg * 0.5f));
  const float tx = ty * static_cast<float>(p.width) / static_cast<float>(p.height);
  return p.eye + depth * (f + x * tx * r + y * ty * u);
}

TEST(ViewPyramid, SeesWhatThePerspectiveSees) {
  Pose p;
  p.width = 640;
  p.height = 360;
  const std::optional<ViewPyramid> v = view_pyramid(p, 0.0f);
  ASSERT_TRUE(v);
  ASSERT_TRUE(validate_view_pyramid(*v));
  for (float x : {-0.99f, 0.0f, 0.99f})
    for (float y : {-0.99f, 0.0f, 0.99f})
      EXPECT_EQ(outside_planes(*v, point_at_ndc(p, x, y, 2.0f)), 0) << x << "," << y;
  EXPECT_EQ(outside_planes(*v, point_at_ndc(p, -1.05f, 0.0f, 2.0f)), 1);  // left
  EXPECT_EQ(outside_planes(*v, point_at_ndc(p, 1.05f, 0.0f, 2.0f)), 2);   // right
  EXPECT_EQ(outside_planes(*v, point_at_ndc(p, 0.0f, -1.05f, 2.0f)), 4);  // bottom
  EXPECT_EQ(outside_planes(*v, point_at_ndc(p, 0.0f, 1.05f, 2.0f)), 8);   // top
  // Behind the eye everything is outside some plane.
  EXPECT_NE(outside_planes(*v, point_at_ndc(p, 0.0f, 0.0f, -1.0f)), 0);
}

TEST(ViewPyramid, WidenedPyramidContainsViewsTurnedByLessThanTheMargin) {
  const Pose p;
  const ViewPyramid wide = *view_pyramid(p, 10.0f);
  const ViewPyramid tight = *view_pyramid(p, 0.0f);
  EXPECT_TRUE(contains(wide, tight));
  EXPECT_FALSE(contains(tight, wide));
  auto turned = [&](float deg) {
    Pose q = p;
    const glm::mat4 rot = glm::rotate(glm::mat4(1.0f), glm::radians(deg), glm::vec3(0, 1, 0));
    q.target = p.eye + glm::vec3(rot * glm::vec4(p.target - p.eye, 0.0f));
    return *view_pyramid(q, 0.0f);
  };
  EXPECT_TRUE(contains(wide, turned(8.0f)));
  EXPECT_TRUE(contains(wide, turned(-8.0f)));
  EXPECT_FALSE(contains(wide, turned(12.0f)));
  Pose moved = p;
  moved.eye += glm::vec3(0.01f, 0, 0);
  EXPECT_FALSE(contains(wide, *view_pyramid(moved, 0.0f)));  // another apex
}

TEST(ViewPyramid, NearlyHalfSpaceViewsAreNotCulled) {
  Pose p;
  p.vfov_deg = 179.0f;
  EXPECT_FALSE(view_pyramid(p, 0.0f));
  p.vfov_deg = 90.0f;
  p.width = 8000;
  p.height = 100;  // the horizontal half-angle is nearly 90 degrees
  EXPECT_FALSE(view_pyramid(p, 0.0f));
  p = Pose{};
  EXPECT_FALSE(view_pyramid(p, 70.0f));
}

TEST(ViewPyramid, ValidationRejectsBrokenPyramids) {
  ViewPyramid v = *view_pyramid(Pose{}, 0.0f);
  ViewPyramid bad = v;
  bad.inward[2] *= 2.0f;
  EXPECT_FALSE(validate_view_pyramid(bad));
  bad = v;
  bad.apex.x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(validate_view_pyramid(bad));
  bad = v;
  bad.inward[0] = -bad.inward[0];  // left and right both facing right: an empty cone
  EXPECT_FALSE(validate_view_pyramid(bad));
}

}  // namespace
}  // namespace envmap
