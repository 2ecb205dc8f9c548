// Renderer::render_into: the readback straight into a caller's memory (the daemon's memfd frames)
// gives exactly the Image that render() gives, top row first, and refuses a destination of the wrong
// size before any GL work. (Orientation against the ray tracer: render_modes_test's wall test.)
// Pixel-buffer readback (ReadbackMode::PixelBuffer, Renderer::start_frame) gives the same bytes as
// the direct one in every mode, with several frames of several sizes in readback at once, finished
// in any order, dropped, or lost with the context between their start and their finish.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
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

constexpr RenderMode kGlModes[] = {RenderMode::Atlas, RenderMode::AtlasProj, RenderMode::CubemapVertex,
                                   RenderMode::CubemapPixel, RenderMode::Spheremap};

// A second renderer, with pixel-buffer readback, beside the fixture's direct one: the same scene.
class PixelBufferReadback : public RendererReadback {
 protected:
  void SetUp() override {
    RendererReadback::SetUp();
    if (IsSkipped() || HasFatalFailure()) return;
    direct_ = std::move(renderer_);
    RendererOptions options;
    options.readback = ReadbackMode::PixelBuffer;
    set_up_renderer(make_default_scene(kFaceSize), kFaceSize, kSphereTriangles, options);
    if (renderer_) {
      ASSERT_TRUE(renderer_->deferred_readback());
    }
  }

  std::vector<uint8_t> direct_frame(const Pose& p, const FrameOptions& frame) {
    Image image;
    Status s = direct_->render(p, frame, image);
    EXPECT_TRUE(s.ok()) << s.error().message;
    return image.rgba;
  }
  static std::vector<uint8_t> destination(const Pose& p) {
    return std::vector<uint8_t>(static_cast<size_t>(p.width) * p.height * 4, 0xCD);
  }
  static Pose pose_at(float x, int width, int height) {
    Pose p = pose();
    p.eye.x = x;
    p.width = width;
    p.height = height;
    return p;
  }

  std::unique_ptr<Renderer> direct_;
};

TEST_P(PixelBufferReadback, EqualsDirectReadbackInEveryMode) {
  const Pose p = pose();
  for (RenderMode mode : kGlModes) {
    FrameOptions frame;
    frame.mode = mode;
    std::vector<uint8_t> rgba = destination(p);
    Status into = renderer_->render_into(p, frame, rgba);
    ASSERT_TRUE(into.ok()) << into.error().message;
    EXPECT_EQ(rgba, direct_frame(p, frame)) << mode_name(mode);
    EXPECT_EQ(renderer_->frames_in_readback(), 0u);
  }
}

TEST_P(PixelBufferReadback, SeveralFramesInReadbackFinishInAnyOrder) {
  const Pose poses[] = {pose_at(0.7f, 97, 61), pose_at(-0.4f, 64, 48), pose_at(0.1f, 97, 61)};
  FrameOptions frame;
  std::vector<Renderer::FrameTicket> tickets;
  for (const Pose& p : poses) {
    Result<Renderer::FrameTicket> t = renderer_->start_frame(p, frame);
    ASSERT_TRUE(t) << t.error().message;
    tickets.push_back(t.value());
  }
  EXPECT_EQ(renderer_->frames_in_readback(), 3u);
  EXPECT_GE(renderer_->readback_bytes(), uint64_t{97} * 61 * 4 * 2 + uint64_t{64} * 48 * 4);
  for (size_t i : {size_t{1}, size_t{2}, size_t{0}}) {
    std::vector<uint8_t> rgba = destination(poses[i]);
    Status s = renderer_->finish_frame(tickets[i], rgba);
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(rgba, direct_frame(poses[i], frame)) << "frame " << i;
  }
  EXPECT_EQ(renderer_->frames_in_readback(), 0u);
  // Finished once: the ticket is spent.
  std::vector<uint8_t> again = destination(poses[0]);
  EXPECT_FALSE(renderer_->finish_frame(tickets[0], again).ok());
}

TEST_P(PixelBufferReadback, ADroppedFrameFreesItsBuffer) {
  const Pose p = pose();
  Result<Renderer::FrameTicket> t = renderer_->start_frame(p, FrameOptions{});
  ASSERT_TRUE(t) << t.error().message;
  renderer_->drop_frame(t.value());
  EXPECT_EQ(renderer_->frames_in_readback(), 0u);
  std::vector<uint8_t> rgba = destination(p);
  EXPECT_FALSE(renderer_->finish_frame(t.value(), rgba).ok());
  // The kept buffer serves the next frame.
  const uint64_t kept = renderer_->readback_bytes();
  ASSERT_TRUE(renderer_->render_into(p, FrameOptions{}, rgba).ok());
  EXPECT_EQ(renderer_->readback_bytes(), kept);
  EXPECT_EQ(rgba, direct_frame(p, FrameOptions{}));
}

TEST_P(PixelBufferReadback, AFrameLostWithTheContextIsDrawnAgain) {
  const Pose a = pose_at(0.7f, 97, 61), b = pose_at(-0.3f, 97, 61);
  FrameOptions frame;
  Result<Renderer::FrameTicket> first = renderer_->start_frame(a, frame);
  ASSERT_TRUE(first) << first.error().message;
  // The next frame finds the context lost and rebuilds it: the first frame's buffer died with it.
  renderer_->simulate_context_loss_for_testing();
  Result<Renderer::FrameTicket> second = renderer_->start_frame(b, frame);
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(renderer_->context_rebuilds(), 1);
  std::vector<uint8_t> rgba = destination(a);
  Status s = renderer_->finish_frame(first.value(), rgba);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(rgba, direct_frame(a, frame)) << "drawn again after the loss";
  s = renderer_->finish_frame(second.value(), rgba);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(rgba, direct_frame(b, frame));
  // A loss found as a frame is finished: drawn again too.
  Result<Renderer::FrameTicket> third = renderer_->start_frame(a, frame);
  ASSERT_TRUE(third) << third.error().message;
  renderer_->simulate_context_loss_for_testing();
  s = renderer_->finish_frame(third.value(), rgba);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(renderer_->context_rebuilds(), 2);
  EXPECT_EQ(rgba, direct_frame(a, frame));
}

TEST_P(PixelBufferReadback, ADirectRendererStartsNoFrame) {
  Result<Renderer::FrameTicket> t = direct_->start_frame(pose(), FrameOptions{});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("pixel-buffer"), std::string::npos) << t.error().message;
}

// On EGL only: osmesa is desktop GL, which has no GLES 2 floor to pin.
TEST(PixelBufferReadbackFloor, IsRefusedOnAGles2Context) {
  RendererOptions options;
  options.context.backend = "egl-surfaceless";
  options.context.allow_gles3 = false;
  options.readback = ReadbackMode::PixelBuffer;
  Result<std::unique_ptr<Renderer>> r = Renderer::create(options);
  if (!r && r.error().message.find("pixel-buffer") == std::string::npos)
    GTEST_SKIP() << "no GL renderer on egl-surfaceless: " << r.error().message;
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("GLES 3.0"), std::string::npos) << r.error().message;
  // auto takes the direct readback there, as it does on llvmpipe.
  options.readback = ReadbackMode::Auto;
  r = Renderer::create(options);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(r.value()->deferred_readback());
}

TEST(ReadbackModeNames, RoundTrip) {
  for (ReadbackMode m : {ReadbackMode::Auto, ReadbackMode::Direct, ReadbackMode::PixelBuffer})
    EXPECT_EQ(parse_readback_mode(readback_mode_name(m)), m);
  EXPECT_FALSE(parse_readback_mode("pbo"));
}

INSTANTIATE_TEST_SUITE_P(Backends, PixelBufferReadback, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

INSTANTIATE_TEST_SUITE_P(Backends, RendererReadback, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

}  // namespace
}  // namespace envmap::gl
