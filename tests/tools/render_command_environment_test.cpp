// RenderCommand::environment: the user's faces become the room's walls. Given the built-in walls as
// files, the command must render exactly what it renders without them.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>

#include "render_command.h"

namespace envmap::tools {
namespace {

constexpr int kFace = 32;

std::string out_dir() {
  const std::string dir = std::string(ENVMAP_TEST_OUTPUT_DIR) + "/render_cli_environment";
  std::filesystem::create_directories(dir);
  return dir;
}

io::EnvironmentSource builtin_walls_as_files() {
  const std::array<Image, 6> walls = make_wall_textures(kFace);
  io::EnvironmentSource source;
  source.kind = io::EnvironmentKind::FaceFiles;
  for (size_t i = 0; i < 6; ++i) {
    source.face_paths[i] = out_dir() + "/wall" + std::to_string(i) + ".png";
    EXPECT_TRUE(write_png(source.face_paths[i], walls[i]).ok());
  }
  return source;
}

RenderCommand small_command(const std::string& mode, const std::string& png) {
  RenderCommand c;
  c.mode = mode;
  c.backend = "egl-surfaceless";
  c.face_size = kFace;
  c.pose.width = c.pose.height = 48;
  c.out_png = out_dir() + "/" + png;
  return c;
}

// The report line without its frame_ms= (a wall time: it differs from run to run).
std::string without_frame_time(std::string report) {
  const size_t at = report.find(" frame_ms=");
  if (at == std::string::npos) return report;
  const size_t end = report.find_first_of(" \n", at + 1);
  return report.erase(at, end == std::string::npos ? std::string::npos : end - at);
}

TEST(RenderCliEnvironment, BuiltinWallsAsFilesRenderTheSameFrame) {
  for (const std::string mode : {"raytrace", "cubemap-pixel"}) {
    SCOPED_TRACE(mode);
    RenderCommand builtin = small_command(mode, mode + "_builtin.png");
    RenderCommand user = small_command(mode, mode + "_user.png");
    user.environment = builtin_walls_as_files();
    std::ostringstream r1, r2;
    Status s = run_render_command(builtin, r1);
    if (!s && s.error().message.find("egl-surfaceless") != std::string::npos) GTEST_SKIP() << s.error().message;
    ASSERT_TRUE(s.ok()) << s.error().message;
    Status u = run_render_command(user, r2);
    ASSERT_TRUE(u.ok()) << u.error().message;
    EXPECT_EQ(without_frame_time(r1.str()), without_frame_time(r2.str()));
    EXPECT_EQ(read_png(builtin.out_png).value().rgba, read_png(user.out_png).value().rgba);
  }
}

TEST(RenderCliEnvironment, ABadSourceFailsNamingTheFile) {
  RenderCommand c = small_command("raytrace", "unused.png");
  io::EnvironmentSource source;
  source.kind = io::EnvironmentKind::EquirectFile;
  source.path = out_dir() + "/no_such_panorama.jpg";
  c.environment = source;
  std::ostringstream report;
  Status s = run_render_command(c, report);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("no_such_panorama.jpg"), std::string::npos) << s.error().message;
  EXPECT_TRUE(report.str().empty());
}

}  // namespace
}  // namespace envmap::tools
