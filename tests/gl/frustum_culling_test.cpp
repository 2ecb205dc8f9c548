// View-frustum culling in the renderer's atlas modes: it may only skip work, never change a pixel,
// and it keeps the UV buffer reusable while the view turns by less than the margin.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>

#include "geometry/mesh_topology.h"
#include "geometry/raytracer.h"
#include "geometry/scene.h"
#include "gl/renderer.h"
#include "gl_test_support.h"
#include "renderer_fixture.h"

namespace envmap::gl {
namespace {

constexpr int kFaceSize = 64;

class FrustumCulling : public testing::RendererFixture {
 protected:
  void SetUp() override {
    RendererOptions options;
    options.uv_threads = 2;
    set_up_renderer(scene_, kFaceSize, 40000, options);
  }

  // Close to the sphere and looking past its side: most of it is outside the view.
  static Pose close_up() {
    Pose p;
    p.eye = glm::vec3(0.3f, 0.4f, 1.6f);
    p.target = glm::vec3(0.6f, 0.1f, 0.0f);
    p.vfov_deg = 40.0f;
    p.width = 200;
    p.height = 150;
    return p;
  }

  static Pose turned(const Pose& p, float deg) {
    Pose q = p;
    const glm::mat4 rot = glm::rotate(glm::mat4(1.0f), glm::radians(deg), glm::vec3(0, 1, 0));
    q.target = p.eye + glm::vec3(rot * glm::vec4(p.target - p.eye, 0.0f));
    return q;
  }

  Image render(const Pose& p, RenderMode mode, bool culling) {
    FrameOptions frame;
    frame.mode = mode;
    frame.frustum_culling = culling;
    Image out;
    const Status s = renderer_->render(p, frame, out);
    EXPECT_TRUE(s.ok()) << (s ? "" : s.error().message);
    return out;
  }

  Scene scene_ = make_default_scene(kFaceSize);
};

TEST_P(FrustumCulling, SkipsTrianglesButNotPixels) {
  for (RenderMode mode : {RenderMode::Atlas, RenderMode::AtlasProj}) {
    Pose p = close_up();
    p.eye.x += mode == RenderMode::Atlas ? 0.0f : 0.01f;  // a new eye: the previous buffer does not serve it
    // Culled first: an unculled buffer would serve the culled frame too (it serves every view).
    const Image culled = render(p, mode, true);
    const UvStats stats = renderer_->uv_buffer().stats;
    const Image all = render(p, mode, false);
    const UvStats unculled = renderer_->uv_buffer().stats;
    EXPECT_EQ(unculled.outside_view, 0u);
    EXPECT_GT(stats.outside_view, stats.triangles_in / 4) << mode_name(mode);
    EXPECT_LT(stats.triangles_out, unculled.triangles_out) << mode_name(mode);
    EXPECT_EQ(all.rgba, culled.rgba) << mode_name(mode) << ": culling changed pixels";
  }
}

// What the daemon does for a closed mirror seen from outside (geometry/mesh_topology.h): back faces
// left out of the UV buffer. The default sphere is closed, and from the default pose the picture is
// the same but for pixels whose centres lie exactly on a silhouette edge, which the rasteriser may
// give to the back triangle of the edge instead of the front one.
TEST_P(FrustumCulling, BackFacesOfAClosedMirrorAreNotSeen) {
  ASSERT_TRUE(analyse_topology(mirror_geometry(scene_.mirror, 40000)->mesh).closed);
  Pose p;
  p.width = 200;
  p.height = 150;
  FrameOptions frame;
  Image all, front;
  ASSERT_TRUE(renderer_->render(p, frame, all).ok());
  const uint64_t drawn_all = renderer_->uv_buffer().stats.triangles_out;
  frame.uv.cull_backfaces = true;
  ASSERT_TRUE(renderer_->render(p, frame, front).ok());
  EXPECT_LT(renderer_->uv_buffer().stats.triangles_out, drawn_all * 2 / 3);
  ASSERT_EQ(all.rgba.size(), front.rgba.size());
  size_t differing = 0;
  for (size_t i = 0; i < all.rgba.size(); i += 4)
    differing += std::equal(&all.rgba[i], &all.rgba[i] + 4, &front.rgba[i]) ? 0 : 1;
  EXPECT_LE(differing, 20u) << "of " << all.rgba.size() / 4 << " pixels";
}

TEST_P(FrustumCulling, BufferServesTurnsWithinTheMargin) {
  render(close_up(), RenderMode::AtlasProj, true);
  const uint64_t generated = renderer_->uv_generations();
  const Image within = render(turned(close_up(), 6.0f), RenderMode::AtlasProj, true);
  EXPECT_EQ(renderer_->uv_generations(), generated) << "a 6-degree turn stays inside the 10-degree margin";
  EXPECT_TRUE(renderer_->last_timings().uv_reused);
  render(turned(close_up(), 25.0f), RenderMode::AtlasProj, true);
  EXPECT_EQ(renderer_->uv_generations(), generated + 1) << "a 25-degree turn leaves the culled pyramid";
  // The reused buffer drew the same picture a fresh unculled one does.
  const Image fresh = render(turned(close_up(), 6.0f), RenderMode::AtlasProj, false);
  EXPECT_EQ(within.rgba, fresh.rgba);
  // An unculled buffer serves any view with the same eye.
  const uint64_t after = renderer_->uv_generations();
  render(turned(close_up(), -30.0f), RenderMode::AtlasProj, true);
  EXPECT_EQ(renderer_->uv_generations(), after);
}

INSTANTIATE_TEST_SUITE_P(Backends, FrustumCulling, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

}  // namespace
}  // namespace envmap::gl
