// The configuration file: defaults, every section, and errors that name key, line and expectation.
#include <gtest/gtest.h>

#include "kiosk/config_file.h"

using namespace envmap;
using namespace envmap::kiosk;

namespace {

Config parse_ok(std::string_view text) {
  Result<Config> c = parse_config(text, "test.toml");
  EXPECT_TRUE(c.ok()) << (c.ok() ? "" : c.error().message);
  return c.ok() ? c.value() : Config{};
}

std::string parse_error(std::string_view text) {
  Result<Config> c = parse_config(text, "test.toml");
  EXPECT_FALSE(c.ok());
  return c.ok() ? "" : c.error().message;
}

// The error tests differ only in the text and in what its message must say: `text` is refused, with a
// message that contains every one of `parts` (the file and line, the key, what was expected, what came).
void expect_error_says(std::string_view text, std::initializer_list<std::string_view> parts) {
  const std::string e = parse_error(text);
  for (std::string_view part : parts)
    EXPECT_NE(e.find(part), std::string::npos) << "no \"" << part << "\" in the error for\n" << text << "\n:\n" << e;
}

}  // namespace

TEST(ConfigParse, EmptyFileGivesDefaultsAndNoHardware) {
  const Config c = parse_ok("");
  EXPECT_EQ(c.sockets.unix_path, "/run/envmapd/envmapd.sock");
  EXPECT_EQ(c.sockets.mode, 0660u);
  EXPECT_FALSE(c.tcp.enabled);
  EXPECT_EQ(c.tcp.host, "127.0.0.1");
  EXPECT_EQ(c.gl.backend, "auto");
  EXPECT_EQ(c.atlas.face_size, 256);
  EXPECT_EQ(c.atlas.arrangement, AtlasArrangement::Grid3x2);
  EXPECT_FALSE(c.limits.max_frame_bytes.has_value());
  EXPECT_TRUE(std::holds_alternative<UvSphereParams>(c.scene.mesh));
  EXPECT_FALSE(c.gpio.has_value());    // no section: the daemon never touches libgpiod
  EXPECT_FALSE(c.camera.has_value());  // no section: no CameraManager
}

TEST(ConfigParse, EverySection) {
  const Config c = parse_ok(R"(
[sockets]
unix_path = "/tmp/e.sock"
mode = 0o600
group = "kiosk"
[tcp]
enabled = true
port = 9000
[gl]
backend = "osmesa"
[atlas]
face_size = 256
gutter = 4
layout = "cross"
[limits]
max_frame_bytes = 1048576
max_clients = 8
[scene]
mesh = "torus"
room = false
[scene.params]
minor_radius = 0.3
major_segments = 48
[scene.pose]
eye = [1, 2, 3]
fov_deg = 60
[[presets]]
name = "a"
eye = [0, 0, 5]
[[presets]]
name = "b"
eye = [5, 0, 0]
[gpio]
chip = "gpiochip0"
[[gpio.inputs]]
line = 17
active_low = true
debounce_ms = 50
action = "next-pose"
[[gpio.inputs]]
line = 18
action = "reload-environment"
[[gpio.outputs]]
line = 27
mode = "rendering"
[camera]
mode = "single-face"
faces = ["+Z"]
refresh_hz = 2
)");
  EXPECT_EQ(c.sockets.unix_path, "/tmp/e.sock");
  EXPECT_EQ(c.sockets.mode, 0600u);
  EXPECT_EQ(c.sockets.group, "kiosk");
  EXPECT_TRUE(c.tcp.enabled);
  EXPECT_EQ(c.tcp.port, 9000);
  EXPECT_EQ(c.gl.backend, "osmesa");
  EXPECT_EQ(c.atlas.face_size, 256);
  EXPECT_EQ(c.atlas.gutter, 4);
  EXPECT_EQ(c.atlas.arrangement, AtlasArrangement::HorizontalCross);
  EXPECT_EQ(c.limits.max_frame_bytes, 1048576u);
  EXPECT_EQ(c.limits.max_clients, 8u);
  ASSERT_TRUE(std::holds_alternative<TorusParams>(c.scene.mesh));
  EXPECT_FLOAT_EQ(std::get<TorusParams>(c.scene.mesh).minor_radius, 0.3f);
  EXPECT_EQ(std::get<TorusParams>(c.scene.mesh).major_segments, 48);
  EXPECT_FALSE(c.scene.room);
  EXPECT_EQ(c.scene.pose.eye, glm::vec3(1, 2, 3));
  EXPECT_FLOAT_EQ(c.scene.pose.fov_deg, 60.0f);
  ASSERT_EQ(c.presets.size(), 2u);
  EXPECT_EQ(c.presets[1].name, "b");
  ASSERT_TRUE(c.gpio.has_value());
  ASSERT_EQ(c.gpio->inputs.size(), 2u);
  EXPECT_EQ(c.gpio->inputs[0].line, 17u);
  EXPECT_TRUE(c.gpio->inputs[0].active_low);
  EXPECT_EQ(c.gpio->inputs[0].debounce_ms, 50u);
  EXPECT_EQ(c.gpio->inputs[0].action, GpioAction::NextPose);
  EXPECT_EQ(c.gpio->inputs[1].debounce_ms, 30u);
  EXPECT_EQ(c.gpio->outputs[0].mode, GpioOutputMode::Rendering);
  ASSERT_TRUE(c.camera.has_value());
  EXPECT_EQ(c.camera->mode, CameraMode::SingleFace);
  ASSERT_EQ(c.camera->faces.size(), 1u);
  EXPECT_EQ(c.camera->faces[0], CubeFace::PosZ);
  EXPECT_DOUBLE_EQ(c.camera->refresh_hz, 2.0);
}

TEST(ConfigErrors, UnknownKeyNamesKeyLineAndTheKnownKeys) {
  expect_error_says("[atlas]\nface_size = 256\nfacesize = 128\n",
                    {"test.toml:3:1: atlas.facesize: unknown key", "face_size, gutter, layout"});
}

TEST(ConfigParse, TheStateDirectoryIsAnAbsolutePath) {
  EXPECT_EQ(parse_ok("").state.directory, "") << "empty: $STATE_DIRECTORY, else none";
  EXPECT_EQ(parse_ok("[state]\ndirectory = \"/var/lib/kiosk\"\n").state.directory, "/var/lib/kiosk");
  expect_error_says("[state]\ndirectory = \"var/lib\"\n", {"test.toml:2:", "state.directory", "absolute"});
}

TEST(ConfigErrors, UnknownSection) { expect_error_says("\n[gpu]\nx = 1\n", {"test.toml:2:", "gpu: unknown key"}); }

TEST(ConfigErrors, WrongTypeSaysWhatWasExpectedAndWhatCame) {
  expect_error_says("[atlas]\nface_size = \"big\"\n",
                    {"test.toml:2:", "atlas.face_size: expected an integer in [1, 8192], got \"big\""});
}

TEST(ConfigErrors, OutOfRange) {
  expect_error_says("[atlas]\nface_size = 100000\n", {"atlas.face_size: expected an integer in [1, 8192], got 100000"});
}

TEST(ConfigErrors, BadEnumListsTheChoices) {
  expect_error_says("[gl]\nbackend = \"vulkan\"\n",
                    {"test.toml:2:", "gl.backend: expected one of \"auto\"", "got \"vulkan\""});
}

TEST(ConfigErrors, SyntaxErrorHasLineAndColumn) {
  expect_error_says("[atlas]\nface_size = = 3\n", {"test.toml:2:", "TOML syntax error"});
}

TEST(ConfigErrors, AllErrorsAtOnceOnePerLine) {
  const std::string e = parse_error("[atlas]\nface_size = 0\ngutter = -1\n[tcp]\nport = 0\n");
  EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), 2) << e;  // three errors
}

TEST(ConfigErrors, MissingRequiredKeyPointsAtItsTable) {
  expect_error_says("[gpio]\nchip = \"gpiochip0\"\n\n[[gpio.inputs]]\nline = 4\n",
                    {"test.toml:4:", "gpio.inputs[0].action: missing"});
}

TEST(ConfigErrors, GpioWithoutChipOrLines) {
  expect_error_says("[gpio]\nconsumer = \"x\"\n", {"test.toml:1:", "gpio.chip: missing", "at least one"});
}

TEST(ConfigErrors, DuplicateGpioLine) {
  expect_error_says(
      "[gpio]\nchip = \"c\"\n[[gpio.inputs]]\nline = 3\naction = \"next-scene\"\n[[gpio.outputs]]\nline = 3\nmode = "
      "\"heartbeat\"\n",
      {"test.toml:7:1: gpio.outputs[0].line: line 3 is used twice"});
}

TEST(ConfigErrors, ParamsOfTheWrongMesh) {
  expect_error_says("[scene]\nmesh = \"icosphere\"\n[scene.params]\nrings = 3\n",
                    {"test.toml:4:1: scene.params.rings: unknown key (scene.params takes level, radius)"});
}

TEST(ConfigErrors, CameraFacesAgainstMode) {
  expect_error_says("[camera]\nfaces = [\"-Y\"]\n", {"test.toml:2:", "camera.faces: -Y lies below the horizon"});
  expect_error_says("[camera]\nmode = \"single-face\"\nfaces = [\"+X\", \"+Z\"]\n",
                    {"camera.faces: expected exactly one face"});
  expect_error_says("[camera]\nfaces = [\"+X\", \"up\"]\n", {"camera.faces[1]: expected one of \"+X\""});
}

TEST(ConfigErrors, RemoteTcpNeedsAllowRemote) {
  expect_error_says("[tcp]\nenabled = true\nhost = \"0.0.0.0\"\n",
                    {"test.toml:3:", "tcp.host: expected a loopback address"});
  parse_ok("[tcp]\nenabled = true\nhost = \"0.0.0.0\"\nallow_remote = true\n");
}

TEST(ConfigErrors, DegeneratePose) {
  expect_error_says("[scene.pose]\neye = [0, 3, 0]\n", {"scene.pose.up: expected an up vector not parallel"});
}

TEST(ConfigErrors, SocketModeAsStringOrOctal) {
  EXPECT_EQ(parse_ok("[sockets]\nmode = \"0640\"\n").sockets.mode, 0640u);
  expect_error_says("[sockets]\nmode = \"rw\"\n", {"sockets.mode: expected an octal mode"});
}

TEST(ConfigLoad, MissingFileNamesThePath) {
  Result<Config> c = load_config("/nonexistent/envmapd.toml");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("/nonexistent/envmapd.toml: cannot read"), std::string::npos);
  EXPECT_TRUE(load_config_if_present("/nonexistent/envmapd.toml").ok());
}

// scene.environment_exposure: stops for uploaded HDR environments, the range of --env-exposure.
TEST(ConfigParse, EnvironmentExposureInStops) {
  EXPECT_EQ(parse_ok("").scene.environment_exposure, 0.0f);
  EXPECT_EQ(parse_ok("[scene]\nenvironment_exposure = -2.5\n").scene.environment_exposure, -2.5f);
  EXPECT_EQ(parse_ok("[scene]\nenvironment_exposure = 16\n").scene.environment_exposure, 16.0f);
  expect_error_says("[scene]\nenvironment_exposure = 17.0\n",
                    {"test.toml:2:", "scene.environment_exposure: expected a number in [-16, 16], got 17"});
}
