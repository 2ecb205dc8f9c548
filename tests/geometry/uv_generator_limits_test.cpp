// The UV generator's limits and cancellation (UvLimits): a limit holds exactly at the buffer's size on
// any thread count, a crossed limit fails before the memory the mesh would have needed is taken, a
// cancel stops every pass, and none of it changes a buffer that fits.
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "common/cancel.h"
#include "geometry/mesh_builtin.h"
#include "geometry/uv_generator.h"
#include "stop_from_another_thread.h"
#include "uv_checks.h"

namespace envmap {
namespace {

const glm::vec3 kEye(0.6f, 1.2f, 3.2f);

bool identical(const UvBuffer& a, const UvBuffer& b) {
  return a.vertices.size() == b.vertices.size() && a.indices == b.indices &&
         std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(UvVertex)) == 0;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Whether `s` is the failure of a crossed limit: kind LimitExceeded and a message that says `what`
// (the limit and the count it reached). The vertex and index limits below all fail this one way.
::testing::AssertionResult limit_exceeded(const Status& s, const std::string& what) {
  if (s) return ::testing::AssertionFailure() << "the call succeeded";
  if (s.error().kind != ErrorKind::LimitExceeded)
    return ::testing::AssertionFailure() << "error kind " << static_cast<int>(s.error().kind)
                                         << ", not LimitExceeded: " << s.error().message;
  if (!contains(s.error().message, what))
    return ::testing::AssertionFailure() << "no \"" << what << "\" in: " << s.error().message;
  return ::testing::AssertionSuccess();
}

// Options under which every triangle of a mesh of up to about 10^5 triangles splits into 4^3 or
// more: a buffer of gigabytes from a mesh of a megabyte or two.
UvOptions exploding() {
  UvOptions o;
  o.max_edge_angle_deg = 0.5f;
  o.max_subdivision_depth = 8;
  return o;
}

class UvLimitsThreads : public ::testing::TestWithParam<unsigned> {};

// Large enough to be split into several tasks (16384 triangles each) on more than one thread.
const Mesh& big_sphere() {
  static const Mesh m = make_uv_sphere_with_triangles(200000).value();
  return m;
}

TEST_P(UvLimitsThreads, VertexLimitHoldsExactlyAtTheBufferSize) {
  UvGenerator reference(1), g(GetParam());
  UvBuffer full, b;
  ASSERT_TRUE(reference.generate(big_sphere(), {}, kEye, {}, full));
  const size_t n = full.vertices.size();
  ASSERT_GT(n, big_sphere().vertex_count()) << "clipping should add vertices behind the shared ones";

  Status s = g.generate(big_sphere(), {}, kEye, {}, b, UvLimits{.max_vertices = n});
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_TRUE(identical(full, b)) << "a limit the buffer fits changes nothing";
  EXPECT_LE(b.vertices.capacity(), n);

  s = g.generate(big_sphere(), {}, kEye, {}, b, UvLimits{.max_vertices = n - 1});
  ASSERT_TRUE(limit_exceeded(s, "more than max_vertices = " + std::to_string(n - 1) + " vertices (reached "));
  EXPECT_TRUE(contains(s.error().message, " at triangle ") || contains(s.error().message, " at the merge"))
      << s.error().message;
  EXPECT_TRUE(b.vertices.empty() && b.indices.empty());
  EXPECT_LE(b.vertices.capacity(), n);

  // The same generator again, without limits: nothing of the failure is left behind.
  ASSERT_TRUE(g.generate(big_sphere(), {}, kEye, {}, b));
  EXPECT_TRUE(identical(full, b));
}

TEST_P(UvLimitsThreads, IndexLimitHoldsExactlyAtTheBufferSize) {
  UvGenerator reference(1), g(GetParam());
  UvBuffer full, b;
  ASSERT_TRUE(reference.generate(big_sphere(), {}, kEye, {}, full));
  const size_t n = full.indices.size();

  Status s = g.generate(big_sphere(), {}, kEye, {}, b, UvLimits{.max_indices = n});
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_TRUE(identical(full, b));
  EXPECT_LE(b.indices.capacity(), n);

  s = g.generate(big_sphere(), {}, kEye, {}, b, UvLimits{.max_indices = n - 1});
  ASSERT_TRUE(limit_exceeded(s, "more than max_indices = " + std::to_string(n - 1) + " indices (reached "));
  EXPECT_TRUE(b.vertices.empty() && b.indices.empty());
}

TEST_P(UvLimitsThreads, TooManySharedVerticesFailBeforeTheBufferIsSized) {
  // Back-face culling keeps about half the sphere: the limit counts the vertices the kept triangles use.
  UvOptions culled;
  culled.cull_backfaces = true;
  UvGenerator g(GetParam());
  UvBuffer full, b;
  ASSERT_TRUE(g.generate(big_sphere(), {}, kEye, culled, full));
  ASSERT_GT(full.stats.triangles_out, 1000u);
  const Status s = g.generate(big_sphere(), {}, kEye, culled, b, UvLimits{.max_vertices = 1000});
  ASSERT_TRUE(limit_exceeded(s, "more than max_vertices = 1000 vertices (reached 1001 at mesh vertex "));
  EXPECT_TRUE(b.vertices.empty());
}

TEST_P(UvLimitsThreads, ACrossedLimitKeepsTheOutputAndScratchSmall) {
  // 81920 triangles (several tasks), each split 4^3 times: unbounded, the buffer would need about a
  // gigabyte. Under the limits the generator holds what the mesh needs (two megabytes) plus what the
  // limits allow.
  const Mesh m = make_icosphere({.level = 6}).value();
  const size_t max_vertices = m.vertex_count() + 1000;
  const size_t max_indices = 3000;
  for (const UvLimits limits : {UvLimits{.max_vertices = max_vertices}, UvLimits{.max_indices = max_indices},
                                UvLimits{.max_vertices = max_vertices, .max_indices = max_indices}}) {
    UvGenerator g(GetParam());
    UvBuffer b;
    const Status s = g.generate(m, {}, kEye, exploding(), b, limits);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, ErrorKind::LimitExceeded) << s.error().message;
    EXPECT_TRUE(b.vertices.empty() && b.indices.empty());
    EXPECT_LE(b.vertices.capacity(), std::min(limits.max_vertices, m.vertex_count()));
    EXPECT_LE(b.indices.capacity(), limits.max_indices);
    // The mesh's own scratch (per vertex and triangle), and per thread a few publishing batches of
    // 4096 elements plus the lists' smallest capacities: nothing near the would-be buffer.
    const size_t mesh_scratch = m.vertex_count() * 40 + m.triangle_count() * 4;
    const size_t per_thread = 4 * 4096 * sizeof(UvVertex) + 64 * 1024;
    EXPECT_LT(g.scratch_bytes(), mesh_scratch + GetParam() * per_thread)
        << "limit vertices " << limits.max_vertices << ", indices " << limits.max_indices;
    EXPECT_LT(g.scratch_bytes(), size_t{16} << 20);
  }
}

TEST_P(UvLimitsThreads, ATokenSetBeforeTheCallCancelsIt) {
  CancelToken token;
  token.request_stop();
  UvGenerator g(GetParam());
  UvBuffer b;
  ASSERT_TRUE(g.generate(big_sphere(), {}, kEye, {}, b));
  const Status s = g.generate(big_sphere(), {}, kEye, {}, b, UvLimits{.cancel = &token});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, ErrorKind::Cancelled);
  EXPECT_TRUE(b.vertices.empty() && b.indices.empty());
  EXPECT_GE(token.polls(), 1u);
}

TEST_P(UvLimitsThreads, ATokenSetFromAnotherThreadCancelsTheWorkUnderWay) {
  // 10^6 triangles each split 4^4 times: minutes of work. The limits only guard the test's memory
  // should the cancel not work (the call would then fail with LimitExceeded instead).
  const Mesh m = make_uv_sphere_with_triangles(1000000).value();
  UvOptions o;
  o.max_edge_angle_deg = 0.05f;
  const UvLimits guard{.max_vertices = 4'000'000, .max_indices = 12'000'000};
  for (const bool wait_for_polls : {false, true}) {
    CancelToken token;
    UvLimits limits = guard;
    limits.cancel = &token;
    // Either a short delay, or until the job has demonstrably started (it polls).
    test::StopFromAnotherThread canceller(token, wait_for_polls, 100);
    UvGenerator g(GetParam());
    UvBuffer b;
    const Status s = g.generate(m, {}, kEye, o, b, limits);
    canceller.join();
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, ErrorKind::Cancelled) << s.error().message;
    EXPECT_TRUE(b.vertices.empty() && b.indices.empty());
    // Stopped under way: polled before the stop and once after. (After a fixed delay the stop may
    // come before the work's first poll on a loaded machine, so only the waiting variant says so.)
    if (wait_for_polls) {
      EXPECT_GT(token.polls(), 100u);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Threads, UvLimitsThreads, ::testing::Values(1u, 3u),
                         [](const ::testing::TestParamInfo<unsigned>& p) { return std::to_string(p.param); });

TEST(UvLimits, OtherErrorsKeepKindFailed) {
  Mesh m = make_icosphere({.level = 2}).value();
  m.indices[7] = 1000000;
  UvGenerator g;
  UvBuffer b;
  const Status s = g.generate(m, {}, kEye, {}, b, UvLimits{.max_vertices = 10});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, ErrorKind::Failed);
  EXPECT_TRUE(contains(s.error().message, "triangle 2: index 1000000")) << s.error().message;
}

TEST(UvLimits, AnEmptyMeshFitsAZeroLimit) {
  UvGenerator g;
  UvBuffer b;
  const Status s = g.generate(Mesh{}, {}, kEye, {}, b, UvLimits{.max_vertices = 0, .max_indices = 0});
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_TRUE(b.vertices.empty() && b.indices.empty());
}

// The estimate is for a typical call: every triangle kept, a smooth closed mesh. There it should be
// an honest figure, neither below what the call makes nor far above.
TEST(UvEstimate, IsCloseAboveWhatTypicalCallsMake) {
  struct Case {
    const char* name;
    Mesh mesh;
    UvOptions options;
  };
  UvOptions fine;
  fine.max_edge_angle_deg = 5.0f;
  fine.max_subdivision_depth = 8;
  std::vector<Case> cases;
  cases.push_back({"uv sphere 1k", make_uv_sphere_with_triangles(1000).value(), {}});
  cases.push_back({"uv sphere 100k", make_uv_sphere_with_triangles(100000).value(), {}});
  cases.push_back({"icosphere 4", make_icosphere({.level = 4}).value(), {}});
  cases.push_back({"torus", make_torus({}).value(), {}});
  cases.push_back({"smooth cube", make_smooth_cube({.subdivisions = 32}).value(), {}});
  cases.push_back({"icosphere 0 (subdivided)", make_icosphere({.level = 0}).value(), {}});
  cases.push_back({"icosphere 2, 5 degree edges", make_icosphere({.level = 2}).value(), fine});
  for (const Case& c : cases) {
    UvGenerator g;
    UvBuffer b;
    ASSERT_TRUE(g.generate(c.mesh, {}, kEye, c.options, b)) << c.name;
    const UvEstimate e = estimate_uv_buffer(c.mesh, c.options);
    const double v = static_cast<double>(e.vertices) / static_cast<double>(b.vertices.size());
    const double i = static_cast<double>(e.indices) / static_cast<double>(b.indices.size());
    EXPECT_GE(v, 1.0) << c.name;
    EXPECT_LE(v, 2.0) << c.name;
    EXPECT_GE(i, 1.0) << c.name;
    EXPECT_LE(i, 2.0) << c.name;
    EXPECT_EQ(e.output_bytes, e.vertices * sizeof(UvVertex) + e.indices * sizeof(uint32_t)) << c.name;
    // Scratch capacities grow by doubling: the estimate counts sizes.
    const double scratch = static_cast<double>(e.scratch_bytes) / static_cast<double>(g.scratch_bytes());
    EXPECT_GE(scratch, 0.5) << c.name;
    EXPECT_LE(scratch, 2.0) << c.name;
  }
  EXPECT_EQ(estimate_uv_buffer(Mesh{}, {}).vertices, 0u);
}

// With refinement the estimate grows as the bound tightens. The daemon caps a call at four times its
// estimate (server/work_estimates.h), so what a refined call makes must stay under that, at the
// default pose and with the eye close to the surface; and the estimate must not be wildly above the
// typical call, or the budget would refuse honest requests.
TEST(UvEstimate, CoversRefinedCallsWithinTheDaemonsCaps) {
  const Mesh sphere = make_uv_sphere_with_triangles(4000).value();
  for (int face : {128, 256, 512}) {
    for (float bound : {1.0f, 0.5f, 0.25f, 0.1f}) {
      for (const glm::vec3 eye : {kEye, glm::vec3(0.0f, 0.0f, 1.25f)}) {
        SCOPED_TRACE("face " + std::to_string(face) + ", bound " + std::to_string(bound) + ", eye z " +
                     std::to_string(eye.z));
        UvOptions o;
        o.layout.face_size = face;
        o.max_direction_error = bound;
        o.cull_backfaces = false;  // the estimate's typical call keeps every triangle
        UvGenerator g;
        UvBuffer b;
        ASSERT_TRUE(g.generate(sphere, {}, eye, o, b));
        const UvEstimate e = estimate_uv_buffer(sphere, o);
        const double v = static_cast<double>(b.vertices.size()) / static_cast<double>(e.vertices);
        const double i = static_cast<double>(b.indices.size()) / static_cast<double>(e.indices);
        EXPECT_LE(v, 4.0);
        EXPECT_LE(i, 4.0);
        if (eye == kEye) {
          EXPECT_GE(v, 1.0 / 16);
          EXPECT_GE(i, 1.0 / 16);
        }
      }
    }
  }
}

}  // namespace
}  // namespace envmap
