// The ray tracer's bounds: a cancel stops every render thread (TraceOptions::cancel), and
// estimate_trace_work counts what a render costs before it starts.
#include <gtest/gtest.h>

#include "common/cancel.h"
#include "geometry/mesh_builtin.h"
#include "geometry/raytracer.h"
#include "stop_from_another_thread.h"

namespace envmap {
namespace {

Scene small_scene() { return make_default_scene(64); }

TEST(RayTracerCancel, ATokenSetBeforeTheCallCancelsIt) {
  const Scene scene = small_scene();
  CancelToken token;
  token.request_stop();
  TraceOptions o;
  o.cancel = &token;
  const Result<ReferenceImage> r = trace_reference(scene, Pose{}, o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, ErrorKind::Cancelled);
  EXPECT_GE(token.polls(), 1u);
}

TEST(RayTracerCancel, AnUnsetTokenChangesNothing) {
  const Scene scene = small_scene();
  Pose pose;
  pose.width = pose.height = 64;
  CancelToken token;
  TraceOptions o;
  o.threads = 3;
  const Result<ReferenceImage> plain = trace_reference(scene, pose, o);
  o.cancel = &token;
  const Result<ReferenceImage> polled = trace_reference(scene, pose, o);
  ASSERT_TRUE(plain && polled);
  EXPECT_EQ(plain->image.rgba, polled->image.rgba);
  EXPECT_EQ(plain->mask.bits, polled->mask.bits);
  EXPECT_GE(token.polls(), 64u) << "at least one poll per row";
}

class RayTracerCancelThreads : public ::testing::TestWithParam<int> {};

// A 4096 x 4096 trace takes seconds: a stop requested from another thread, after a short delay or
// once the render is seen polling, ends it with Cancelled (the kind is asserted, not the time).
TEST_P(RayTracerCancelThreads, ATokenSetFromAnotherThreadStopsABigTrace) {
  const Scene sphere_scene = small_scene();
  Scene mesh_scene = small_scene();
  mesh_scene.mirror = MirrorMesh{make_icosphere({.level = 4}).value(), ObjectTransform{}};
  Pose pose;
  pose.width = pose.height = 4096;
  for (const Scene* scene : {&sphere_scene, static_cast<const Scene*>(&mesh_scene)}) {
    const Result<RayTracer> tracer = RayTracer::create(*scene);
    ASSERT_TRUE(tracer) << tracer.error().message;
    for (const bool wait_for_polls : {false, true}) {
      CancelToken token;
      TraceOptions o;
      o.threads = GetParam();
      o.self_reflection = true;
      o.cancel = &token;
      test::StopFromAnotherThread canceller(token, wait_for_polls, 200);
      const Result<ReferenceImage> r = tracer->render(pose, o);
      canceller.join();
      ASSERT_FALSE(r);
      EXPECT_EQ(r.error().kind, ErrorKind::Cancelled) << r.error().message;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Threads, RayTracerCancelThreads, ::testing::Values(1, 3),
                         [](const ::testing::TestParamInfo<int>& p) { return std::to_string(p.param); });

TEST(RayTracerWork, CountsPixelsRaysAndBvhDepth) {
  const Scene sphere = small_scene();
  Scene mesh = small_scene();
  mesh.mirror = MirrorMesh{make_icosphere({.level = 2}).value(), ObjectTransform{}};  // 320 triangles
  Pose pose;
  pose.width = 640;
  pose.height = 480;
  const uint64_t pixels = 640 * 480;
  EXPECT_EQ(estimate_trace_work(sphere, pose), pixels * 2);
  TraceOptions bounces;
  bounces.self_reflection = true;
  bounces.max_bounces = 8;
  EXPECT_EQ(estimate_trace_work(sphere, pose, bounces), pixels * 9);
  EXPECT_EQ(estimate_trace_work(mesh, pose), pixels * 2 * 9);  // floor(log2(320)) + 1 = 9
  EXPECT_EQ(estimate_trace_work(mesh, pose, bounces), pixels * 9 * 9);
  pose.width = 0;
  EXPECT_EQ(estimate_trace_work(sphere, pose), 0u);
  pose.width = 16384;
  pose.height = 16384;
  bounces.max_bounces = 2147483647;  // the largest figures still fit in 64 bits
  EXPECT_EQ(estimate_trace_work(mesh, pose, bounces), uint64_t{16384} * 16384 * 2147483648u * 9);
}

}  // namespace
}  // namespace envmap
