// FrameOptions::uv_limits in the renderer: a limit or a cancel fails the frame with its kind, in the
// atlas modes (UV generation) and in cubemap-vertex (per-vertex reflections), and a failed
// generation leaves nothing that a later frame would reuse.
#include <gtest/gtest.h>

#include <span>
#include <string>

#include "common/cancel.h"
#include "geometry/scene.h"
#include "gl/renderer.h"
#include "gl_test_support.h"

namespace envmap::gl {
namespace {

constexpr int kFaceSize = 64;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class RendererLimits : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    Result<std::unique_ptr<Renderer>> r = make_renderer();
    if (!r) GTEST_SKIP() << "no GL renderer on " << GetParam() << ": " << r.error().message;
    renderer_ = std::move(r.value());
  }

  Result<std::unique_ptr<Renderer>> make_renderer() {
    RendererOptions options;
    options.context.backend = GetParam();
    options.uv_threads = 2;
    Result<std::unique_ptr<Renderer>> r = Renderer::create(options);
    if (!r) return r;
    if (Status s = r.value()->set_environment({render_cube_faces(scene_, kFaceSize), scene_.room}); !s)
      return s.error();
    Result<MirrorGeometry> mirror = mirror_geometry(scene_.mirror, 2000);
    if (!mirror) return mirror.error();
    mirror_vertices_ = mirror->mesh.vertex_count();
    if (Status s = r.value()->set_mirror(mirror->mesh, mirror->transform); !s) return s.error();
    return r;
  }

  static Pose pose(float eye_x = 0.6f) {
    Pose p;
    p.eye.x = eye_x;
    p.width = p.height = 64;
    return p;
  }

  static FrameOptions frame(RenderMode mode, const UvLimits& limits = {}) {
    FrameOptions f;
    f.mode = mode;
    f.uv_limits = limits;
    return f;
  }

  Scene scene_ = make_default_scene(kFaceSize);
  size_t mirror_vertices_ = 0;
  std::unique_ptr<Renderer> renderer_;
};

TEST_P(RendererLimits, AtlasModesFailWithLimitExceededAtTheBoundary) {
  Image out;
  for (const RenderMode mode : {RenderMode::Atlas, RenderMode::AtlasProj}) {
    // A frame from another eye in between, so that the next one generates its buffer rather than
    // reusing it (a reuse is not measured against the limits).
    auto evict = [&] { ASSERT_TRUE(renderer_->render(pose(0.95f), frame(mode), out)); };
    evict();
    ASSERT_TRUE(renderer_->render(pose(), frame(mode), out));
    const size_t v = renderer_->uv_buffer().vertices.size(), i = renderer_->uv_buffer().indices.size();
    ASSERT_GT(v, 0u);
    evict();
    Status s = renderer_->render(pose(), frame(mode, UvLimits{.max_vertices = v, .max_indices = i}), out);
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_EQ(renderer_->uv_buffer().vertices.size(), v);
    evict();
    s = renderer_->render(pose(), frame(mode, UvLimits{.max_vertices = v - 1}), out);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, ErrorKind::LimitExceeded) << s.error().message;
    EXPECT_TRUE(contains(s.error().message, "more than max_vertices = " + std::to_string(v - 1))) << s.error().message;
    // Nothing left to reuse after a failure: this one generates (and fails) too.
    s = renderer_->render(pose(), frame(mode, UvLimits{.max_indices = i - 1}), out);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, ErrorKind::LimitExceeded) << s.error().message;
    EXPECT_TRUE(contains(s.error().message, "more than max_indices = " + std::to_string(i - 1))) << s.error().message;
  }
  // render_into too, the daemon's path.
  std::vector<uint8_t> rgba(64 * 64 * 4);
  const Status s = renderer_->render_into(pose(0.9f), frame(RenderMode::AtlasProj, UvLimits{.max_vertices = 100}),
                                          std::span<uint8_t>(rgba));
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, ErrorKind::LimitExceeded);
}

TEST_P(RendererLimits, CubemapVertexCountsTheMirrorsVertices) {
  Image out;
  Status s =
      renderer_->render(pose(), frame(RenderMode::CubemapVertex, UvLimits{.max_vertices = mirror_vertices_}), out);
  ASSERT_TRUE(s) << s.error().message;
  s = renderer_->render(pose(), frame(RenderMode::CubemapVertex, UvLimits{.max_vertices = mirror_vertices_ - 1}), out);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, ErrorKind::LimitExceeded);
  EXPECT_TRUE(contains(s.error().message, "more than max_vertices = " + std::to_string(mirror_vertices_ - 1)))
      << s.error().message;
  // The per-pixel modes do no per-vertex CPU work: the limit does not apply to them.
  EXPECT_TRUE(renderer_->render(pose(), frame(RenderMode::CubemapPixel, UvLimits{.max_vertices = 1}), out));
}

TEST_P(RendererLimits, ACancelledFrameFailsWithCancelled) {
  CancelToken token;
  token.request_stop();
  Image out;
  for (const RenderMode mode : {RenderMode::AtlasProj, RenderMode::CubemapVertex}) {
    const Status s = renderer_->render(pose(), frame(mode, UvLimits{.cancel = &token}), out);
    ASSERT_FALSE(s) << mode_name(mode);
    EXPECT_EQ(s.error().kind, ErrorKind::Cancelled) << mode_name(mode) << ": " << s.error().message;
  }
  EXPECT_EQ(renderer_->uv_generations(), 0u);
  EXPECT_TRUE(renderer_->uv_buffer().vertices.empty());
}

TEST_P(RendererLimits, AFailedGenerationIsNeverReused) {
  const Pose first = pose(0.6f), second = pose(0.7f);
  Image out;
  ASSERT_TRUE(renderer_->render(first, frame(RenderMode::AtlasProj), out));
  ASSERT_EQ(renderer_->uv_generations(), 1u);

  // The same pose again reuses the buffer, whatever the limits: a reuse costs no work.
  ASSERT_TRUE(renderer_->render(first, frame(RenderMode::AtlasProj, UvLimits{.max_vertices = 1}), out));
  EXPECT_EQ(renderer_->uv_reuses(), 1u);

  // A new eye under a limit it crosses: the frame fails and the buffer is gone.
  Status s = renderer_->render(second, frame(RenderMode::AtlasProj, UvLimits{.max_vertices = 100}), out);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, ErrorKind::LimitExceeded);
  EXPECT_TRUE(renderer_->uv_buffer().vertices.empty() && renderer_->uv_buffer().indices.empty());
  EXPECT_EQ(renderer_->uv_generations(), 1u) << "only a generation that succeeded counts";

  // Neither that eye nor the first one finds anything to reuse: both generate again.
  s = renderer_->render(second, frame(RenderMode::AtlasProj), out);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(renderer_->uv_reuses(), 1u);
  EXPECT_EQ(renderer_->uv_generations(), 2u);
  const Image after_failure = out;
  ASSERT_TRUE(renderer_->render(first, frame(RenderMode::AtlasProj), out));
  EXPECT_EQ(renderer_->uv_reuses(), 1u);
  EXPECT_EQ(renderer_->uv_generations(), 3u);

  // The same after a cancel; and the frame after either is what a fresh renderer draws.
  CancelToken token;
  token.request_stop();
  s = renderer_->render(second, frame(RenderMode::AtlasProj, UvLimits{.cancel = &token}), out);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, ErrorKind::Cancelled);
  ASSERT_TRUE(renderer_->render(second, frame(RenderMode::AtlasProj), out));
  EXPECT_EQ(renderer_->uv_reuses(), 1u);
  EXPECT_EQ(renderer_->uv_generations(), 4u);
  Result<std::unique_ptr<Renderer>> fresh = make_renderer();
  ASSERT_TRUE(fresh) << fresh.error().message;
  Image expected;
  ASSERT_TRUE(fresh.value()->render(second, frame(RenderMode::AtlasProj), expected));
  EXPECT_EQ(out.rgba, expected.rgba);
  EXPECT_EQ(after_failure.rgba, expected.rgba);
}

INSTANTIATE_TEST_SUITE_P(Backends, RendererLimits, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

}  // namespace
}  // namespace envmap::gl
