// systemd/envmapd.toml.example, as shipped, passes --check-config; and with its commented hardware
// sections enabled it still does (so the documentation of [gpio] and [camera] is valid TOML).
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "kiosk/config_file.h"
#include "kiosk_test_support.h"

using namespace envmap::kiosk;

namespace {
std::string example_path() { return (kiosk_test::source_dir() / "systemd" / "envmapd.toml.example").string(); }

// A configuration file of `text`, written in a fresh directory `dir_name`, and what check_config
// reports of it: the tests of broken files need both, since the report names the file's path.
struct CheckedFile {
  std::string path;
  ConfigCheck check;
};
CheckedFile check_file(const std::string& dir_name, const std::string& text) {
  const std::string path = (kiosk_test::fresh_dir(dir_name) / "bad.toml").string();
  std::ofstream(path) << text;
  return {path, check_config(path)};
}
}  // namespace

TEST(ConfigExample, PassesTheCheck) {
  const ConfigCheck check = check_config(example_path());
  EXPECT_TRUE(check.ok) << check.report;
  EXPECT_NE(check.report.find(": OK"), std::string::npos);
  EXPECT_NE(check.report.find("gpio: off"), std::string::npos) << check.report;
  EXPECT_NE(check.report.find("camera: off"), std::string::npos) << check.report;
}

TEST(ConfigExample, CommentedHardwareSectionsAreValidToo) {
  std::ifstream in(example_path());
  std::stringstream text;
  text << in.rdbuf();
  // Uncomment "# [gpio]", "# chip = ...", ...: every "# " line after the hardware marker whose
  // content looks like TOML (a header, key = value, or a blank comment line).
  std::string body = text.str();
  const size_t from = body.find("# [gpio]");
  ASSERT_NE(from, std::string::npos);
  std::string tail = body.substr(from);
  tail = std::regex_replace(tail, std::regex("^# ?", std::regex::multiline), "");
  const std::string enabled = body.substr(0, from) + tail;
  envmap::Result<Config> c = parse_config(enabled, "example-enabled");
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_TRUE(c->gpio);
  ASSERT_TRUE(c->camera);
  EXPECT_EQ(c->gpio->inputs.at(0).action, GpioAction::NextPose);
  EXPECT_EQ(c->camera->faces.size(), 5u);
  EXPECT_NE(describe_config(c.value()).find("camera: the first camera, fisheye-upper-hemisphere"), std::string::npos);
}

TEST(ConfigCheck, ReportsErrorsForABrokenFile) {
  const auto [path, check] = check_file("check", "[atlas]\nlayout = \"4x4\"\n");
  EXPECT_FALSE(check.ok);
  EXPECT_NE(check.report.find(path + ":2:"), std::string::npos) << check.report;
  EXPECT_NE(check.report.find("atlas.layout: expected one of \"3x2\", \"6x1\" or \"cross\", got \"4x4\""),
            std::string::npos)
      << check.report;
}

// The schema reads keys in its own order (face_size before gutter, scene before atlas...); the report
// lists them as the file has them, so a person fixes them top to bottom.
TEST(ConfigCheck, ErrorsAreListedInTheFilesOrder) {
  const auto [path, check] = check_file("check-order", "[atlas]\ngutter = 0\nface_size = -3\n[scene]\nnonsense = 1\n");
  EXPECT_FALSE(check.ok);
  const size_t gutter = check.report.find(path + ":2:"), face = check.report.find(path + ":3:"),
               nonsense = check.report.find(path + ":5:");
  ASSERT_NE(gutter, std::string::npos) << check.report;
  ASSERT_NE(face, std::string::npos) << check.report;
  ASSERT_NE(nonsense, std::string::npos) << check.report;
  EXPECT_LT(gutter, face) << check.report;
  EXPECT_LT(face, nonsense) << check.report;
}

TEST(ConfigCheck, OverridesAreChecked) {
  const ConfigCheck check = check_config(example_path(), {{"atlas.gutter", "1000"}});
  EXPECT_FALSE(check.ok);
  EXPECT_NE(check.report.find("command line: atlas.gutter"), std::string::npos) << check.report;
}
