// Error-bounded refinement (UvOptions::max_direction_error, uv_refine.h): it must lower the
// interpolation error it bounds, put its vertices on the curved Phong surface, keep the buffer
// watertight (splits are per edge), and stay within the call's limits and its cancel token.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "geometry/direction_error.h"
#include "geometry/mesh_builtin.h"
#include "geometry/uv_generator.h"
#include "geometry/uv_watertight.h"
#include "uv_checks.h"
#include "watertight_cases.h"

namespace envmap {
namespace {

const glm::vec3 kEye(0.6f, 1.2f, 3.2f);

UvOptions refined(float texels) {
  UvOptions o;
  o.layout.face_size = 256;
  o.max_direction_error = texels;
  return o;
}

TEST(UvRefinement, TighterBoundsGiveSmallerErrorsAndMoreTriangles) {
  const Mesh sphere = make_icosphere({.level = 2}).value();  // 320 triangles: coarse
  UvGenerator gen;
  double last_p99 = INFINITY;
  size_t last_triangles = 0;
  for (float t : {0.0f, 2.0f, 0.5f, 0.125f}) {
    UvBuffer out;
    ASSERT_TRUE(gen.generate(sphere, {}, kEye, refined(t), out)) << t;
    ASSERT_EQ(test::buffer_problem(out), "") << t;
    const Result<DirectionError> e = measure_direction_error(out, kEye, std::nullopt);
    ASSERT_TRUE(e) << e.error().message;
    std::printf("bound %.3f texels: triangles %zu, projective p99 %.3f max %.3f texels\n", static_cast<double>(t),
                out.indices.size() / 3, e->projective.p99_texels, e->projective.max_texels);
    EXPECT_EQ(out.stats.triangles_in, sphere.triangle_count());
    EXPECT_EQ(out.stats.refined == 0, t == 0.0f);
    EXPECT_LT(e->projective.p99_texels, last_p99) << t;
    EXPECT_GT(out.indices.size() / 3, last_triangles) << t;
    last_p99 = e->projective.p99_texels;
    last_triangles = out.indices.size() / 3;
  }
  EXPECT_LT(last_p99, 0.25) << "an eighth of a texel at the split midpoints";
}

TEST(UvRefinement, NewVerticesLieOnTheCurvedSurface) {
  // An 80-triangle icosphere sags by up to 5 % between its vertices (its face centres at 0.95).
  // Phong tessellation (alpha 1/2, phong_tessellation.h) lifts its points back onto the sphere to
  // within 0.6 %; the buffer's other points, where the refined triangles are clipped at face edges,
  // lie on the refined (shorter) chords: every point is within 2 % of the unit sphere, and many
  // are further out than any point of the unrefined flat triangles' edges could be.
  const Mesh sphere = make_icosphere({.level = 1}).value();
  UvGenerator gen;
  UvBuffer out;
  ASSERT_TRUE(gen.generate(sphere, {}, kEye, refined(0.25f), out));
  ASSERT_GT(out.vertices.size(), sphere.vertex_count());
  size_t bulging = 0;
  for (const UvVertex& v : out.vertices) {
    const float r = glm::length(v.position);
    EXPECT_NEAR(r, 1.0f, 0.02f);
    bulging += r >= 0.995f ? 1 : 0;  // flat points on these chords lie inside 0.95..0.99
  }
  EXPECT_GT(bulging, sphere.vertex_count()) << "refined points should leave the flat triangles";
}

TEST(UvRefinement, RefinedBuffersAreWatertight) {
  UvGenerator gen;
  UvBuffer out;
  for (const Mesh& m :
       {make_icosphere({.level = 2}).value(), make_torus({}).value(), make_smooth_cube({.subdivisions = 3}).value()}) {
    for (float t : {1.0f, 0.25f}) {
      UvOptions o = refined(t);
      o.box_projection = BoxProjection{glm::vec3(-4), glm::vec3(4), glm::vec3(0.2f, 0.1f, 0.0f)};
      ASSERT_TRUE(gen.generate(m, {}, kEye, o, out));
      ASSERT_GT(out.stats.refined, m.triangle_count());
      const WatertightReport r = check_watertight(out);
      EXPECT_TRUE(r.watertight()) << t << ": " << r.summary();
    }
  }
  // The adversarial inputs of watertight_cases.h, refined too: wild normals split many edges.
  for (int c = 0; c < test::kWatertightCaseCount; ++c) {
    std::mt19937 rng(2200u + static_cast<unsigned>(c));
    for (int i = 0; i < 6; ++i) {
      test::WatertightInput in = test::make_watertight_input(static_cast<test::WatertightCase>(c), rng, 1 + i % 2);
      in.options.max_direction_error = 1.0f;
      ASSERT_TRUE(gen.generate(in.mesh, {}, in.eye, in.options, out)) << c << " " << i;
      const WatertightReport r = check_watertight(out);
      EXPECT_TRUE(r.watertight()) << test::case_name(static_cast<test::WatertightCase>(c)) << " " << i << ": "
                                  << r.summary();
    }
  }
}

TEST(UvRefinement, LimitsAndCancelHold) {
  const Mesh sphere = make_icosphere({.level = 2}).value();
  UvGenerator gen;
  UvBuffer out;
  UvLimits limits;
  limits.max_vertices = sphere.vertex_count() + 10;
  Status s = gen.generate(sphere, {}, kEye, refined(0.125f), out, limits);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, ErrorKind::LimitExceeded) << s.error().message;
  EXPECT_TRUE(out.vertices.empty());
  limits = {};
  limits.max_indices = 3 * sphere.triangle_count();
  s = gen.generate(sphere, {}, kEye, refined(0.125f), out, limits);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, ErrorKind::LimitExceeded) << s.error().message;
  CancelToken cancel;
  cancel.request_stop();
  limits = {};
  limits.cancel = &cancel;
  s = gen.generate(sphere, {}, kEye, refined(0.125f), out, limits);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, ErrorKind::Cancelled);
}

TEST(UvRefinement, BadBoundsAndBadVerticesAreReportedAsWithoutIt) {
  const Mesh sphere = make_icosphere({.level = 1}).value();
  UvGenerator gen;
  UvBuffer out;
  for (float bad : {-1.0f, NAN, INFINITY}) EXPECT_FALSE(gen.generate(sphere, {}, kEye, refined(bad), out)) << bad;
  // The eye on a vertex: the generator's own message, as without refinement.
  const Status with = gen.generate(sphere, {}, sphere.positions[5], refined(0.5f), out);
  const Status without = gen.generate(sphere, {}, sphere.positions[5], refined(0.0f), out);
  ASSERT_FALSE(with);
  ASSERT_FALSE(without);
  EXPECT_EQ(with.error().message, without.error().message);
}

}  // namespace
}  // namespace envmap
