#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "gl/render_cli.h"

namespace envmap::gl {
namespace {

TEST(RenderCli, RendersAModeToPngAndReportsItsError) {
  RenderCommand command;
  command.backend = "egl-surfaceless";
  command.mode = "cubemap-pixel";
  command.box_projection = true;
  command.face_size = 64;
  command.pose.width = command.pose.height = 96;
  std::filesystem::create_directories(ENVMAP_TEST_OUTPUT_DIR);
  command.out_png = std::string(ENVMAP_TEST_OUTPUT_DIR) + "/render_cli.png";
  std::ostringstream report;
  Status s = run_render_command(command, report);
  if (!s && s.error().message.find("egl-surfaceless") != std::string::npos) GTEST_SKIP() << s.error().message;
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_NE(report.str().find("mode=cubemap-pixel box=1 size=96x96 backend=egl-surfaceless psnr_db="), std::string::npos) << report.str();
  Result<Image> png = read_png(command.out_png);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png->width, 96);
}

TEST(RenderCli, RaytraceNeedsNoGl) {
  RenderCommand command;
  command.mode = "raytrace";
  command.backend = "no-such-backend";
  command.face_size = 32;
  command.pose.width = command.pose.height = 32;
  std::ostringstream report;
  ASSERT_TRUE(run_render_command(command, report).ok());
  EXPECT_NE(report.str().find("psnr_db=inf"), std::string::npos) << report.str();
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

}  // namespace
}  // namespace envmap::gl
