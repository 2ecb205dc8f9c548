// The cluster bound of error-bounded refinement (uv_refine_bound.h): a mesh's clusters let
// refinement skip the edge tests of clusters already within the bound, and skip refinement
// altogether when every kept cluster is. Neither may change a buffer: generate() with clusters must
// give, bit for bit, the buffer and stats of generate() without them (the refinement path that tests
// every edge), on meshes that need splitting and meshes that do not, moved and unmoved, with box
// projection and culling.
#include <cstring>
#include <vector>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "geometry/mesh_builtin.h"
#include "geometry/mesh_clusters.h"
#include "geometry/uv_generator.h"
#include "geometry/uv_watertight.h"

namespace envmap {
namespace {

const glm::vec3 kEye(0.6f, 1.2f, 3.2f);

// Everything but refine_proven, which says how much work the bound saved.
void expect_same(const UvBuffer& a, const UvBuffer& b, const std::string& what) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size()) << what;
  ASSERT_EQ(a.indices.size(), b.indices.size()) << what;
  EXPECT_EQ(std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(UvVertex)), 0) << what;
  EXPECT_EQ(a.indices, b.indices) << what;
  for (size_t f = 0; f < 6; ++f) {
    EXPECT_EQ(a.faces[f].first_index, b.faces[f].first_index) << what;
    EXPECT_EQ(a.faces[f].index_count, b.faces[f].index_count) << what;
    EXPECT_EQ(a.stats.triangles_per_face[f], b.stats.triangles_per_face[f]) << what;
  }
  const UvStats &x = a.stats, &y = b.stats;
  EXPECT_EQ(x.triangles_in, y.triangles_in) << what;
  EXPECT_EQ(x.outside_view, y.outside_view) << what;
  EXPECT_EQ(x.culled, y.culled) << what;
  EXPECT_EQ(x.single_face, y.single_face) << what;
  EXPECT_EQ(x.clipped, y.clipped) << what;
  EXPECT_EQ(x.subdivided, y.subdivided) << what;
  EXPECT_EQ(x.depth_limited, y.depth_limited) << what;
  EXPECT_EQ(x.refined, y.refined) << what;
  EXPECT_EQ(x.triangles_out, y.triangles_out) << what;
  EXPECT_EQ(x.clusters, y.clusters) << what;
  EXPECT_EQ(x.clusters_skipped, y.clusters_skipped) << what;
}

struct Pose {
  const char* name;
  ObjectTransform transform;
  glm::vec3 eye;
};

std::vector<Pose> poses() {
  return {
      {"default", ObjectTransform{}, kEye},
      {"close", ObjectTransform{}, glm::vec3(0.2f, 0.3f, 1.6f)},
      {"rotated and scaled",
       ObjectTransform::from_model(glm::scale(glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(0.3f, -0.2f, 0.1f)),
                                                          0.7f, glm::vec3(0.3f, 1.0f, 0.2f)),
                                              glm::vec3(1.0f, 0.8f, 1.3f)))
           .value(),
       glm::vec3(-1.5f, 2.0f, 2.5f)},
      {"mirrored", ObjectTransform::from_model(glm::scale(glm::mat4(1.0f), glm::vec3(-1.0f, 1.0f, 1.0f))).value(),
       kEye},
  };
}

// Returns how many kept triangles the bound took whole, summed over the cases.
uint64_t compare_all(const Mesh& mesh, int face_size, const std::vector<float>& bounds, const std::string& name) {
  const MeshClusters clusters = MeshClusters::build(mesh).value();
  UvGenerator gen;
  UvBuffer with, without;
  uint64_t proven = 0;
  for (const Pose& pose : poses())
    for (float t : bounds)
      for (bool cull : {false, true})
        for (bool box : {false, true}) {
          UvOptions o;
          o.layout.face_size = face_size;
          o.max_direction_error = t;
          o.cull_backfaces = cull;
          if (box) o.box_projection = BoxProjection{glm::vec3(-4), glm::vec3(4), glm::vec3(0.2f, 0.1f, 0.0f)};
          const std::string what =
              name + " " + pose.name + " T=" + std::to_string(t) + (cull ? " cull" : "") + (box ? " box" : "");
          EXPECT_TRUE(gen.generate(mesh, pose.transform, pose.eye, o, without)) << what;
          EXPECT_TRUE(gen.generate(mesh, pose.transform, pose.eye, o, with, {}, &clusters)) << what;
          expect_same(with, without, what);
          EXPECT_EQ(without.stats.refine_proven, 0u) << what;
          if (box) {
            EXPECT_EQ(with.stats.refine_proven, 0u) << what << ": the bound does not cover box projection";
          }
          if (!cull) {  // culling opens the surface
            EXPECT_TRUE(check_watertight(with).watertight()) << what;
          }
          proven += with.stats.refine_proven;
        }
  return proven;
}

TEST(UvRefineBound, MeshesThatSplitGiveTheSameBuffers) {
  // The default 4k sphere splits at these bounds; a coarse icosphere splits everywhere.
  const Mesh sphere = make_uv_sphere_with_triangles(4000).value();
  compare_all(sphere, 256, {0.1f, 0.25f}, "4k sphere");
  compare_all(make_icosphere({.level = 2}).value(), 256, {0.25f, 1.0f}, "icosphere 2");
  compare_all(make_torus({}).value(), 256, {0.25f}, "torus");
}

TEST(UvRefineBound, FineMeshesSkipTheTestsAndGiveTheSameBuffers) {
  // Fine enough for the bound in most or all of their clusters: the cluster path and the shortcut
  // past refinement both run, and must change nothing.
  const uint64_t proven = compare_all(make_uv_sphere_with_triangles(40'000).value(), 128, {0.5f, 2.0f}, "40k sphere");
  EXPECT_GT(proven, 0u);
  const uint64_t partly = compare_all(make_icosphere({.level = 5}).value(), 128, {0.25f, 1.0f}, "icosphere 5");
  EXPECT_GT(partly, 0u);
}

TEST(UvRefineBound, TheWholeMeshWithinTheBoundTakesNoSplits) {
  const Mesh sphere = make_uv_sphere_with_triangles(40'000).value();
  const MeshClusters clusters = MeshClusters::build(sphere).value();
  UvGenerator gen;
  UvBuffer out;
  UvOptions o;
  o.layout.face_size = 128;
  o.max_direction_error = 2.0f;
  o.cull_backfaces = true;
  ASSERT_TRUE(gen.generate(sphere, {}, kEye, o, out, {}, &clusters));
  EXPECT_EQ(out.stats.refined, out.stats.triangles_in - out.stats.culled);
  EXPECT_EQ(out.stats.refine_proven, out.stats.refined) << "every kept triangle within the bound";
}

TEST(UvRefineBound, LimitsNameWhatTheRefinedPathNames) {
  const Mesh sphere = make_uv_sphere_with_triangles(40'000).value();
  const MeshClusters clusters = MeshClusters::build(sphere).value();
  UvGenerator gen;
  UvBuffer out;
  UvOptions o;
  o.layout.face_size = 128;
  o.max_direction_error = 2.0f;
  UvLimits limits;
  limits.max_indices = 3000;
  const Status with = gen.generate(sphere, {}, kEye, o, out, limits, &clusters);
  const Status without = gen.generate(sphere, {}, kEye, o, out, limits);
  ASSERT_FALSE(with);
  ASSERT_FALSE(without);
  EXPECT_EQ(with.error().kind, ErrorKind::LimitExceeded);
  EXPECT_EQ(with.error().message, without.error().message);
  EXPECT_TRUE(out.vertices.empty());
}

}  // namespace
}  // namespace envmap
