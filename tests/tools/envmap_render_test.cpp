// Runs the envmap-render binary itself (ENVMAP_RENDER_BINARY, set by tests/CMakeLists.txt): exit codes,
// the PNG it writes, the report line and the UV buffer summary.
#include <gtest/gtest.h>
#include "geometry/cube_face.h"
#include "geometry/scene.h"

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/image.h"
#include "geometry/mesh_builtin.h"
#include "gl/context.h"
#include "io/file_bytes.h"

namespace envmap {
namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

class EnvmapRender : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "envmap_render_test.XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Runs the tool with `args` (shell words; the temp dir has no characters that need quoting).
  ToolRun run(const std::string& args) const {
    const fs::path err_file = dir_ / "stderr.txt";
    const std::string cmd = "'" ENVMAP_RENDER_BINARY "' " + args + " 2>'" + err_file.string() + "'";
    ToolRun r;
    FILE* pipe = popen(cmd.c_str(), "r");
    if (pipe == nullptr) return r;
    std::array<char, 4096> buf{};
    size_t n = 0;
    while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
    const int status = pclose(pipe);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream err(err_file);
    std::ostringstream ss;
    ss << err.rdbuf();
    r.err = ss.str();
    return r;
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

// The summary's "  label   value" rows, by label.
std::map<std::string, long long> summary_rows(const std::string& out) {
  std::map<std::string, long long> rows;
  std::istringstream in(out);
  std::string line;
  bool in_summary = false;
  while (std::getline(in, line)) {
    if (line.rfind("uv buffer:", 0) == 0) {
      in_summary = true;
      continue;
    }
    if (!in_summary || line.rfind("  ", 0) != 0) continue;
    const size_t last_space = line.find_last_of(' ');
    const std::string value = line.substr(last_space + 1);
    std::string label = line.substr(2, last_space - 2);
    label.erase(label.find_last_not_of(' ') + 1);
    rows[label] = std::stoll(value);
  }
  return rows;
}

void expect_consistent_summary(const std::map<std::string, long long>& rows, const std::string& out) {
  for (const char* label :
       {"triangles in", "culled", "single-face", "clipped", "subdivided", "depth-limited", "triangles out",
        "vertices out", "face +X", "face -X", "face +Y", "face -Y", "face +Z", "face -Z"})
    ASSERT_EQ(rows.count(label), 1u) << "no row '" << label << "' in:\n" << out;
  long long per_face = 0;
  for (const char* f : {"face +X", "face -X", "face +Y", "face -Y", "face +Z", "face -Z"}) per_face += rows.at(f);
  EXPECT_EQ(per_face, rows.at("triangles out")) << out;
  EXPECT_GT(rows.at("triangles out"), 0) << out;
  EXPECT_GT(rows.at("vertices out"), 0) << out;
  EXPECT_LE(rows.at("culled"), rows.at("triangles in")) << out;
}

TEST_F(EnvmapRender, RaytraceWritesPngsReportAndUvSummary) {
  const ToolRun r = run("--size 64 --face-size 64 --out " + path("frame.png") + " --reference-out " + path("ref.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("mode=raytrace box=0 size=64x64 backend=cpu psnr_db=inf max_abs=0 pixels=", 0), 0u) << r.out;
  for (const char* name : {"frame.png", "ref.png"}) {
    Result<Image> png = read_png(path(name));
    ASSERT_TRUE(png.ok()) << png.error().message;
    EXPECT_EQ(png->width, 64);
    EXPECT_EQ(png->height, 64);
  }
  EXPECT_NE(r.out.find("uv buffer: layout=3x2 face_size=64 gutter=2 cull=off box=off"), std::string::npos) << r.out;
  const auto rows = summary_rows(r.out);
  expect_consistent_summary(rows, r.out);
  // The GL modes' mirror: the default sphere tessellation.
  Result<Mesh> sphere = make_uv_sphere_with_triangles(4000);
  ASSERT_TRUE(sphere.ok());
  EXPECT_EQ(rows.at("triangles in"), static_cast<long long>(sphere->triangle_count())) << r.out;
  EXPECT_EQ(rows.at("culled"), 0) << r.out;
}

TEST_F(EnvmapRender, MaxDirectionErrorRefinesTheUvBuffer) {
  const ToolRun plain = run("--size 32 --face-size 64");
  const ToolRun refined = run("--size 32 --face-size 64 --max-direction-error 0.1");
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  ASSERT_EQ(refined.exit_code, 0) << refined.err;
  EXPECT_NE(refined.out.find(" max_direction_error=0.1\n"), std::string::npos) << refined.out;
  EXPECT_NE(
      refined.out.find("\nuv direction error (texels, 64 random points per triangle, area-weighted): affine mean "),
      std::string::npos)
      << refined.out;
  const auto rows = summary_rows(refined.out);
  expect_consistent_summary(rows, refined.out);
  EXPECT_EQ(summary_rows(plain.out).at("refined"), 0) << plain.out;
  EXPECT_GT(rows.at("refined"), rows.at("triangles in")) << refined.out;
  EXPECT_GT(rows.at("triangles out"), summary_rows(plain.out).at("triangles out")) << refined.out;
  EXPECT_EQ(run("--max-direction-error -1").exit_code, 2);
}

// Both references on the report line, traced with --reference-samples N x N rays per pixel; the
// raytrace frame is the supersampled trace of the real room.
TEST_F(EnvmapRender, ReportsBothReferencesAndTheirSamples) {
  const ToolRun one = run("--size 32 --face-size 32 --reference-samples 1 --out " + path("one.png"));
  const ToolRun four = run("--size 32 --face-size 32 --reference-samples 4 --out " + path("four.png"));
  ASSERT_EQ(one.exit_code, 0) << one.err;
  ASSERT_EQ(four.exit_code, 0) << four.err;
  for (const ToolRun* r : {&one, &four}) {
    EXPECT_NE(r->out.find(" psnr_db=inf max_abs=0 pixels="), std::string::npos) << r->out;
    EXPECT_NE(r->out.find(" psnr_distant_db="), std::string::npos) << r->out;
    EXPECT_NE(r->out.find(" max_abs_distant="), std::string::npos) << r->out;
    EXPECT_NE(r->out.find(" frame_ms="), std::string::npos) << r->out;
  }
  EXPECT_NE(one.out.find(" ref_samples=1 "), std::string::npos) << one.out;
  EXPECT_NE(four.out.find(" ref_samples=4 "), std::string::npos) << four.out;
  EXPECT_NE(read_png(path("one.png")).value().rgba, read_png(path("four.png")).value().rgba);
  for (const char* bad : {"--reference-samples 0", "--reference-samples 9", "--reference-samples x"}) {
    const ToolRun r = run(bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("--reference-samples"), std::string::npos) << r.err;
  }
}

TEST_F(EnvmapRender, RaytraceIgnoresTheGlBackend) {
  // egl-gbm fails on a machine without a DRM node; raytrace must not even try it.
  const ToolRun r = run("--size 16x12 --face-size 16 --backend egl-gbm");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("mode=raytrace box=0 size=16x12 backend=cpu", 0), 0u) << r.out;
}

TEST_F(EnvmapRender, SummaryFollowsLayoutCullingBoxAndTessellation) {
  const ToolRun r = run("--size 8 --face-size 32 --gutter 1 --layout cross --cull --box --sphere-triangles 500");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mode=raytrace box=1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("uv buffer: layout=cross face_size=32 gutter=1 cull=on box=on atlas=136x102"), std::string::npos)
      << r.out;
  const auto rows = summary_rows(r.out);
  expect_consistent_summary(rows, r.out);
  Result<Mesh> sphere = make_uv_sphere_with_triangles(500);
  ASSERT_TRUE(sphere.ok());
  EXPECT_EQ(rows.at("triangles in"), static_cast<long long>(sphere->triangle_count())) << r.out;
  EXPECT_GT(rows.at("culled"), 0) << r.out;  // about half the sphere faces away from the eye
}

TEST_F(EnvmapRender, AtlasProjRendersWithGl) {
  const ToolRun r = run("--mode atlas-proj --size 64 --face-size 64 --out " + path("atlas.png"));
  if (r.exit_code != 0) {
    Result<std::unique_ptr<gl::Context>> ctx = gl::create_context({});
    if (!ctx) GTEST_SKIP() << "no GL backend: " << ctx.error().message;
    FAIL() << "exit " << r.exit_code << " although a GL context exists: " << r.err;
  }
  // The default preset (balanced) projects onto the room's box: the scene is the room it was captured in.
  EXPECT_EQ(r.out.rfind("mode=atlas-proj box=1 size=64x64 backend=", 0), 0u) << r.out;
  EXPECT_NE(r.out.find(" samples=2 "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" psnr_db="), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("backend=cpu"), std::string::npos) << r.out;
  Result<Image> png = read_png(path("atlas.png"));
  ASSERT_TRUE(png.ok()) << png.error().message;
  EXPECT_EQ(png->width, 64);
  EXPECT_EQ(png->height, 64);
  expect_consistent_summary(summary_rows(r.out), r.out);
}

TEST_F(EnvmapRender, HelpListsEveryOptionWithDefaults) {
  const ToolRun r = run("--help");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* opt : {"--mode",
                          "--backend",
                          "--box",
                          "--size",
                          "--width",
                          "--height",
                          "--eye",
                          "--target",
                          "--up",
                          "--fov",
                          "--face-size",
                          "--gutter",
                          "--mipmaps",
                          "--layout",
                          "--cull",
                          "--no-cull",
                          "--sphere-triangles",
                          "--out",
                          "--reference-out",
                          "--reference-samples"})
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt << " missing from:\n" << r.out;
  for (const char* def : {"=raytrace", "=auto", "=512", "=0.6,1.2,3.2", "=50", "=256", "=2", "=3x2", "=4000"})
    EXPECT_NE(r.out.find(def), std::string::npos) << "default " << def << " missing from:\n" << r.out;
}

TEST_F(EnvmapRender, UnknownOptionIsAUsageError) {
  const ToolRun r = run("--no-such-option");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("--no-such-option"), std::string::npos) << r.err;
}

TEST_F(EnvmapRender, BadValuesAreUsageErrorsNamingTheOption) {
  const struct {
    const char* args;
    const char* names;
  } cases[] = {
      {"--width 0", "--width"},
      {"--size 0x3", "--size"},
      {"--layout 9x9", "--layout"},
      {"--mode phong", "--mode"},
      {"--eye 1,2", "--eye"},
      {"--eye 1,x,2", "--eye"},
      {"--fov 180", "--fov"},
      {"--face-size 4 --gutter 10", "gutter"},
      {"--mode spheremap --box", "--box"},
      {"--eye 0,0,0", "eye"},
      {"--size 8 --width 4", "--size"},
      {"--cull --no-cull", "--cull"},
  };
  for (const auto& c : cases) {
    const ToolRun r = run(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args << ": " << r.out;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << c.args << ": " << r.err;
  }
}

TEST_F(EnvmapRender, RuntimeFailuresExitWithOne) {
  ToolRun r = run("--size 8 --face-size 8 --eye 9,0,0");  // outside the room
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("eye"), std::string::npos) << r.err;
  r = run("--size 8 --face-size 8 --out " + path("no-such-dir/x.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no-such-dir"), std::string::npos) << r.err;
}

// The walls written out as six face files and read back through --env-faces give the very frame of
// the built-in room (for the default cube room wall F is face F texel for texel).
TEST_F(EnvmapRender, EnvironmentFacesReplaceTheWalls) {
  const std::array<Image, 6> walls = make_wall_textures(16);
  std::string list;
  for (CubeFace f : kAllCubeFaces) {
    const std::string file = path("face" + std::to_string(face_index(f)) + ".png");
    ASSERT_TRUE(write_png(file, walls[static_cast<size_t>(face_index(f))]));
    list += (list.empty() ? "" : ",") + file;
  }
  const ToolRun builtin = run("--size 24 --face-size 16 --out " + path("a.png"));
  const ToolRun user = run("--size 24 --face-size 16 --env-faces " + list + " --out " + path("b.png"));
  ASSERT_EQ(builtin.exit_code, 0) << builtin.err;
  ASSERT_EQ(user.exit_code, 0) << user.err;
  EXPECT_EQ(read_png(path("a.png")).value().rgba, read_png(path("b.png")).value().rgba);
  // A missing file is a runtime error naming it; --env-layout alone is a usage error.
  const ToolRun missing = run("--size 8 --face-size 8 --env-image " + path("nope.png"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nope.png"), std::string::npos) << missing.err;
  EXPECT_EQ(run("--size 8 --env-layout auto").exit_code, 2);
}

// The sample HDR sky (envmap-sky) as an environment: it renders, its exposure in stops brightens or
// darkens the frame, and broken or unsupported files are runtime errors naming the file and why.
TEST_F(EnvmapRender, HdrPanoramasRenderWithAnExposure) {
  const std::string sky = path("sky.hdr");
  const std::string make = "'" ENVMAP_SKY_BINARY "' --width 128 --out " + sky;
  FILE* pipe = popen(make.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::array<char, 512> line{};
  const std::string said = fgets(line.data(), static_cast<int>(line.size()), pipe) ? line.data() : "";
  ASSERT_EQ(pclose(pipe), 0);
  EXPECT_NE(said.find("128x64 Radiance HDR, brightest value 2"), std::string::npos) << said;  // the sun: 20000

  auto mean = [](const Image& img) {
    double sum = 0;
    for (size_t i = 0; i < img.rgba.size(); i += 4) sum += img.rgba[i] + img.rgba[i + 1] + img.rgba[i + 2];
    return sum / static_cast<double>(img.rgba.size());
  };
  const std::string common = "--mode raytrace --no-compare --size 32 --face-size 16 --env-equirect " + sky;
  const ToolRun dark = run(common + " --env-exposure -2 --out " + path("dark.png"));
  const ToolRun plain = run(common + " --out " + path("plain.png"));
  const ToolRun bright = run(common + " --env-exposure 2 --out " + path("bright.png"));
  ASSERT_EQ(dark.exit_code, 0) << dark.err;
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  ASSERT_EQ(bright.exit_code, 0) << bright.err;
  const double d = mean(read_png(path("dark.png")).value()), p = mean(read_png(path("plain.png")).value()),
               b = mean(read_png(path("bright.png")).value());
  EXPECT_LT(d + 10, p);
  EXPECT_LT(p + 10, b);

  // A cut file, a file of no known format, an exposure out of range, an exposure with no file.
  {
    const std::vector<uint8_t> bytes = io::read_file_bytes(sky).value();
    std::ofstream(path("cut.hdr"), std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size() / 2));
    std::ofstream(path("text.exr"), std::ios::binary) << "not an image";
  }
  const ToolRun cut = run(common.substr(0, common.find(sky)) + path("cut.hdr"));
  EXPECT_EQ(cut.exit_code, 1);
  EXPECT_NE(cut.err.find(path("cut.hdr") + ": Radiance HDR: truncated"), std::string::npos) << cut.err;
  const ToolRun text = run(common.substr(0, common.find(sky)) + path("text.exr"));
  EXPECT_EQ(text.exit_code, 1);
  EXPECT_NE(text.err.find(path("text.exr") + ": not a PNG, JPEG, Radiance HDR or OpenEXR file"), std::string::npos)
      << text.err;
  const ToolRun high = run(common + " --env-exposure 17");
  EXPECT_EQ(high.exit_code, 2);
  EXPECT_NE(high.err.find("--env-exposure"), std::string::npos) << high.err;
  EXPECT_EQ(run("--size 8 --env-exposure 1").exit_code, 2);
}

}  // namespace
}  // namespace envmap
