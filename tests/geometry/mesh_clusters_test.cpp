// Mesh clusters (geometry/mesh_clusters.h): their bounds hold what they claim, and a generator given
// them makes the same buffer as one that tests every triangle, while skipping whole clusters.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/mesh_builtin.h"
#include "geometry/mesh_clusters.h"
#include "geometry/uv_generator.h"
#include "geometry/view_pyramid.h"
#include "uv_checks.h"
#include "uv_identical.h"

namespace envmap {
namespace {

// The mesh's triangles in a shuffled order: clusters of scattered triangles.
Mesh scrambled(Mesh m, unsigned seed) {
  std::vector<size_t> order(m.triangle_count());
  std::iota(order.begin(), order.end(), size_t{0});
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  std::vector<uint32_t> indices;
  for (size_t t : order) indices.insert(indices.end(), m.indices.begin() + 3 * t, m.indices.begin() + 3 * t + 3);
  m.indices = std::move(indices);
  return m;
}

TEST(MeshClusters, BoundsHoldEveryCornerAndFaceNormal) {
  for (const Mesh& mesh : {make_uv_sphere_with_triangles(5000).value(), make_torus({}).value(),
                           make_smooth_cube({.subdivisions = 9}).value()}) {
    const MeshClusters clusters = MeshClusters::build(mesh).value();
    ASSERT_GE(clusters.clusters().size(), (mesh.triangle_count() + kMaxClusterTriangles - 1) / kMaxClusterTriangles);
    size_t covered = 0, with_cone = 0;
    for (const MeshCluster& c : clusters.clusters()) {
      EXPECT_EQ(c.first_triangle, covered);
      EXPECT_GE(c.triangle_count, std::min<size_t>(4, mesh.triangle_count() - c.first_triangle));
      EXPECT_LE(c.triangle_count, kMaxClusterTriangles);
      covered += c.triangle_count;
      const bool cone = c.cone_sine < 1.0f;
      with_cone += cone ? 1 : 0;
      // The half-angle the cone claims, without its margin.
      const double cos_theta = std::sqrt(1.0 - std::pow(double{c.cone_sine} - MeshClusters::kConeMargin, 2.0));
      for (uint32_t t = c.first_triangle; t < c.first_triangle + c.triangle_count; ++t) {
        const glm::dvec3 p[3] = {glm::dvec3(mesh.positions[mesh.indices[3 * t]]),
                                 glm::dvec3(mesh.positions[mesh.indices[3 * t + 1]]),
                                 glm::dvec3(mesh.positions[mesh.indices[3 * t + 2]])};
        for (const glm::dvec3& q : p)
          EXPECT_LE(glm::length(q - glm::dvec3(c.centre)), double{c.radius}) << "triangle " << t;
        if (cone) {
          EXPECT_GE(glm::dot(glm::normalize(glm::cross(p[1] - p[0], p[2] - p[0])), glm::dvec3(c.cone_axis)),
                    cos_theta - 1e-6)
              << "triangle " << t;
        }
      }
    }
    EXPECT_EQ(covered, mesh.triangle_count());
    EXPECT_GT(with_cone, clusters.clusters().size() * 9 / 10) << "a smooth mesh in ring order has narrow cones";
    // Runs stay long where the surface turns slowly along the mesh order.
    EXPECT_LT(clusters.clusters().size(), mesh.triangle_count() / 4);
    for (size_t v = 0; v < mesh.vertex_count(); ++v) ASSERT_NEAR(glm::length(clusters.unit_normals()[v]), 1.0f, 1e-6f);
  }
}

TEST(MeshClusters, RefusesMeshesThatDoNotValidateOrMatch) {
  Mesh bad = make_icosphere({.level = 1}).value();
  bad.positions[3].y = NAN;
  const Result<MeshClusters> refused = MeshClusters::build(bad);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("vertex 3"), std::string::npos) << refused.error().message;

  const Mesh small = make_icosphere({.level = 1}).value();
  const Mesh large = make_icosphere({.level = 2}).value();
  const MeshClusters clusters = MeshClusters::build(small).value();
  UvGenerator generator;
  UvBuffer out;
  const Status s =
      generator.generate(large, ObjectTransform(), glm::vec3(0.5f, 1.0f, 3.0f), UvOptions{}, out, {}, &clusters);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("clusters were built for another mesh"), std::string::npos) << s.error().message;
}

TEST(MeshClusters, AThinTriangleTakesItsClustersConeAway) {
  Mesh m = make_uv_sphere_with_triangles(500).value();
  // Triangle 10 becomes a sliver: its third corner on its first edge.
  m.positions.push_back(0.5f * (m.positions[m.indices[30]] + m.positions[m.indices[31]]));
  m.normals.push_back(m.normals[m.indices[30]]);
  m.indices[32] = static_cast<uint32_t>(m.positions.size() - 1);
  const MeshClusters clusters = MeshClusters::build(m).value();
  EXPECT_GE(clusters.clusters()[0].cone_sine, 1.0f);
  EXPECT_LT(clusters.clusters()[1].cone_sine, 1.0f);
}

struct Case {
  std::string name;
  Mesh mesh;
};

std::vector<Case> meshes() {
  std::vector<Case> out;
  out.push_back({"sphere", make_uv_sphere_with_triangles(20000).value()});
  out.push_back({"icosphere", make_icosphere({.level = 4}).value()});
  out.push_back({"torus", make_torus({.major_segments = 120, .minor_segments = 60}).value()});
  out.push_back({"smooth cube", make_smooth_cube({.subdivisions = 24}).value()});
  out.push_back({"scrambled sphere", scrambled(make_uv_sphere_with_triangles(8000).value(), 7)});
  return out;
}

std::vector<std::pair<std::string, ObjectTransform>> transforms() {
  const glm::mat4 moved = glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(0.3f, -0.2f, 0.1f)), 0.7f,
                                      glm::normalize(glm::vec3(1, 2, 3)));
  return {{"identity", ObjectTransform()},
          {"rotated", ObjectTransform::from_model(moved).value()},
          {"stretched", ObjectTransform::from_model(glm::scale(moved, glm::vec3(1.6f, 0.5f, 1.1f))).value()},
          {"mirrored", ObjectTransform::from_model(glm::scale(moved, glm::vec3(-1.0f, 1.0f, 1.0f))).value()}};
}

// Eyes all around and near the object: outside at several distances, close to the surface.
std::vector<glm::vec3> eyes() {
  std::vector<glm::vec3> out = {{0.6f, 1.2f, 3.2f}, {0.0f, 0.0f, 1.35f}, {-4.0f, 0.5f, -0.2f}, {0.3f, -1.1f, 1.0f}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 6; ++i) {
    glm::vec3 d(u(rng), u(rng), u(rng));
    if (glm::length(d) < 0.1f) d = glm::vec3(1.0f);
    out.push_back(glm::normalize(d) * (1.5f + 3.0f * std::abs(u(rng))));
  }
  return out;
}

TEST(MeshClusters, GiveTheSameBufferAsTestingEveryTriangle) {
  UvGenerator plain, clustered;
  UvBuffer a, b;
  uint64_t clusters_seen = 0, clusters_skipped = 0;
  for (const Case& c : meshes()) {
    const MeshClusters clusters = MeshClusters::build(c.mesh).value();
    for (const auto& [tname, transform] : transforms())
      for (const glm::vec3& eye : eyes())
        for (int variant = 0; variant < 4; ++variant) {
          UvOptions o;
          o.layout.face_size = 256;
          o.cull_backfaces = variant != 1;
          if (variant >= 2) {
            Pose pose;
            pose.eye = eye;
            pose.target = glm::vec3(0.2f, 0.0f, 0.0f);
            pose.vfov_deg = variant == 2 ? 30.0f : 60.0f;
            o.view_culling = view_pyramid(pose, 2.0f);
          }
          if (variant == 3)
            o.box_projection = BoxProjection{glm::vec3(-8.0f), glm::vec3(8.0f), glm::vec3(0.1f, 0.2f, 0.0f)};
          const std::string what = c.name + ", " + tname + ", eye (" + std::to_string(eye.x) + ", " +
                                   std::to_string(eye.y) + ", " + std::to_string(eye.z) + "), variant " +
                                   std::to_string(variant);
          const Status sa = plain.generate(c.mesh, transform, eye, o, a);
          const Status sb = clustered.generate(c.mesh, transform, eye, o, b, {}, &clusters);
          ASSERT_EQ(bool(sa), bool(sb)) << what;
          if (!sa) continue;
          ASSERT_EQ(test::buffer_problem(b), "") << what;
          ASSERT_EQ(test::difference(a, b), "") << what;
          EXPECT_EQ(b.stats.clusters, clusters.clusters().size());
          clusters_seen += b.stats.clusters;
          clusters_skipped += b.stats.clusters_skipped;
        }
  }
  // Culling is on in three variants of four, and the eyes include close ones that see most of the
  // surface: about a sixth of all clusters go whole (SkipMostClustersThatFaceAwayInMeshOrder checks
  // a far eye).
  EXPECT_GT(clusters_skipped, clusters_seen / 8);
}

TEST(MeshClusters, SkipMostClustersThatFaceAwayInMeshOrder) {
  const Mesh sphere = make_uv_sphere_with_triangles(100000).value();
  UvOptions o;
  o.cull_backfaces = true;
  UvGenerator generator;
  UvBuffer out;
  const MeshClusters clusters = MeshClusters::build(sphere).value();
  ASSERT_TRUE(generator.generate(sphere, ObjectTransform(), glm::vec3(0.6f, 1.2f, 3.2f), o, out, {}, &clusters));
  // About 2/3 of the triangles face away from this eye; nearly all of their clusters go whole.
  EXPECT_GT(out.stats.culled, sphere.triangle_count() / 2);
  EXPECT_GT(out.stats.clusters_skipped, out.stats.clusters / 2);
  // Shuffled, the same triangles make clusters whose normals point everywhere: hardly any is
  // skipped, and the buffer still matches.
  const Mesh shuffled = scrambled(sphere, 3);
  const MeshClusters wide = MeshClusters::build(shuffled).value();
  UvBuffer plain, clustered;
  ASSERT_TRUE(generator.generate(shuffled, ObjectTransform(), glm::vec3(0.6f, 1.2f, 3.2f), o, plain));
  ASSERT_TRUE(generator.generate(shuffled, ObjectTransform(), glm::vec3(0.6f, 1.2f, 3.2f), o, clustered, {}, &wide));
  EXPECT_LT(clustered.stats.clusters_skipped, clustered.stats.clusters / 20);
  EXPECT_EQ(test::difference(plain, clustered), "");
}

TEST(MeshClusters, ThreadCountsStillGiveTheSameBuffer) {
  const Mesh sphere = make_uv_sphere_with_triangles(200000).value();
  const MeshClusters clusters = MeshClusters::build(sphere).value();
  UvOptions o;
  o.cull_backfaces = true;
  UvGenerator one(1), three(3);
  UvBuffer a, b;
  const glm::vec3 eye(0.6f, 1.2f, 3.2f);
  ASSERT_TRUE(one.generate(sphere, ObjectTransform(), eye, o, a, {}, &clusters));
  ASSERT_TRUE(three.generate(sphere, ObjectTransform(), eye, o, b, {}, &clusters));
  EXPECT_EQ(test::difference(a, b), "");
  EXPECT_EQ(a.stats.clusters_skipped, b.stats.clusters_skipped);
}

}  // namespace
}  // namespace envmap
