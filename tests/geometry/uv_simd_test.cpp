// The SIMD per-vertex pass (uv_lookup_kernel.h) gives the scalar path's bits on every Highway target
// this build compiled and this CPU runs, including vertices that fall back to the scalar path.
#include <cstring>
#include <set>
#include <string>

#include <cmath>

#include <gtest/gtest.h>
#include <hwy/targets.h>
#include <glm/gtc/matrix_transform.hpp>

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
  // A far vertex pushes |eye - x|^2 out of safe_normalize's fast range, and normals of other lengths
  // go through the pass's own normalisation (without clusters): those lanes take the scalar path
  // inside the SIMD pass, or give the same bits without it.
  sphere.positions[500] *= 1e19f;
  for (size_t v = 0; v < sphere.vertex_count(); v += 7) sphere.normals[v] *= (v % 2 ? 1e-3f : 3e3f);
  const Result<MeshClusters> built = MeshClusters::build(sphere);
  ASSERT_TRUE(built) << built.error().message;
  const glm::mat4 moved = glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(0.2f, -0.1f, 0.3f)), 0.6f,
                                      glm::normalize(glm::vec3(1, -2, 3)));
  struct Case {
    const char* name;
    ObjectTransform transform;
    bool clusters;
    bool box;
  };
  const Case cases[] = {
      {"unmoved, clusters", ObjectTransform(), true, false},
      {"unmoved, no clusters", ObjectTransform(), false, false},
      {"rotated and stretched", ObjectTransform::from_model(glm::scale(moved, glm::vec3(1.3f, 0.7f, 1.0f))).value(),
       true, false},
      {"mirrored, no clusters", ObjectTransform::from_model(glm::scale(moved, glm::vec3(-1.0f, 1.0f, 1.0f))).value(),
       false, false},
      {"box projection", ObjectTransform(), true, true},
  };
  UvOptions o;
  o.cull_backfaces = false;  // every vertex used, so every lane runs
  const glm::vec3 eye(0.6f, 1.2f, 3.2f);
  TargetReset reset;
  int compared = 0;
  std::set<int64_t> targets_compared;
  for (const Case& c : cases) {
    UvOptions co = o;
    if (c.box) co.box_projection = BoxProjection{glm::vec3(-4.0f), glm::vec3(4.0f), glm::vec3(0.1f, 0.0f, -0.2f)};
    const MeshClusters* clusters = c.clusters ? &built.value() : nullptr;
    hwy::SetSupportedTargetsForTest(0);
    UvGenerator scalar;
    scalar.use_simd(false);
    UvBuffer expected;
    const Status made = scalar.generate(sphere, c.transform, eye, co, expected, {}, clusters);
    ASSERT_TRUE(made) << c.name << ": " << made.error().message;
    ASSERT_EQ(test::buffer_problem(expected), "") << c.name;
    for (int64_t target : hwy::SupportedAndGeneratedTargets()) {
      hwy::SetSupportedTargetsForTest(target);
      UvGenerator simd;
      UvBuffer got;
      ASSERT_TRUE(simd.generate(sphere, c.transform, eye, co, got, {}, clusters)) << c.name;
      EXPECT_EQ(test::difference(expected, got), "")
          << c.name << ", " << hwy::TargetName(target) << " (" << UvGenerator::simd_target() << ")";
      ++compared;
      targets_compared.insert(target);
    }
  }
  // Every target this build compiled and this CPU runs, for every case: not one target five times.
  hwy::SetSupportedTargetsForTest(0);  // what the CPU supports again, not the last target tried
  const std::vector<int64_t> available = hwy::SupportedAndGeneratedTargets();
  EXPECT_EQ(compared, static_cast<int>(std::size(cases) * available.size()));
  EXPECT_EQ(targets_compared.size(), available.size());
  // Highway compiles several x86-64 targets (SSSE3 up to AVX-512): a CPU with AVX2 also runs SSSE3
  // and SSE4, so at least two are compared there (one target compared five times proves less).
#if HWY_ARCH_X86_64
  if ((hwy::SupportedTargets() & HWY_AVX2) != 0) {
    EXPECT_GE(targets_compared.size(), 2u) << "only " << hwy::TargetName(*targets_compared.begin());
  }
#endif
  std::string names;
  for (int64_t t : targets_compared) names += std::string(" ") + hwy::TargetName(t);
  std::printf("compared %d (case, SIMD target) pairs against the scalar path; targets:%s\n", compared, names.c_str());
}

TEST(UvSimd, EveryPathNamesTheSameFirstBadVertex) {
  const Mesh good = make_uv_sphere_with_triangles(3000).value();
  ASSERT_GT(good.vertex_count(), 1200u);
  const glm::mat4 moved =
      glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(0.1f, 0.2f, 0.0f)), 0.3f, glm::vec3(0, 1, 0));
  struct Case {
    const char* name;
    Mesh mesh;
    glm::mat4 model;
    const char* expected;
  };
  Mesh nan_normal = good, zero_normal = good, nan_position = good;
  nan_normal.normals[1100].y = NAN;
  zero_normal.normals[777] = glm::vec3(0.0f);
  nan_position.positions[1000].x = INFINITY;
  // Several failures: the first in vertex order is named, whichever path meets which first.
  Mesh several = nan_normal;
  several.positions[1150].z = NAN;
  several.normals[900] = glm::vec3(0.0f);
  const Case cases[] = {
      {"non-finite normal", nan_normal, glm::mat4(1.0f), "vertex 1100: normal is not finite"},
      {"zero normal", zero_normal, glm::mat4(1.0f), "vertex 777: normal is zero"},
      {"non-finite position", nan_position, glm::mat4(1.0f), "vertex 1000: position is not finite"},
      {"non-finite position, moved", nan_position, moved, "vertex 1000: position is not finite"},
      {"several, moved", several, moved, "vertex 900: normal is zero"},
  };
  for (const Case& c : cases) {
    const ObjectTransform transform = ObjectTransform::from_model(c.model).value();
    for (bool simd : {false, true}) {
      UvGenerator g;
      g.use_simd(simd);
      UvBuffer out;
      const Status s = g.generate(c.mesh, transform, glm::vec3(0.6f, 1.2f, 3.2f), UvOptions{}, out);
      ASSERT_FALSE(s) << c.name;
      EXPECT_NE(s.error().message.find(c.expected), std::string::npos)
          << c.name << (simd ? ", SIMD: " : ", scalar: ") << s.error().message;
    }
  }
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
