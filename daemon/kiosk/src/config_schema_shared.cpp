// The keys of the settings table (kiosk/settings_table.h): the rows the file shares with envmapd's
// command line, and the protocol limits a deployment may lower.
#include <limits>
#include <type_traits>

#include "config_schema.h"
#include "kiosk/settings_table.h"

namespace envmap::kiosk::detail {

namespace {

// A whole number for an integer member, a real one (read as double, stored as the member's type)
// for a floating-point member; both within [lo, hi].
template <class T>
void read_setting(const toml::node& v, const std::string& k, double lo, double hi, Diagnostics& d, T& out) {
  if constexpr (std::is_floating_point_v<T>) {
    double x = 0.0;
    if (read_double(v, k, lo, hi, d, x)) out = static_cast<T>(x);
  } else {
    read_uint(v, k, static_cast<int64_t>(lo), static_cast<int64_t>(hi), d, out);
  }
}

}  // namespace

std::vector<Field> with_shared_settings(std::string_view section, std::vector<Field> fields, Config& c,
                                        Diagnostics& d) {
#define ENVMAP_SETTING_FIELD(flag, sec, key, file_member, server_member, lo, hi, help)                          \
  if (section == #sec)                                                                                          \
    fields.push_back({#key, [&c, &d](const toml::node& v, const std::string& k) {                               \
                        read_setting(v, k, static_cast<double>(lo), static_cast<double>(hi), d, c.file_member); \
                      }});
  ENVMAP_SHARED_SETTINGS(ENVMAP_SETTING_FIELD)
#undef ENVMAP_SETTING_FIELD
  if (section == "limits") {
    // The protocol lowers, never raises: its floors and ceilings are checked by the daemon's
    // Limits::check; here only what any sane value satisfies.
#define ENVMAP_LOWERED_FIELD(flag, key, help)                                                               \
  fields.push_back({#key, [&c, &d](const toml::node& v, const std::string& k) {                             \
                      uint32_t x = 0;                                                                       \
                      if (read_uint(v, k, 1, std::numeric_limits<uint32_t>::max(), d, x)) c.limits.key = x; \
                    }});
    ENVMAP_LOWERED_LIMITS(ENVMAP_LOWERED_FIELD)
#undef ENVMAP_LOWERED_FIELD
  }
  return fields;
}

}  // namespace envmap::kiosk::detail
