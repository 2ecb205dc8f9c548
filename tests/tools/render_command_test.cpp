#include <gtest/gtest.h>

#include <sstream>

#include "render_command.h"

#include "geometry/image.h"
#include "geometry/raytracer.h"
#include "geometry/scene.h"
#include "gl/renderer.h"
#include "small_render_command.h"

namespace envmap::tools {
namespace {

using testing::small_render_command;
using testing::test_output_file;

TEST(RenderCli, RendersAModeToPngAndReportsItsError) {
  RenderCommand command = small_render_command("cubemap-pixel", 64, 96);
  command.backend = "egl-surfaceless";
  command.box_projection = true;
  command.out_png = test_output_file("render_cli.png");
  std::ostringstream report;
  Status s = run_render_command(command, report);
  if (!s && s.error().message.find("egl-surfaceless") != std::string::npos) GTEST_SKIP() << s.error().message;
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_NE(report.str().find("mode=cubemap-pixel box=1 size=96x96 backend=egl-surfaceless psnr_db="),
            std::string::npos)
      << report.str();
  // Both references and the whole frame, then the reference's samples (the converged reference's by
  // default), the frame's and the frame time.
  for (const char* key : {" max_abs=", " pixels=", " psnr_distant_db=", " max_abs_distant=", " psnr_frame_db=",
                          " ref_samples=8 samples=1 frame_ms="})
    EXPECT_NE(report.str().find(key), std::string::npos) << key << " in " << report.str();
  Result<Image> png = read_png(command.out_png);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png->width, 96);
}

// A supersampled frame (RenderCommand::samples_per_axis) reports its samples and comes out closer
// to the converged reference over the whole frame than one sample per pixel.
TEST(RenderCli, SupersamplesAGlModeAndReportsItsSamples) {
  RenderCommand command = small_render_command("atlas-proj", 64, 96);
  command.backend = "egl-surfaceless";
  command.box_projection = true;
  std::ostringstream one, four;
  Status s = run_render_command(command, one);
  if (!s && s.error().message.find("egl-surfaceless") != std::string::npos) GTEST_SKIP() << s.error().message;
  ASSERT_TRUE(s.ok()) << s.error().message;
  command.samples_per_axis = 2;
  ASSERT_TRUE(run_render_command(command, four).ok());
  EXPECT_NE(four.str().find(" samples=2 frame_ms="), std::string::npos) << four.str();
  auto frame_db = [](const std::string& line) {
    const size_t at = line.find(" psnr_frame_db=");
    return at == std::string::npos ? 0.0 : std::stod(line.substr(at + 15));
  };
  EXPECT_GT(frame_db(four.str()), frame_db(one.str()) + 3.0) << one.str() << four.str();
  command.samples_per_axis = gl::kMaxFrameSamplesPerAxis + 1;
  std::ostringstream refused;
  EXPECT_FALSE(run_render_command(command, refused).ok());
}

TEST(RenderCli, RaytraceNeedsNoGl) {
  RenderCommand command = small_render_command("raytrace", 32, 32);
  command.backend = "no-such-backend";
  std::ostringstream report;
  ASSERT_TRUE(run_render_command(command, report).ok());
  EXPECT_NE(report.str().find("psnr_db=inf"), std::string::npos) << report.str();
}

// The written raytrace frame is the supersampled trace of the real room; against itself it is exact,
// against the distant environment it shows the parallax.
TEST(RenderCli, RaytraceWithReferenceSamplesWritesTheSupersampledTrace) {
  RenderCommand command = small_render_command("raytrace", 32, 40);
  command.reference_samples = 3;
  command.out_png = test_output_file("render_cli_ss3.png");
  std::ostringstream report;
  const Status s = run_render_command(command, report);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_NE(report.str().find(" psnr_db=inf max_abs=0 pixels="), std::string::npos) << report.str();
  EXPECT_NE(report.str().find(" psnr_frame_db=inf ref_samples=3 samples=1 frame_ms="), std::string::npos)
      << report.str();
  EXPECT_EQ(report.str().find("psnr_distant_db=inf"), std::string::npos) << report.str();

  const Scene scene = make_default_scene(32);
  TraceOptions three;
  three.samples_per_axis = 3;
  const Result<ReferenceImage> expected = trace_reference(scene, command.pose, three);
  const Result<ReferenceImage> single = trace_reference(scene, command.pose);
  ASSERT_TRUE(expected.ok() && single.ok());
  const Result<Image> png = read_png(command.out_png);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png->rgba, expected->image.rgba);
  EXPECT_NE(png->rgba, single->image.rgba);
}

TEST(RenderCli, ReferenceSamplesOutsideOneToEightAreRefused) {
  RenderCommand command = small_render_command("raytrace", 8, 8);
  std::ostringstream report;
  for (int n : {0, 9}) {
    command.reference_samples = n;
    const Status s = run_render_command(command, report);
    ASSERT_FALSE(s.ok()) << n;
    EXPECT_NE(s.error().message.find("reference samples must be in [1, 8]"), std::string::npos) << s.error().message;
  }
  EXPECT_TRUE(report.str().empty()) << report.str();
}

TEST(RenderCli, BadModeAndBoxAreRefused) {
  RenderCommand command;
  command.mode = "phong";
  std::ostringstream report;
  EXPECT_FALSE(run_render_command(command, report).ok());
  command.mode = "spheremap";
  command.box_projection = true;
  EXPECT_FALSE(run_render_command(command, report).ok());
}

// envmap-render --mipmaps: run_render_command builds the chains and samples the frame trilinear.
TEST(MipmappedRenderCommand, SamplesTrilinear) {
  RenderCommand command = testing::small_render_command("atlas-proj", 64, 64);
  command.backend = "egl-surfaceless";
  command.sphere_triangles = 500;
  const std::string bilinear_png = testing::test_output_file("render_cli_bilinear.png");
  command.out_png = bilinear_png;
  std::ostringstream bilinear_report, mipmapped_report;
  Status s = run_render_command(command, bilinear_report);
  if (!s && s.error().message.find("egl-surfaceless") != std::string::npos) GTEST_SKIP() << s.error().message;
  ASSERT_TRUE(s.ok()) << s.error().message;
  command.mipmaps = true;
  command.out_png = testing::test_output_file("render_cli_mipmapped.png");
  ASSERT_TRUE(run_render_command(command, mipmapped_report).ok());
  EXPECT_NE(mipmapped_report.str().find(" psnr_db="), std::string::npos) << mipmapped_report.str();
  Result<Image> bilinear = read_png(bilinear_png), mipmapped = read_png(command.out_png);
  ASSERT_TRUE(bilinear.ok() && mipmapped.ok());
  EXPECT_NE(bilinear->rgba, mipmapped->rgba);
}

}  // namespace
}  // namespace envmap::tools
