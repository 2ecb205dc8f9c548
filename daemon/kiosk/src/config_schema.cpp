// The server-facing sections: sockets, tcp, gl, atlas, limits; and the top-level table.
#include "config_schema.h"

#include "kiosk/settings_table.h"

#include <iterator>
#include <limits>

namespace envmap::kiosk::detail {

std::vector<Field> top_level_fields(Config& config, Diagnostics& d) {
  return {sockets_field(config, d), tcp_field(config, d),    state_field(config, d), gl_field(config, d),
          atlas_field(config, d),   limits_field(config, d), scene_field(config, d), presets_field(config, d),
          gpio_field(config, d),    camera_field(config, d)};
}

Field sockets_field(Config& c, Diagnostics& d) {
  return {"sockets", [&c, &d](const toml::node& n, const std::string& key) {
            SocketsConfig& s = c.sockets;
            walk_table(
                n, key,
                {
                    {"unix_path",
                     [&](const toml::node& v, const std::string& k) {
                       if (read_string(v, k, d, s.unix_path) && (s.unix_path.empty() || s.unix_path.size() > 107))
                         d.error(k, "expected a socket path of 1 to 107 bytes (sockaddr_un)");
                     }},
                    // TOML writes octal as 0o660; a string "0660" is accepted too, as chmod spells it.
                    {"mode",
                     [&](const toml::node& v, const std::string& k) {
                       if (const auto* str = v.as_string()) {
                         try {
                           size_t used = 0;
                           const unsigned long m = std::stoul(str->get(), &used, 8);
                           if (used == str->get().size() && m <= 0777) {
                             s.mode = static_cast<uint32_t>(m);
                             return;
                           }
                         } catch (const std::exception&) {}
                         d.error(k, "expected an octal mode such as 0o660 or \"0660\", got " + quoted(v));
                         return;
                       }
                       read_uint(v, k, 0, 0777, d, s.mode);
                     }},
                    {"group", [&](const toml::node& v, const std::string& k) { read_string(v, k, d, s.group); }},
                },
                d);
          }};
}

Field state_field(Config& c, Diagnostics& d) {
  return {"state", [&c, &d](const toml::node& n, const std::string& key) {
            walk_table(n, key,
                       {{"directory",
                         [&](const toml::node& v, const std::string& k) {
                           if (read_string(v, k, d, c.state.directory) && !c.state.directory.empty() &&
                               c.state.directory[0] != '/')
                             d.error(k, "expected an absolute directory path");
                         }}},
                       d);
          }};
}

Field tcp_field(Config& c, Diagnostics& d) {
  return {"tcp", [&c, &d](const toml::node& n, const std::string& key) {
            TcpConfig& t = c.tcp;
            walk_table(
                n, key,
                {
                    {"enabled", [&](const toml::node& v, const std::string& k) { read_bool(v, k, d, t.enabled); }},
                    {"host",
                     [&](const toml::node& v, const std::string& k) {
                       if (read_string(v, k, d, t.host) && t.host.empty())
                         d.error(k, "expected a host address, got \"\"");
                     }},
                    {"port", [&](const toml::node& v, const std::string& k) { read_uint(v, k, 1, 65535, d, t.port); }},
                    {"allow_remote",
                     [&](const toml::node& v, const std::string& k) { read_bool(v, k, d, t.allow_remote); }},
                },
                d);
          }};
}

Field gl_field(Config& c, Diagnostics& d) {
  return {"gl", [&c, &d](const toml::node& n, const std::string& key) {
            walk_table(
                n, key,
                {
                    {"backend",
                     [&](const toml::node& v, const std::string& k) {
                       static const std::vector<std::string_view> names = {
                           "auto", "egl-device", "egl-gbm", "egl-surfaceless", "osmesa", "none"};
                       size_t i = 0;
                       if (read_enum(v, k, names, d, i)) c.gl.backend = std::string(names[i]);
                     }},
                    {"fallback", [&](const toml::node& v, const std::string& k) { read_bool(v, k, d, c.gl.fallback); }},
                    {"readback",
                     [&](const toml::node& v, const std::string& k) {
                       static const std::vector<std::string_view> names = {"auto", "direct", "pixel-buffer"};
                       size_t i = 0;
                       if (read_enum(v, k, names, d, i)) c.gl.readback = std::string(names[i]);
                     }},
                },
                d);
          }};
}

Field atlas_field(Config& c, Diagnostics& d) {
  return {"atlas", [&c, &d](const toml::node& n, const std::string& key) {
            AtlasLayout& a = c.atlas;
            walk_table(n, key,
                       with_shared_settings(
                           "atlas",
                           {
                               {"face_size",
                                [&](const toml::node& v, const std::string& k) {
                                  read_uint(v, k, 1, AtlasLayout::kMaxFaceSize, d, a.face_size);
                                }},
                               {"layout",
                                [&](const toml::node& v, const std::string& k) {
                                  static const std::vector<std::string_view> names = {"3x2", "6x1", "cross"};
                                  size_t i = 0;
                                  if (read_enum(v, k, names, d, i)) a.arrangement = parse_arrangement(names[i]).value();
                                }},
                               {"mipmaps", [&](const toml::node& v,
                                               const std::string& k) { read_bool(v, k, d, c.quality.mipmaps); }},
                               {"quality",
                                [&](const toml::node& v, const std::string& k) {
                                  static const std::vector<std::string_view> names(std::begin(kQualityPresetNames),
                                                                                   std::end(kQualityPresetNames));
                                  size_t i = 0;
                                  if (read_enum(v, k, names, d, i)) c.quality.preset = std::string(names[i]);
                                }},
                               {"max_direction_error",
                                [&](const toml::node& v, const std::string& k) {
                                  double t = 0.0;
                                  if (read_double(v, k, 0.0, kMaxDirectionErrorTexels, d, t))
                                    c.quality.max_direction_error = static_cast<float>(t);
                                }},
                           },
                           c, d),
                       d);
          }};
}

Field limits_field(Config& c, Diagnostics& d) {
  return {"limits", [&c, &d](const toml::node& n, const std::string& key) {
            LimitsConfig& l = c.limits;
            walk_table(
                n, key,
                with_shared_settings("limits",
                                     {
                                         {"read_pause_bytes",
                                          [&](const toml::node& v, const std::string& k) {
                                            read_uint(v, k, 4096, kMaxQueueBytes, d, l.read_pause_bytes);
                                          }},
                                         {"render_ready_bytes",
                                          [&](const toml::node& v, const std::string& k) {
                                            read_uint(v, k, 0, kMaxQueueBytes, d, l.render_ready_bytes);
                                          }},
                                         {"memory_budget",
                                          [&](const toml::node& v, const std::string& k) {
                                            read_uint(v, k, kMinMemoryBudget, kMaxMemoryBudget, d, l.memory_budget);
                                          }},
                                         {"persistent_mesh_uids",
                                          [&](const toml::node& v, const std::string& k) {
                                            const auto* a = v.as_array();
                                            if (!a) {
                                              d.error(k, "expected an array of uids, e.g. [0, 1000]");
                                              return;
                                            }
                                            l.persistent_mesh_uids.clear();
                                            for (const toml::node& e : *a) {
                                              uint32_t uid = 0;
                                              if (read_uint(e, k, 0, std::numeric_limits<uint32_t>::max(), d, uid))
                                                l.persistent_mesh_uids.push_back(uid);
                                            }
                                          }},
                                     },
                                     c, d),
                d);
          }};
}

}  // namespace envmap::kiosk::detail
