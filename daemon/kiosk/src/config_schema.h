// Internal: the key table of envmapd.toml, bound to one Config. Walking a TOML table with it assigns
// every key the table gives and reports the rest; keys it does not give keep their current values,
// which is what lets the command-line overrides reuse it on a partial table.
#pragma once

#include <string_view>
#include <vector>

#include "config_reader.h"
#include "kiosk/config.h"

namespace envmap::kiosk::detail {

std::vector<Field> top_level_fields(Config& config, Diagnostics& d);

// Pieces of the table, one file per group of sections.
Field sockets_field(Config& config, Diagnostics& d);
Field tcp_field(Config& config, Diagnostics& d);
Field state_field(Config& config, Diagnostics& d);
Field gl_field(Config& config, Diagnostics& d);
Field atlas_field(Config& config, Diagnostics& d);
Field limits_field(Config& config, Diagnostics& d);
Field scene_field(Config& config, Diagnostics& d);
Field presets_field(Config& config, Diagnostics& d);
Field gpio_field(Config& config, Diagnostics& d);
Field camera_field(Config& config, Diagnostics& d);

// `fields` and the settings-table keys of `section` (config_schema_shared.cpp, kiosk/settings_table.h).
std::vector<Field> with_shared_settings(std::string_view section, std::vector<Field> fields, Config& config,
                                        Diagnostics& d);

// Checks that span keys (a pose's up against its view direction, duplicate GPIO lines, camera faces
// against the camera mode, TCP host against allow_remote). Run after every walk.
void validate(const Config& config, Diagnostics& d);

}  // namespace envmap::kiosk::detail
