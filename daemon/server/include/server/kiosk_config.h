// From the configuration file (kiosk::Config, /etc/envmapd/envmapd.toml) to ServerConfig.
//
// Command-line flags override the file: apply_file_config leaves every setting whose flag was given
// (flag_given("--socket") etc.) as the command line set it. Limits combine key by key: a given
// --max-* flag wins, else the file's key, else the protocol's ceiling. The settings both sides have
// are the rows of kiosk/settings_table.h, merged by those rows.
#pragma once

#include <chrono>
#include <functional>
#include <string_view>

#include "common/result.h"
#include "kiosk/config.h"
#include "server/config.h"

namespace envmap::server {

// A settings-table value from the file's type to the server's: a *_ms key to milliseconds, a number
// to the server's number type (the table's bounds keep it in range for both).
template <class To, class From>
void assign_setting(To& to, const From& from) {
  to = static_cast<To>(from);
}
template <class From>
void assign_setting(std::chrono::milliseconds& to, const From& from) {
  to = std::chrono::milliseconds(from);
}
// The server's value as a number (milliseconds as their count), to compare with the file's.
template <class T>
double setting_number(const T& value) {
  return static_cast<double>(value);
}
inline double setting_number(std::chrono::milliseconds value) { return static_cast<double>(value.count()); }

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
