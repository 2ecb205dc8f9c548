// Supersampled frames (FrameOptions::samples_per_axis): a frame at N x N samples per pixel is the
// frame drawn N times larger, each pixel the mean of its N x N block (computed here on the CPU from
// a frame of N times the size, within the resolve's rounding to 8 bits), in every GL mode; it is
// closer to the ray tracer's N x N supersampled reference than the one-sample frame; its pixels come
// back the same through pixel-buffer readback and after a context loss; a sample count outside
// 1 .. kMaxFrameSamplesPerAxis is refused as the request's fault.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "geometry/image_metrics.h"
#include "geometry/raytracer.h"
#include "geometry/scene.h"
#include "gl/renderer.h"
#include "gl_test_support.h"
#include "renderer_fixture.h"

namespace envmap::gl {
namespace {

constexpr int kFaceSize = 64;
constexpr size_t kSphereTriangles = 800;

Pose small_pose(int width, int height) {
  Pose p;
  p.width = width;
  p.height = height;
  p.eye = {0.7f, 1.4f, 3.1f};
  return p;
}

// Each pixel of the result the mean of an n x n block of `big`, rounded to nearest.
Image box_filter(const Image& big, int n) {
  Image out(big.width / n, big.height / n);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int c = 0; c < 4; ++c) {
        int sum = 0;
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i)
            sum += big.rgba[(static_cast<size_t>(y * n + j) * big.width + static_cast<size_t>(x * n + i)) * 4 + c];
        out.rgba[(static_cast<size_t>(y) * out.width + x) * 4 + c] = static_cast<uint8_t>((sum + n * n / 2) / (n * n));
      }
  return out;
}

int max_difference(const Image& a, const Image& b) {
  int worst = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) worst = std::max(worst, std::abs(int{a.rgba[i]} - int{b.rgba[i]}));
  return worst;
}

class SupersampledFrames : public testing::RendererFixture {
 protected:
  void SetUp() override { set_up_renderer(make_default_scene(kFaceSize), kFaceSize, kSphereTriangles); }

  Image render(const Pose& pose, RenderMode mode, int samples) {
    FrameOptions frame;
    frame.mode = mode;
    frame.samples_per_axis = samples;
    frame.frustum_culling = false;  // the same UV buffer at every size
    Image out;
    Status s = renderer_->render(pose, frame, out);
    EXPECT_TRUE(s.ok()) << s.error().message;
    return out;
  }
};

TEST_P(SupersampledFrames, AreTheLargerFrameBoxFilteredInEveryMode) {
  for (RenderMode mode : {RenderMode::Atlas, RenderMode::AtlasProj, RenderMode::CubemapVertex, RenderMode::CubemapPixel,
                          RenderMode::Spheremap}) {
    for (int n : {2, 3, 4}) {
      const Image resolved = render(small_pose(40, 30), mode, n);
      const Image big = render(small_pose(40 * n, 30 * n), mode, 1);
      ASSERT_EQ(resolved.width, 40);
      // The resolve averages in the shader's float and rounds once; the CPU rounds the exact mean:
      // at most one step apart.
      EXPECT_LE(max_difference(resolved, box_filter(big, n)), 1) << mode_name(mode) << " at " << n << "x" << n;
    }
  }
}

// Past 1024 pixels a mediump position loses the half-pixel that picks a sample: a 1080p frame at 2x2
// is the 3840x2160 frame box-filtered too.
TEST_P(SupersampledFrames, AreTheLargerFrameBoxFilteredAtFullHd) {
  const Image resolved = render(small_pose(1920, 1080), RenderMode::AtlasProj, 2);
  const Image big = render(small_pose(3840, 2160), RenderMode::AtlasProj, 1);
  EXPECT_LE(max_difference(resolved, box_filter(big, 2)), 1);
}

TEST_P(SupersampledFrames, ComeCloserToTheSupersampledTrace) {
  // The default scene's room and sphere, against the ray tracer at 4 x 4 rays per pixel; box
  // projection on, so that what is left is sampling, not parallax.
  const Scene scene = make_default_scene(kFaceSize);
  Result<RayTracer> tracer = RayTracer::create(scene);
  ASSERT_TRUE(tracer.ok());
  const Pose pose = small_pose(96, 72);
  TraceOptions trace;
  trace.samples_per_axis = 4;
  Result<ReferenceImage> reference = tracer->render(pose, trace);
  ASSERT_TRUE(reference.ok());
  Mask whole(pose.width, pose.height);
  std::fill(whole.bits.begin(), whole.bits.end(), uint8_t{1});
  double psnr[5] = {};
  for (int n : {1, 2, 4}) {
    FrameOptions frame;
    frame.mode = RenderMode::AtlasProj;
    frame.box_projection = true;
    frame.samples_per_axis = n;
    Image out;
    ASSERT_TRUE(renderer_->render(pose, frame, out).ok());
    Result<ImageError> e = compare_images(out, reference->image, whole);
    ASSERT_TRUE(e.ok());
    psnr[n] = e->psnr_db;
    std::printf("%dx%d: %.2f dB\n", n, n, e->psnr_db);
  }
  // Measured, llvmpipe and OSMesa alike: 1x1 28.51 dB, 2x2 33.75, 4x4 34.93 over the whole frame of
  // faces of 64 texels (the rest is the faces' own resolution).
  EXPECT_GT(psnr[2], psnr[1] + 3.0) << psnr[1] << " -> " << psnr[2];
  EXPECT_GT(psnr[4], psnr[2] + 0.8) << psnr[2] << " -> " << psnr[4];
}

TEST_P(SupersampledFrames, SurviveAContextLoss) {
  const Pose pose = small_pose(48, 36);
  const Image before = render(pose, RenderMode::AtlasProj, 2);
  renderer_->simulate_context_loss_for_testing();
  EXPECT_EQ(render(pose, RenderMode::AtlasProj, 2).rgba, before.rgba);
  EXPECT_EQ(renderer_->context_rebuilds(), 1);
  EXPECT_GT(renderer_->supersampled_target_bytes(), 0u);
  renderer_->release_supersampled_target();
  EXPECT_EQ(renderer_->supersampled_target_bytes(), 0u);
  EXPECT_EQ(render(pose, RenderMode::AtlasProj, 2).rgba, before.rgba) << "made again for the next frame";
}

TEST_P(SupersampledFrames, RefuseASampleCountOutsideTheRange) {
  for (int n : {0, -1, kMaxFrameSamplesPerAxis + 1}) {
    FrameOptions frame;
    frame.samples_per_axis = n;
    Image out;
    Status s = renderer_->render(small_pose(8, 8), frame, out);
    ASSERT_FALSE(s.ok()) << n;
    EXPECT_EQ(s.error().kind, ErrorKind::InvalidInput);
    EXPECT_NE(s.error().message.find("samples_per_axis"), std::string::npos) << s.error().message;
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, SupersampledFrames, ::testing::ValuesIn(testing::kTestBackends),
                         testing::backend_test_name);

// Pixel-buffer readback of a supersampled frame reads what the direct readback reads.
TEST(SupersampledFramesReadback, PixelBufferReadsTheResolvedFrame) {
  RendererOptions options;
  options.context.backend = "egl-surfaceless";
  options.readback = ReadbackMode::PixelBuffer;
  Result<std::unique_ptr<Renderer>> deferred = Renderer::create(options);
  if (!deferred) GTEST_SKIP() << "no pixel-buffer renderer: " << deferred.error().message;
  options.readback = ReadbackMode::Direct;
  Result<std::unique_ptr<Renderer>> direct = Renderer::create(options);
  ASSERT_TRUE(direct.ok());
  const Scene scene = make_default_scene(kFaceSize);
  for (Renderer* r : {deferred->get(), direct->get()}) {
    ASSERT_TRUE(r->set_environment({render_cube_faces(scene, kFaceSize), scene.room}).ok());
    ASSERT_TRUE(testing::set_scene_mirror(*r, scene, kSphereTriangles));
  }
  FrameOptions frame;
  frame.samples_per_axis = 3;
  Image a, b;
  ASSERT_TRUE(deferred.value()->render(small_pose(50, 40), frame, a).ok());
  ASSERT_TRUE(direct.value()->render(small_pose(50, 40), frame, b).ok());
  EXPECT_EQ(a.rgba, b.rgba);
}

}  // namespace
}  // namespace envmap::gl
