// Renderer::render_into: the readback straight into a caller's memory (the daemon's memfd frames)
// gives exactly the Image that render() gives, top row first, and refuses a destination of the wrong
// size before any GL work. (Orientation against the ray tracer: render_modes_test's wall test.)
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "geometry/scene.h"
#include "gl/renderer.h"
#include "gl_test_support.h"
#include "renderer_fixture.h"

namespace envmap::gl {
namespace {

constexpr int kFaceSize = 64;
constexpr size_t kSphereTriangles = 800;

class RendererReadback : public testing::RendererFixture {
 protected:
  void SetUp() override { set_up_renderer(make_default_scene(kFaceSize), kFaceSize, kSphereTriangles); }

  // Odd sizes (a middle row that stays put when rows are reversed) and a pose that is not symmetric
  // top to bottom, so that a flipped or shifted readback shows.
  static Pose pose() {
    Pose p;
    p.width = 97;
    p.height = 61;
    p.eye = {0.7f, 1.4f, 3.1f};
    return p;
  }
};

TEST_P(RendererReadback, RenderIntoEqualsRender) {
  const Pose p = pose();
  for (RenderMode mode : {RenderMode::AtlasProj, RenderMode::CubemapPixel}) {
    FrameOptions frame;
    frame.mode = mode;
    Image image;
    ASSERT_TRUE(renderer_->render(p, frame, image).ok());
    // Not zeros: stale or unread bytes in the destination would show.
    std::vector<uint8_t> rgba(static_cast<size_t>(p.width) * p.height * 4, 0xCD);
    Status into = renderer_->render_into(p, frame, rgba);
    ASSERT_TRUE(into.ok()) << into.error().message;
    EXPECT_EQ(rgba, image.rgba) << mode_name(mode);
    EXPECT_GE(renderer_->last_timings().readback_ms, 0.0);
  }
}

TEST_P(RendererReadback, RefusesADestinationOfTheWrongSize) {
  const Pose p = pose();
  std::vector<uint8_t> short_by_one(static_cast<size_t>(p.width) * p.height * 4 - 1);
  Status s = renderer_->render_into(p, FrameOptions{}, short_by_one);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("destination"), std::string::npos) << s.error().message;
}

INSTANTIATE_TEST_SUITE_P(Backends, RendererReadback, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

}  // namespace
}  // namespace envmap::gl
