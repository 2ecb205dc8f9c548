// From the configuration file (kiosk::Config, /etc/envmapd/envmapd.toml) to ServerConfig.
//
// Command-line flags override the file: apply_file_config leaves every setting whose flag was given
// (flag_given("--socket") etc.) as the command line set it. Limits combine key by key: a given
// --max-* flag wins, else the file's key, else the protocol's ceiling.
#pragma once

#include <functional>
#include <string_view>

#include "common/result.h"
#include "kiosk/config.h"
#include "server/config.h"

namespace envmap::server {

using FlagGiven = std::function<bool(std::string_view flag)>;

// `lowered` holds the --max-* flags' values (the ceiling where not given); out.limits is set from it
// and the file. Errors (limits below the floors) name what to fix.
Status apply_file_config(const kiosk::Config& file, const FlagGiven& flag_given, protocol::Limits lowered,
                         ServerConfig& out);

// The scene, poses and devices alone (also what SIGHUP re-reads).
KioskSettings kiosk_settings_of(const kiosk::Config& file);

protocol::SelectScene select_scene_of(const kiosk::SceneConfig& scene);
// The built-in objects NextScene steps through: the configured one first, then the other kinds with
// their default parameters.
std::vector<protocol::SceneObject> scene_cycle(const protocol::SceneObject& configured);

}  // namespace envmap::server
