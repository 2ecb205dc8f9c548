// The UV generator's threads and its view-frustum culling: neither may change what a buffer holds
// beyond what it documents.
#include <cstring>
#include <limits>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/mesh_builtin.h"
#include "geometry/uv_generator.h"
#include "geometry/view_pyramid.h"
#include "uv_checks.h"
#include "uv_identical.h"

namespace envmap {
namespace {

const glm::vec3 kEye(0.6f, 1.2f, 3.2f);

void expect_identical(const UvBuffer& a, const UvBuffer& b, const std::string& what) {
  EXPECT_EQ(test::difference(a, b), "") << what;
}

// A pose close to the sphere, looking past its side: much of it is outside the view.
Pose close_up() {
  Pose p;
  p.eye = glm::vec3(0.3f, 0.4f, 1.6f);
  p.target = glm::vec3(0.6f, 0.1f, 0.0f);
  p.vfov_deg = 40.0f;
  return p;
}

TEST(UvGeneratorThreads, EveryThreadCountGivesTheSameBuffer) {
  // Large enough to be split into many tasks; a torus and a transform for irregular task borders.
  const Mesh sphere = make_uv_sphere_with_triangles(200000).value();
  const Mesh torus = make_torus({.major_segments = 300, .minor_segments = 200}).value();
  const ObjectTransform moved =
      ObjectTransform::from_model(glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(0.1f, -0.2f, 0.05f)), 0.4f,
                                              glm::normalize(glm::vec3(1, 2, 3))))
          .value();
  struct Case {
    const char* name;
    const Mesh* mesh;
    ObjectTransform transform;
    UvOptions options;
  };
  UvOptions culled;
  culled.cull_backfaces = true;
  UvOptions boxed;
  boxed.box_projection = BoxProjection{glm::vec3(-4), glm::vec3(4), glm::vec3(0.2f, 0.1f, 0.0f)};
  UvOptions refined = culled;  // error-bounded refinement before the passes (uv_refine.h)
  refined.max_direction_error = 0.25f;
  UvOptions viewed = culled;
  viewed.view_culling = view_pyramid(close_up(), 0.0f);
  const std::vector<Case> cases = {{"sphere", &sphere, {}, {}},
                                   {"sphere culled", &sphere, {}, culled},
                                   {"sphere boxed", &sphere, moved, boxed},
                                   {"torus moved", &torus, moved, culled},
                                   {"torus moved and refined", &torus, moved, refined},
                                   {"sphere view-culled", &sphere, {}, viewed}};
  UvGenerator one(1), two(2), three(3);
  ASSERT_EQ(two.threads(), 2u);
  for (const Case& c : cases) {
    const glm::vec3 eye = c.options.view_culling ? close_up().eye : kEye;
    UvBuffer a, b, d;
    ASSERT_TRUE(one.generate(*c.mesh, c.transform, eye, c.options, a)) << c.name;
    ASSERT_TRUE(two.generate(*c.mesh, c.transform, eye, c.options, b)) << c.name;
    ASSERT_TRUE(three.generate(*c.mesh, c.transform, eye, c.options, d)) << c.name;
    EXPECT_EQ(test::buffer_problem(a), "") << c.name;
    expect_identical(a, b, std::string(c.name) + ", 2 threads");
    expect_identical(a, d, std::string(c.name) + ", 3 threads");
  }
}

TEST(UvGeneratorThreads, TheFirstBadElementIsReportedWhicheverTaskFindsIt) {
  Mesh m = make_uv_sphere_with_triangles(200000).value();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const size_t last = m.vertex_count() - 1;
  m.normals[last].x = nan;
  m.normals[1000].y = nan;
  UvGenerator g(3);
  UvBuffer b;
  Status s = g.generate(m, {}, kEye, {}, b);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("vertex 1000: normal is not finite"), std::string::npos) << s.error().message;
  EXPECT_TRUE(b.vertices.empty() && b.indices.empty());

  m = make_uv_sphere_with_triangles(200000).value();
  m.indices[m.indices.size() - 1] = 99999999;
  m.indices[3 * 5000 + 1] = 88888888;
  s = g.generate(m, {}, kEye, {}, b);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("triangle 5000: index 88888888"), std::string::npos) << s.error().message;
}

TEST(UvGeneratorViewCulling, DropsExactlyTheTrianglesOutsideOnePlane) {
  const Mesh m = make_uv_sphere_with_triangles(20000).value();
  const Pose pose = close_up();
  UvOptions o;
  o.view_culling = view_pyramid(pose, 0.0f);
  ASSERT_TRUE(o.view_culling);
  UvGenerator g;
  UvBuffer culled, all;
  ASSERT_TRUE(g.generate(m, {}, pose.eye, o, culled));
  ASSERT_TRUE(g.generate(m, {}, pose.eye, {}, all));
  uint64_t outside = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    uint8_t code = 0xf;
    for (int k = 0; k < 3; ++k) code &= outside_planes(*o.view_culling, m.positions[m.indices[3 * t + k]]);
    outside += code != 0 ? 1 : 0;
  }
  EXPECT_EQ(culled.stats.outside_view, outside);
  EXPECT_GT(outside, m.triangle_count() / 4) << "the close-up should leave much of the sphere outside";
  EXPECT_LT(culled.stats.triangles_out, all.stats.triangles_out);
  EXPECT_EQ(test::buffer_problem(culled), "");
  // Culling composes with back-face culling: the view first, then the back faces of the rest.
  o.cull_backfaces = true;
  UvBuffer both;
  ASSERT_TRUE(g.generate(m, {}, pose.eye, o, both));
  EXPECT_EQ(both.stats.outside_view, outside);
  EXPECT_GT(both.stats.culled, 0u);
  EXPECT_LT(both.stats.triangles_out, culled.stats.triangles_out);
}

TEST(UvGeneratorFastPath, OffClipsEveryTriangleIntoTheSameBuffer) {
  const Mesh m = make_uv_sphere_with_triangles(20000).value();
  UvGenerator g;
  UvBuffer fast, slow;
  UvOptions o;
  o.cull_backfaces = true;
  ASSERT_TRUE(g.generate(m, {}, kEye, o, fast));
  o.fast_path = false;
  ASSERT_TRUE(g.generate(m, {}, kEye, o, slow));
  EXPECT_EQ(slow.stats.single_face, 0u);
  EXPECT_EQ(slow.stats.clipped, fast.stats.clipped + fast.stats.single_face);
  ASSERT_EQ(fast.vertices.size(), slow.vertices.size());
  EXPECT_EQ(std::memcmp(fast.vertices.data(), slow.vertices.data(), fast.vertices.size() * sizeof(UvVertex)), 0);
  EXPECT_EQ(fast.indices, slow.indices);
}

TEST(UvGeneratorViewCulling, InvalidPyramidIsAnError) {
  const Mesh m = make_uv_sphere_with_triangles(100).value();
  UvOptions o;
  o.view_culling = view_pyramid(Pose{}, 0.0f);
  o.view_culling->inward[1] = glm::vec3(0.0f);
  UvGenerator g;
  UvBuffer b;
  const Status s = g.generate(m, {}, kEye, o, b);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("view pyramid"), std::string::npos);
}

}  // namespace
}  // namespace envmap
