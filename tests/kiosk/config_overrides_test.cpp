// Command-line overrides: same keys and checks as the file, flags win.
#include <gtest/gtest.h>

#include "kiosk/config_file.h"

using namespace envmap;
using namespace envmap::kiosk;

TEST(ConfigOverrides, FlagsOverrideTheFile) {
  Result<Config> c = parse_config("[atlas]\nface_size = 512\n[gl]\nbackend = \"auto\"\n", "f.toml");
  ASSERT_TRUE(c.ok());
  ConfigOverrides o;
  ASSERT_TRUE(add_override(o, "atlas.face_size=256").ok());
  ASSERT_TRUE(add_override(o, "gl.backend=osmesa").ok());  // a bare word is a string
  ASSERT_TRUE(add_override(o, "tcp.enabled=true").ok());
  ASSERT_TRUE(add_override(o, "scene.pose.eye=[0, 1, 4]").ok());
  Status st = apply_overrides(c.value(), o);
  ASSERT_TRUE(st.ok()) << st.error().message;
  EXPECT_EQ(c->atlas.face_size, 256);
  EXPECT_EQ(c->gl.backend, "osmesa");
  EXPECT_TRUE(c->tcp.enabled);
  EXPECT_EQ(c->scene.pose.eye, glm::vec3(0, 1, 4));
}

TEST(ConfigOverrides, ErrorsNameTheOverride) {
  Config c;
  Status st = apply_overrides(c, {{"atlas.face_size", "huge"}});
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("command line: atlas.face_size: expected an integer"), std::string::npos)
      << st.error().message;
  st = apply_overrides(c, {{"atlas.facesize", "3"}});
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("atlas.facesize: unknown key"), std::string::npos) << st.error().message;
  st = apply_overrides(c, {{"atlas.", "3"}});
  ASSERT_FALSE(st.ok());
}

TEST(ConfigOverrides, ValidationRunsAgain) {
  Config c;
  Status st = apply_overrides(c, {{"tcp.enabled", "true"}, {"tcp.host", "10.0.0.1"}});
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("tcp.host: expected a loopback address"), std::string::npos);
}

TEST(ConfigOverrides, MalformedAssignment) {
  ConfigOverrides o;
  EXPECT_FALSE(add_override(o, "atlas.face_size").ok());
  EXPECT_FALSE(add_override(o, "=3").ok());
}

TEST(ConfigOverrides, NamingAHardwareSectionEnablesIt) {
  Config c;
  ASSERT_FALSE(c.camera);
  Status st = apply_overrides(c, {{"camera.refresh_hz", "5"}});
  ASSERT_TRUE(st.ok()) << st.error().message;
  ASSERT_TRUE(c.camera);
  EXPECT_DOUBLE_EQ(c.camera->refresh_hz, 5.0);
}
