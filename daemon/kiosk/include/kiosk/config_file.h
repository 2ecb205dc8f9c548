// Reading, overriding and checking kiosk::Config.
//
// The file is TOML, read with toml++ (Debian's libtomlplusplus-dev): a standard format with a
// well-kept parser that reports source positions, which every error here quotes. Errors come one
// per line, each "<file>:<line>:<column>: <key>: <what was expected>, got <what was there>", and all
// of them at once, so one --check-config run shows everything to fix. Unknown keys are errors (a
// misspelt key silently ignored is a kiosk that behaves wrongly in the field).
#pragma once

#include <map>
#include <string>
#include <string_view>

#include "common/result.h"
#include "kiosk/config.h"

namespace envmap::kiosk {

// key -> value from the command line, e.g. {"atlas.face_size", "256"}: each value is read as a TOML
// value ("256", "true", "[\"+Y\"]", "\"x\""), and anything that is not one as a bare string, so
// gl.backend=osmesa needs no quotes.
using ConfigOverrides = std::map<std::string, std::string>;

// Parses TOML text; `source_name` names it in errors (a path, or "<string>").
Result<Config> parse_config(std::string_view text, std::string_view source_name);
// Reads and parses a file; an unreadable file is one error naming the path and errno's text.
Result<Config> load_config(const std::string& path);
// The same, except that a file that does not exist gives the defaults: for the default path, so a
// daemon started without --config runs on a machine without /etc/envmapd. A --config the user named
// should go through load_config, where a missing file is an error.
Result<Config> load_config_if_present(const std::string& path);

// Applies command-line overrides on top of a parsed configuration, through the same key table as the
// file (same names, same checks), then validates the result again. Errors name the override.
Status apply_overrides(Config& config, const ConfigOverrides& overrides);
// Splits "key=value" (the form of a --set flag) into the map; an error names the malformed one.
Status add_override(ConfigOverrides& overrides, std::string_view assignment);

// envmapd --check-config: loads `path`, applies the overrides, and describes the result.
struct ConfigCheck {
  bool ok = false;
  std::string report;  // the errors, or a summary of what is configured (sections, features)
};
ConfigCheck check_config(const std::string& path, const ConfigOverrides& overrides = {});

// A summary of a valid configuration, for the report and the daemon's start-up log.
std::string describe_config(const Config& config);

}  // namespace envmap::kiosk
