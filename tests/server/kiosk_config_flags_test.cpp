// apply_file_config asks, flag by flag, whether the command line set a setting (so that the flag
// wins over the configuration file). It names the flags by string: a typo there would make the file
// override a flag the user gave. Every name it asks about must be one of envmapd's own flags, as
// `envmapd --help` lists them. The settings both sides have are the rows of kiosk/settings_table.h:
// their defaults agree, the merge takes each from the file unless its flag was given, and envmapd
// refuses a flag value outside the row's bounds as the file's reader refuses the key.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <regex>
#include <set>
#include <string>
#include <type_traits>

#include "gl/quality_preset.h"
#include "gl/renderer.h"
#include "kiosk/config.h"
#include "kiosk/config_file.h"
#include "kiosk/settings_table.h"
#include "server/config.h"
#include "server/kiosk_config.h"

namespace envmap::server {
namespace {

std::set<std::string> envmapd_flags() {
  std::set<std::string> flags;
  FILE* help = ::popen((std::string(ENVMAPD_BINARY) + " --help").c_str(), "r");
  if (help == nullptr) return flags;
  std::string text;
  char chunk[4096];
  while (size_t n = std::fread(chunk, 1, sizeof chunk, help)) text.append(chunk, n);
  ::pclose(help);
  const std::regex flag(R"((^|\s)(--[a-z][a-z0-9-]*))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), flag); it != std::sregex_iterator(); ++it)
    flags.insert((*it)[2].str());
  return flags;
}

TEST(KioskConfigFlags, EveryFlagTheMergeAsksAboutIsADaemonFlag) {
  const std::set<std::string> flags = envmapd_flags();
  ASSERT_GT(flags.count("--socket"), 0u) << "envmapd --help did not list its flags";
  std::set<std::string> asked;
  ServerConfig config;
  const Status merged = apply_file_config(
      kiosk::Config{},
      [&](std::string_view flag) {
        asked.insert(std::string(flag));
        return false;
      },
      protocol::Limits::protocol_maximum(), config);
  ASSERT_TRUE(merged.ok()) << merged.error().message;
  EXPECT_GE(asked.size(), 25u) << "the merge asked about fewer flags than it has settings";
  for (const std::string& name : asked) EXPECT_GT(flags.count(name), 0u) << name << " is not an envmapd flag";
}

TEST(KioskConfigFlags, TheFileAndTheServerDefaultEverySharedSettingAlike) {
  const kiosk::Config file;
  const ServerConfig server;
  size_t rows = 0;
#define ENVMAP_CHECK_DEFAULT(flag, section, key, file_member, server_member, lo, hi, help)        \
  EXPECT_EQ(setting_number(server.server_member), static_cast<double>(file.file_member)) << flag; \
  EXPECT_GE(static_cast<double>(file.file_member), static_cast<double>(lo)) << flag;              \
  EXPECT_LE(static_cast<double>(file.file_member), static_cast<double>(hi)) << flag;              \
  ++rows;
  ENVMAP_SHARED_SETTINGS(ENVMAP_CHECK_DEFAULT)
#undef ENVMAP_CHECK_DEFAULT
  EXPECT_GE(rows, 13u);
}

// Each row's key set to its upper bound in the file reaches the server, unless the row's flag was
// given, which keeps the command line's value.
TEST(KioskConfigFlags, EachSharedSettingComesFromTheFileUnlessItsFlagWasGiven){
#define ENVMAP_CHECK_MERGE(flag, section, key, file_member, server_member, lo, hi, help)                               \
  {                                                                                                                    \
    kiosk::ConfigOverrides overrides;                                                                                  \
    const std::string text =                                                                                           \
        std::string(#section "." #key "=") +                                                                           \
        (std::is_floating_point_v<decltype(kiosk::Config{}.file_member)> ? std::to_string(static_cast<double>(hi))     \
                                                                         : std::to_string(static_cast<uint64_t>(hi))); \
    ASSERT_TRUE(kiosk::add_override(overrides, text).ok()) << text;                                                    \
    kiosk::Config file;                                                                                                \
    const Status applied = kiosk::apply_overrides(file, overrides);                                                    \
    ASSERT_TRUE(applied.ok()) << text << ": " << applied.error().message;                                              \
    ServerConfig from_file;                                                                                            \
    ASSERT_TRUE(apply_file_config(                                                                                     \
                    file, [](std::string_view) { return false; }, protocol::Limits::protocol_maximum(), from_file)     \
                    .ok());                                                                                            \
    EXPECT_EQ(setting_number(from_file.server_member), static_cast<double>(hi)) << flag << " from the file";           \
    ServerConfig from_flag;                                                                                            \
    const double before = setting_number(from_flag.server_member);                                                     \
    ASSERT_TRUE(                                                                                                       \
        apply_file_config(                                                                                             \
            file, [](std::string_view f) { return f == flag; }, protocol::Limits::protocol_maximum(), from_flag)       \
            .ok());                                                                                                    \
    EXPECT_EQ(setting_number(from_flag.server_member), before) << flag << " given";                                    \
  }
    ENVMAP_SHARED_SETTINGS(ENVMAP_CHECK_MERGE)
#undef ENVMAP_CHECK_MERGE
}

// [gl] readback reaches the renderer's options unless --readback was given; a value the file's
// reader does not know is refused there.
TEST(KioskConfigFlags, TheFilesReadbackModeReachesTheRendererUnlessTheFlagWasGiven) {
  kiosk::ConfigOverrides overrides;
  ASSERT_TRUE(kiosk::add_override(overrides, "gl.readback=pixel-buffer").ok());
  kiosk::Config file;
  ASSERT_TRUE(kiosk::apply_overrides(file, overrides).ok());
  EXPECT_EQ(file.gl.readback, "pixel-buffer");
  ServerConfig from_file;
  ASSERT_TRUE(apply_file_config(
                  file, [](std::string_view) { return false; }, protocol::Limits::protocol_maximum(), from_file)
                  .ok());
  EXPECT_EQ(from_file.render.readback, gl::ReadbackMode::PixelBuffer);
  ServerConfig from_flag;
  from_flag.render.readback = gl::ReadbackMode::Direct;
  ASSERT_TRUE(
      apply_file_config(
          file, [](std::string_view f) { return f == "--readback"; }, protocol::Limits::protocol_maximum(), from_flag)
          .ok());
  EXPECT_EQ(from_flag.render.readback, gl::ReadbackMode::Direct);

  // The file's reader spells the names itself (kiosk does not depend on gl): every one of gl's must
  // read, and reach the renderer as that mode.
  for (gl::ReadbackMode mode : gl::kReadbackModes) {
    kiosk::ConfigOverrides named;
    ASSERT_TRUE(kiosk::add_override(named, "gl.readback=" + std::string(gl::readback_mode_name(mode))).ok());
    kiosk::Config with_mode;
    ASSERT_TRUE(kiosk::apply_overrides(with_mode, named).ok()) << gl::readback_mode_name(mode);
    ServerConfig applied;
    ASSERT_TRUE(apply_file_config(
                    with_mode, [](std::string_view) { return false; }, protocol::Limits::protocol_maximum(), applied)
                    .ok());
    EXPECT_EQ(applied.render.readback, mode) << gl::readback_mode_name(mode);
  }

  kiosk::ConfigOverrides bad;
  ASSERT_TRUE(kiosk::add_override(bad, "gl.readback=pbo").ok());
  kiosk::Config refused;
  EXPECT_FALSE(kiosk::apply_overrides(refused, bad).ok());
}

// [atlas] quality reaches the server unless --quality was given; the file spells gl's preset names
// itself (kiosk does not depend on gl): every one must read and reach the server as that preset.
// [atlas] max_direction_error, when the file sets it, replaces the preset's bound; unset, the server
// has none of its own (the preset's applies: render_quality.h).
TEST(KioskConfigFlags, TheFilesQualityPresetAndBoundReachTheServerUnlessTheirFlagsWereGiven) {
  auto apply = [](const std::string& override_text, std::string_view flag_given, ServerConfig& out) {
    kiosk::ConfigOverrides overrides;
    ASSERT_TRUE(kiosk::add_override(overrides, override_text).ok()) << override_text;
    kiosk::Config file;
    ASSERT_TRUE(kiosk::apply_overrides(file, overrides).ok()) << override_text;
    ASSERT_TRUE(apply_file_config(
                    file, [flag_given](std::string_view f) { return f == flag_given; },
                    protocol::Limits::protocol_maximum(), out)
                    .ok());
  };
  const ServerConfig defaults;
  EXPECT_EQ(defaults.render.quality, gl::QualityPreset::Balanced);
  EXPECT_FALSE(defaults.render.max_direction_error);
  for (gl::QualityPreset preset : gl::kQualityPresets) {
    ServerConfig from_file;
    apply("atlas.quality=" + std::string(gl::quality_preset_name(preset)), "", from_file);
    EXPECT_EQ(from_file.render.quality, preset) << gl::quality_preset_name(preset);
  }
  ServerConfig from_flag;
  from_flag.render.quality = gl::QualityPreset::Reference;
  apply("atlas.quality=fast", "--quality", from_flag);
  EXPECT_EQ(from_flag.render.quality, gl::QualityPreset::Reference);

  ServerConfig bound;
  apply("atlas.max_direction_error=0", "", bound);
  EXPECT_EQ(bound.render.max_direction_error, std::optional<float>(0.0f)) << "an explicit 0 turns refinement off";
  ServerConfig unset;
  apply("atlas.quality=reference", "", unset);
  EXPECT_FALSE(unset.render.max_direction_error);

  for (const char* bad : {"atlas.quality=best", "atlas.max_direction_error=1001"}) {
    kiosk::ConfigOverrides overrides;
    ASSERT_TRUE(kiosk::add_override(overrides, bad).ok());
    kiosk::Config refused;
    EXPECT_FALSE(kiosk::apply_overrides(refused, overrides).ok()) << bad;
  }
}

// envmapd exits 2 (a bad command line) for a flag value past the row's upper bound, where a value it
// takes would reach --check-config of a missing file and exit 1 (the file's reader refuses the key
// the same way; config_test covers that side).
TEST(KioskConfigFlags, EnvmapdRefusesASharedSettingOutsideItsBounds) {
#define ENVMAP_CHECK_BOUND(flag, section, key, file_member, server_member, lo, hi, help)     \
  {                                                                                          \
    const std::string past = std::is_floating_point_v<decltype(kiosk::Config{}.file_member)> \
                                 ? std::to_string(static_cast<double>(hi) * 2 + 1)           \
                                 : std::to_string(static_cast<uint64_t>(hi) + 1);            \
    const std::string command = std::string(ENVMAPD_BINARY) + " " + flag + " " + past +      \
                                " --check-config /nonexistent/envmapd.toml >/dev/null 2>&1"; \
    const int status = std::system(command.c_str());                                         \
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << command;                   \
  }
  ENVMAP_SHARED_SETTINGS(ENVMAP_CHECK_BOUND)
#undef ENVMAP_CHECK_BOUND
}

}  // namespace
}  // namespace envmap::server
