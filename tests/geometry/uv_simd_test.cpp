// The SIMD per-vertex pass (uv_lookup_kernel.h) gives the scalar path's bits on every Highway target
// this build compiled and this CPU runs, including vertices that fall back to the scalar path.
#include <cstring>
#include <string>

#include <gtest/gtest.h>
#include <hwy/targets.h>

#include "geometry/mesh_builtin.h"
#include "geometry/mesh_clusters.h"
#include "geometry/uv_generator.h"
#include "uv_checks.h"
#include "uv_identical.h"

namespace envmap {
namespace {

struct TargetReset {
  ~TargetReset() { hwy::SetSupportedTargetsForTest(0); }  // 0: back to what the CPU supports
};

TEST(UvSimd, EveryTargetGivesTheScalarPathsBuffer) {
  Mesh sphere = make_uv_sphere_with_triangles(30000).value();
  // A far vertex pushes |eye - x|^2 out of safe_normalize's fast range: that lane takes the scalar
  // path inside the SIMD pass.
  sphere.positions[500] *= 1e19f;
  const Result<MeshClusters> built = MeshClusters::build(sphere);
  ASSERT_TRUE(built) << built.error().message;
  const MeshClusters& clusters = built.value();
  UvOptions o;
  o.cull_backfaces = false;  // every vertex used, so every lane runs
  UvGenerator scalar;
  scalar.use_simd(false);
  UvBuffer expected;
  const glm::vec3 eye(0.6f, 1.2f, 3.2f);
  const Status made = scalar.generate(sphere, ObjectTransform(), eye, o, expected, {}, &clusters);
  ASSERT_TRUE(made) << made.error().message;
  ASSERT_EQ(test::buffer_problem(expected), "");
  TargetReset reset;
  int targets = 0;
  for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    UvGenerator simd;
    UvBuffer got;
    ASSERT_TRUE(simd.generate(sphere, ObjectTransform(), eye, o, got, {}, &clusters));
    EXPECT_EQ(test::difference(expected, got), "") << hwy::TargetName(target) << " (" << UvGenerator::simd_target() << ")";
    ++targets;
  }
  EXPECT_GE(targets, 1);
  std::printf("compared %d SIMD targets against the scalar path\n", targets);
}

TEST(UvSimd, AnEyeOnAVertexNamesThatVertexOnEveryPath) {
  const Mesh sphere = make_uv_sphere_with_triangles(2000).value();
  const MeshClusters clusters = MeshClusters::build(sphere).value();
  for (bool simd : {false, true}) {
    UvGenerator g;
    g.use_simd(simd);
    UvBuffer out;
    const Status s = g.generate(sphere, ObjectTransform(), sphere.positions[321], UvOptions{}, out, {}, &clusters);
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("vertex 321"), std::string::npos) << s.error().message;
    EXPECT_TRUE(out.vertices.empty());
  }
}

}  // namespace
}  // namespace envmap
