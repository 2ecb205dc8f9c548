// libFuzzer target for the configuration reader: TOML text through toml++ and the key table, as
// `envmapd --config` and `--check-config` read it, and the same text as a --set override.
//
// toml++ 3.3.0 (Debian 12's) reached an unreachable branch on the two bytes "cf ad" and asserted on
// "5b 02" in builds with asserts on (upstream issue 190); tests/kiosk/config_regression_test.cpp
// keeps those inputs. Every input must give either a configuration that validates and can be
// described, or errors that each name the source; anything else aborts.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "kiosk/config_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace envmap::kiosk;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  envmap::Result<Config> config = parse_config(text, "fuzz.toml");
  if (config) {
    if (describe_config(config.value()).empty()) std::abort();
  } else if (config.error().message.find("fuzz.toml") == std::string::npos) {
    std::abort();  // every error names the file it is about
  }
  // The same bytes as one command-line override, applied to the defaults.
  ConfigOverrides overrides;
  if (add_override(overrides, text)) {
    Config defaults;
    (void)apply_overrides(defaults, overrides);
  }
  return 0;
}
