// A new mirror takes what the old one's frames grew with it: the renderer's own UV provider (cache
// and scratch) and its last UV buffer are let go at set_mirror, so a large mirror's memory leaves
// with it, and the new mirror's frames are bit for bit what a fresh renderer draws. A mirror of
// 2^17 triangles or more followed by a much smaller one recreates the context on a software
// rasteriser: the same frames again, and no context loss counted.
#include <gtest/gtest.h>

#include <memory>

#include "geometry/scene.h"
#include "gl/renderer.h"
#include "gl_test_support.h"

namespace envmap::gl {
namespace {

constexpr int kFaceSize = 64;

class RendererMirrorMemory : public ::testing::TestWithParam<const char*> {
 protected:
  Result<std::unique_ptr<Renderer>> make_renderer(size_t sphere_triangles) {
    RendererOptions options;
    options.context.backend = GetParam();
    options.uv_threads = 2;
    Result<std::unique_ptr<Renderer>> r = Renderer::create(options);
    if (!r) return r;
    if (Status s = r.value()->set_environment({render_cube_faces(scene_, kFaceSize), scene_.room}); !s)
      return s.error();
    if (Status s = set_sphere(*r.value(), sphere_triangles); !s) return s.error();
    return r;
  }

  Status set_sphere(Renderer& r, size_t triangles) {
    Result<MirrorGeometry> mirror = mirror_geometry(scene_.mirror, triangles);
    if (!mirror) return mirror.error();
    return r.set_mirror(mirror->mesh, mirror->transform);
  }

  static Pose pose() {
    Pose p;
    p.eye.x = 0.6f;
    p.width = p.height = 64;
    return p;
  }

  static FrameOptions frame(RenderMode mode) {
    FrameOptions f;
    f.mode = mode;
    return f;
  }

  // Frames of the small mirror in the modes whose buffers a large mirror grew (the atlas modes' UV
  // buffer, cubemap-vertex's reflections), against a renderer that never saw the large one.
  void expect_fresh_frames(Renderer& r, size_t triangles) {
    Result<std::unique_ptr<Renderer>> fresh = make_renderer(triangles);
    ASSERT_TRUE(fresh) << fresh.error().message;
    for (const RenderMode mode : {RenderMode::AtlasProj, RenderMode::Atlas, RenderMode::CubemapVertex}) {
      Image mine, theirs;
      ASSERT_TRUE(r.render(pose(), frame(mode), mine)) << mode_name(mode);
      ASSERT_TRUE(fresh.value()->render(pose(), frame(mode), theirs)) << mode_name(mode);
      EXPECT_EQ(mine.rgba, theirs.rgba) << mode_name(mode) << ": not the frame a fresh renderer draws";
    }
  }

  Scene scene_ = make_default_scene(kFaceSize);
};

TEST_P(RendererMirrorMemory, ANewMirrorLetsGoOfTheOldOnesUvMemory) {
  constexpr size_t kLarge = 40000, kSmall = 500;
  Result<std::unique_ptr<Renderer>> r = make_renderer(kLarge);
  if (!r) GTEST_SKIP() << "no GL renderer on " << GetParam() << ": " << r.error().message;
  Renderer& renderer = *r.value();
  Image out;
  ASSERT_TRUE(renderer.render(pose(), frame(RenderMode::AtlasProj), out));
  const uint64_t large_bytes = renderer.own_uv_bytes();
  ASSERT_GT(large_bytes, 0u);
  ASSERT_FALSE(renderer.uv_buffer().vertices.empty());

  ASSERT_TRUE(set_sphere(renderer, kSmall));
  EXPECT_EQ(renderer.own_uv_bytes(), 0u) << "the old mirror's cache and scratch are gone";
  EXPECT_TRUE(renderer.uv_buffer().vertices.empty()) << "the old mirror's buffer is let go";

  ASSERT_TRUE(renderer.render(pose(), frame(RenderMode::AtlasProj), out));
  const uint64_t small_bytes = renderer.own_uv_bytes();
  EXPECT_GT(small_bytes, 0u);
  EXPECT_LT(small_bytes * 10, large_bytes) << "the provider holds what the small mirror needs, not the large one's";
  expect_fresh_frames(renderer, kSmall);
  EXPECT_EQ(renderer.context_rebuilds(), 0);
}

TEST_P(RendererMirrorMemory, AVeryLargeMirrorsSuccessorDrawsAsAFreshRenderer) {
  // Past the size that recreates a software rasteriser's context when a much smaller mirror follows.
  constexpr size_t kVeryLarge = 140000, kSmall = 2000;
  Result<std::unique_ptr<Renderer>> r = make_renderer(kVeryLarge);
  if (!r) GTEST_SKIP() << "no GL renderer on " << GetParam() << ": " << r.error().message;
  Renderer& renderer = *r.value();
  Image out;
  ASSERT_TRUE(renderer.render(pose(), frame(RenderMode::AtlasProj), out));
  ASSERT_TRUE(renderer.render(pose(), frame(RenderMode::CubemapVertex), out));
  ASSERT_TRUE(set_sphere(renderer, kSmall));
  EXPECT_EQ(renderer.own_uv_bytes(), 0u);
  expect_fresh_frames(renderer, kSmall);
  EXPECT_EQ(renderer.context_rebuilds(), 0) << "a recreated context is not a lost one";
}

INSTANTIATE_TEST_SUITE_P(Backends, RendererMirrorMemory, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

}  // namespace
}  // namespace envmap::gl
