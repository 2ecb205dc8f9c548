// envmapctl's exit codes and outputs, which scripts rely on: 0 ok, 1 daemon error, 2 usage,
// 3 cannot connect (client/README.md).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "client_test_support.h"
#include "geometry/image.h"
#include "io/hdr_image.h"

namespace envmapd {
namespace {

struct CtlResult {
  int status = -1;
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Runs envmapctl with `args` (shell words, already quoted where needed) and `env` set for it.
CtlResult envmapctl(const testing::TempDir& dir, const std::string& args,
                    const std::vector<std::pair<std::string, std::string>>& env = {}) {
  const std::string out = dir.file("stdout"), err = dir.file("stderr");
  std::string assignments;
  for (const auto& [name, value] : env) assignments += name + "='" + value + "' ";
  const std::string command =
      "env " + assignments + std::string(ENVMAPCTL_BINARY) + " " + args + " >" + out + " 2>" + err;
  const int raw = std::system(command.c_str());
  return CtlResult{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
}

TEST(Envmapctl, HelpAndUsageErrors) {
  testing::TempDir dir;
  for (const char* cmd :
       {"--help", "render --help", "uvs --help", "upload-faces --help", "upload-env --help", "upload-mesh --help",
        "stats --help", "resources --help", "ping --help", "info --help", "atlas --help"}) {
    const CtlResult r = envmapctl(dir, cmd);
    EXPECT_EQ(r.status, 0) << cmd;
    EXPECT_FALSE(r.out.empty()) << cmd;
  }
  EXPECT_EQ(envmapctl(dir, "").status, 2);
  EXPECT_EQ(envmapctl(dir, "no-such-command").status, 2);
  EXPECT_EQ(envmapctl(dir, "render").status, 2);  // -o is required
  EXPECT_EQ(envmapctl(dir, "render -o x.png --mode nonsense").status, 2);
  EXPECT_EQ(envmapctl(dir, "ping --tcp nonsense").status, 2);
  EXPECT_EQ(envmapctl(dir, "upload-faces a b c").status, 2);
}

TEST(Envmapctl, NoDaemonExitsThree) {
  testing::TempDir dir;
  const CtlResult r = envmapctl(dir, "--socket " + dir.file("absent.sock") + " ping");
  EXPECT_EQ(r.status, 3);
  EXPECT_NE(r.err.find("cannot connect"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
}

TEST(Envmapctl, VersionOnStdout) {
  testing::TempDir dir;
  const CtlResult r = envmapctl(dir, "--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, std::string("envmapctl ") + ENVMAPD_VERSION + "\n");
}

// Without --socket a client tries the user's daemon, then the system service's socket; when neither
// answers it says which it tried (an XDG_RUNTIME_DIR without a daemon must not hide the system one).
TEST(Envmapctl, DefaultSocketsAreTriedInOrderAndNamed) {
  testing::TempDir dir;
  if (::access("/run/envmapd/envmapd.sock", F_OK) == 0) GTEST_SKIP() << "a system envmapd runs here";
  const CtlResult x = envmapctl(dir, "ping", {{"XDG_RUNTIME_DIR", dir.path()}});
  EXPECT_EQ(x.status, 3);
  const size_t user = x.err.find(dir.file("envmapd.sock")), system = x.err.find("/run/envmapd/envmapd.sock");
  EXPECT_NE(user, std::string::npos) << x.err;
  EXPECT_NE(system, std::string::npos) << x.err;
  EXPECT_LT(user, system) << "the user's socket first: " << x.err;
}

class EnvmapctlDaemon : public testing::SharedDaemonTest {
 protected:
  CtlResult run(const std::string& args) { return envmapctl(dir_, "--socket " + daemon_->socket() + " " + args); }

  testing::TempDir dir_;
};

TEST_F(EnvmapctlDaemon, PingStatsAndInfo) {
  EXPECT_EQ(run("ping").status, 0);
  const CtlResult stats = run("stats");
  EXPECT_EQ(stats.status, 0);
  EXPECT_NE(stats.out.find("frames_rendered "), std::string::npos);
  const CtlResult info = run("info");
  EXPECT_EQ(info.status, 0);
  EXPECT_NE(info.out.find("protocol_version "), std::string::npos);
}

TEST_F(EnvmapctlDaemon, ResourcesPrintsEveryFieldOrSaysItNeedsVersionTwo) {
  const bool v1 = run("info").out.find("protocol_version 1\n") != std::string::npos;
  const CtlResult r = run("resources");
  if (v1) {  // a daemon that speaks only version 1: the client refuses locally
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("needs protocol version 2"), std::string::npos) << r.err;
    return;
  }
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream lines(r.out);
  std::vector<std::string> names;
  for (std::string name, value; lines >> name >> value;) {
    names.push_back(name);
    EXPECT_EQ(value.find_first_not_of("0123456789"), std::string::npos) << name << " " << value;
  }
  ASSERT_EQ(names.size(), 21u) << r.out;
  EXPECT_EQ(names.front(), "memory_budget");
  EXPECT_EQ(names[11], "clients_connected");
  EXPECT_EQ(names.back(), "idle_timeout_ms");
}

TEST_F(EnvmapctlDaemon, RendersAPngFile) {
  for (const char* delivery : {"", "--memfd"}) {
    const std::string png = dir_.file("frame.png");
    const CtlResult r = run("render -o " + png + " --width 80 --height 60 " + delivery);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.err, "");  // a version 2 memfd frame is released without a warning
    envmap::Result<envmap::Image> image = envmap::read_png(png);
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(image->width, 80);
    EXPECT_EQ(image->height, 60);
  }
}

TEST_F(EnvmapctlDaemon, AtlasWritesThePngItsLinesDescribe) {
  for (const char* delivery : {"", "--memfd"}) {
    const std::string png = dir_.file("atlas.png");
    const CtlResult r = run("atlas -o " + png + " " + delivery);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.err, "");  // a memfd atlas is released without a warning
    std::istringstream lines(r.out);
    std::map<std::string, std::string> fields;
    for (std::string name, value; lines >> name >> value;) fields[name] = value;
    envmap::Result<envmap::Image> image = envmap::read_png(png);
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(std::to_string(image->width), fields["width"]);
    EXPECT_EQ(std::to_string(image->height), fields["height"]);
    EXPECT_EQ(fields["layout"], "3x2");
    EXPECT_FALSE(fields["environment_generation"].empty());
  }
}

TEST_F(EnvmapctlDaemon, AtlasLevelsHalveTheImageAndPastTheGutterAreRefused) {
  const CtlResult zero = run("atlas -o " + dir_.file("l0.png"));
  ASSERT_EQ(zero.status, 0) << zero.err;
  const CtlResult one = run("atlas --raw --level 1 -o " + dir_.file("l1.rgba"));
  ASSERT_EQ(one.status, 0) << one.err;
  std::map<std::string, std::string> f0, f1;
  std::istringstream l0(zero.out), l1(one.out);
  for (std::string name, value; l0 >> name >> value;) f0[name] = value;
  for (std::string name, value; l1 >> name >> value;) f1[name] = value;
  EXPECT_EQ(f1["level"], "1");
  EXPECT_EQ(f0["level"], "0");
  EXPECT_EQ(f1["face_size"], f0["face_size"]);  // level 0's, what get_uvs names
  EXPECT_EQ(std::stoi(f1["width"]) * 2, std::stoi(f0["width"]));
  EXPECT_EQ(std::stoi(f1["height"]) * 2, std::stoi(f0["height"]));
  EXPECT_EQ(std::filesystem::file_size(dir_.file("l1.rgba")), std::stoull(f1["width"]) * std::stoull(f1["height"]) * 4);
  // The default gutter of 2 has levels 0 and 1 only.
  const CtlResult two = run("atlas --level 2 -o " + dir_.file("l2.png"));
  EXPECT_EQ(two.status, 1);
  EXPECT_NE(two.err.find("limit_exceeded"), std::string::npos) << two.err;
  EXPECT_NE(two.err.find("mip levels 0..1"), std::string::npos) << two.err;
  EXPECT_EQ(run("atlas --level 7 -o " + dir_.file("l7.png")).status, 2);  // past any atlas: usage
}

// Version 3's quality options: a refined UV buffer has more vertices than the daemon's default
// (the fast preset here: refinement off), as has version 4's balanced preset's; a quality a mode
// cannot honour is the daemon's unsupported_mode.
TEST_F(EnvmapctlDaemon, QualityOptionsReachTheDaemon) {
  const auto vertices = [this](const std::string& extra) {
    const CtlResult r = run("uvs -o " + dir_.file("q.bin") + " --face-size 64 " + extra);
    EXPECT_EQ(r.status, 0) << r.err;
    const std::string body = slurp(dir_.file("q.bin"));
    uint32_t n = 0;
    if (body.size() >= 4) std::memcpy(&n, body.data(), 4);
    return n;
  };
  EXPECT_GT(vertices("--max-direction-error 0.1"), vertices(""));
  EXPECT_GT(vertices("--quality balanced"), vertices(""));
  EXPECT_EQ(vertices("--quality balanced --max-direction-error 0"), vertices("--projection box"));
  const CtlResult fine =
      run("render -o " + dir_.file("fine.png") + " --width 64 --height 48 --max-direction-error 0.25 --exact-pose");
  EXPECT_EQ(fine.status, 0) << fine.err;
  const CtlResult traced =
      run("render -o " + dir_.file("ref.png") + " --width 32 --height 24 --mode raytrace --reference-samples 2");
  EXPECT_EQ(traced.status, 0) << traced.err;
  const CtlResult refused = run("render -o " + dir_.file("no.png") + " --width 32 --height 24 --reference-samples 2");
  EXPECT_EQ(refused.status, 1);
  EXPECT_NE(refused.err.find("unsupported_mode"), std::string::npos) << refused.err;
  EXPECT_EQ(run("render -o x.png --reference-samples 9").status, 2) << "outside 1..8: a usage error";
}

TEST_F(EnvmapctlDaemon, DaemonErrorExitsOneWithTheDaemonsMessage) {
  const CtlResult r = run("render -o " + dir_.file("bad.png") + " --width 0");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("daemon error 21 (invalid_field): "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("width"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
}

TEST_F(EnvmapctlDaemon, WritesUvBuffersInEachFormat) {
  const CtlResult bin = run("uvs -o " + dir_.file("u.bin") + " --face-size 64");
  ASSERT_EQ(bin.status, 0) << bin.err;
  const std::string body = slurp(dir_.file("u.bin"));
  ASSERT_GE(body.size(), 128u);
  uint32_t vertices = 0, indices = 0;
  std::memcpy(&vertices, body.data(), 4);
  std::memcpy(&indices, body.data() + 4, 4);
  const auto pad8 = [](size_t n) { return (n + 7) / 8 * 8; };
  EXPECT_EQ(body.size(), 128 + pad8(size_t{vertices} * 48) + pad8(size_t{indices} * 4));

  const CtlResult obj = run("uvs -o " + dir_.file("u.obj") + " --format obj --face-size 64");
  ASSERT_EQ(obj.status, 0) << obj.err;
  const std::string text = slurp(dir_.file("u.obj"));
  EXPECT_NE(text.find("\nvt "), std::string::npos);
  EXPECT_NE(text.find("\nf "), std::string::npos);

  const CtlResult json = run("uvs -o - --format json --face-size 64 --kind projective");
  ASSERT_EQ(json.status, 0) << json.err;
  EXPECT_NE(json.out.find("\"uv_kind\": \"projective\""), std::string::npos);
}

// HDR files as they come: envmapctl reads only their format and size, the daemon decodes and
// tone-maps them (protocol version 2); a cut file is the daemon's image_decode_failed naming the
// reason, a file of no known format or an exposure out of range a usage error.
TEST_F(EnvmapctlDaemon, UploadsHdrEnvironments) {
  auto write = [](const std::string& path, const std::vector<uint8_t>& bytes, size_t keep) {
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(keep));
  };
  std::vector<float> rgb(32 * 24 * 3);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<float>(i % 13) * 0.3f;
  const std::vector<uint8_t> exr = envmap::io::encode_openexr(rgb.data(), 32, 24).value();
  write(dir_.file("cross.exr"), exr, exr.size());
  const CtlResult cross = run("upload-env --layout cross " + dir_.file("cross.exr") + " --exposure -1.5");
  EXPECT_EQ(cross.status, 0) << cross.err;

  std::string faces;
  const std::vector<uint8_t> face = envmap::io::encode_radiance(rgb.data(), 8, 8).value();
  for (int f = 0; f < 6; ++f) {
    write(dir_.file("f" + std::to_string(f) + ".hdr"), face, face.size());
    faces += " " + dir_.file("f" + std::to_string(f) + ".hdr");
  }
  const CtlResult six = run("upload-faces" + faces);
  EXPECT_EQ(six.status, 0) << six.err;

  write(dir_.file("f5.hdr"), face, face.size() - 20);
  const CtlResult cut = run("upload-faces" + faces);
  EXPECT_EQ(cut.status, 1);
  EXPECT_NE(
      cut.err.find("daemon error 40 (image_decode_failed): upload_environment.images[5]: Radiance HDR: truncated"),
      std::string::npos)
      << cut.err;

  write(dir_.file("text.hdr"), {'h', 'i', '\n'}, 3);
  const CtlResult text = run("upload-env --layout 6x1 " + dir_.file("text.hdr"));
  EXPECT_EQ(text.status, 2);
  EXPECT_NE(text.err.find("text.hdr is not a PNG, Radiance HDR or OpenEXR file"), std::string::npos) << text.err;
  EXPECT_EQ(run("upload-env --layout cross " + dir_.file("cross.exr") + " --exposure 20").status, 2);
}

}  // namespace
}  // namespace envmapd
