// apply_file_config asks, flag by flag, whether the command line set a setting (so that the flag
// wins over the configuration file). It names the flags by string: a typo there would make the file
// override a flag the user gave. Every name it asks about must be one of envmapd's own flags, as
// `envmapd --help` lists them.
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>
#include <set>
#include <string>

#include "kiosk/config.h"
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

}  // namespace
}  // namespace envmap::server
