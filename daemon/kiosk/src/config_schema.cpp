// The server-facing sections: sockets, tcp, gl, atlas, limits; and the top-level table.
#include "config_schema.h"

#include <limits>

namespace envmap::kiosk::detail {

std::vector<Field> top_level_fields(Config& config, Diagnostics& d) {
  return {sockets_field(config, d), tcp_field(config, d),    gl_field(config, d),
          atlas_field(config, d),   limits_field(config, d), scene_field(config, d),
          presets_field(config, d), gpio_field(config, d),   camera_field(config, d)};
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
                },
                d);
          }};
}

Field atlas_field(Config& c, Diagnostics& d) {
  return {"atlas", [&c, &d](const toml::node& n, const std::string& key) {
            AtlasLayout& a = c.atlas;
            walk_table(n, key,
                       {
                           {"face_size",
                            [&](const toml::node& v, const std::string& k) {
                              read_uint(v, k, 1, AtlasLayout::kMaxFaceSize, d, a.face_size);
                            }},
                           {"gutter",
                            [&](const toml::node& v, const std::string& k) {
                              read_uint(v, k, AtlasLayout::kMinGutter, AtlasLayout::kMaxGutter, d, a.gutter);
                            }},
                           {"layout",
                            [&](const toml::node& v, const std::string& k) {
                              static const std::vector<std::string_view> names = {"3x2", "6x1", "cross"};
                              size_t i = 0;
                              if (read_enum(v, k, names, d, i)) a.arrangement = parse_arrangement(names[i]).value();
                            }},
                           {"mipmaps",
                            [&](const toml::node& v, const std::string& k) { read_bool(v, k, d, c.quality.mipmaps); }},
                           {"max_direction_error",
                            [&](const toml::node& v, const std::string& k) {
                              double e = 0.0;
                              if (read_double(v, k, 0.0, 1000.0, d, e))
                                c.quality.max_direction_error = static_cast<float>(e);
                            }},
                       },
                       d);
          }};
}

Field limits_field(Config& c, Diagnostics& d) {
  return {
      "limits", [&c, &d](const toml::node& n, const std::string& key) {
        LimitsConfig& l = c.limits;
        constexpr int64_t u32 = std::numeric_limits<uint32_t>::max();
        // The protocol lowers, never raises: its floors and ceilings are checked by the daemon's
        // Limits::check; here only what any sane value satisfies.
        auto lowered = [&](std::optional<uint32_t>& field) {
          return [&](const toml::node& v, const std::string& k) {
            uint32_t x = 0;
            if (read_uint(v, k, 1, u32, d, x)) field = x;
          };
        };
        walk_table(
            n, key,
            {
                {"max_frame_bytes", lowered(l.max_frame_bytes)},
                {"max_string_bytes", lowered(l.max_string_bytes)},
                {"max_image_dimension", lowered(l.max_image_dimension)},
                {"max_mesh_vertices", lowered(l.max_mesh_vertices)},
                {"max_mesh_indices", lowered(l.max_mesh_indices)},
                {"max_scene_triangles", lowered(l.max_scene_triangles)},
                {"max_clients",
                 [&](const toml::node& v, const std::string& k) { read_uint(v, k, 1, 4096, d, l.max_clients); }},
                {"max_meshes",
                 [&](const toml::node& v, const std::string& k) { read_uint(v, k, 1, 1024, d, l.max_meshes); }},
                {"max_output_bytes",
                 [&](const toml::node& v, const std::string& k) {
                   read_uint(v, k, 0, int64_t{1} << 40, d, l.max_output_bytes);
                 }},
                {"read_pause_bytes",
                 [&](const toml::node& v, const std::string& k) {
                   read_uint(v, k, 4096, int64_t{1} << 40, d, l.read_pause_bytes);
                 }},
                {"render_ready_bytes",
                 [&](const toml::node& v, const std::string& k) {
                   read_uint(v, k, 0, int64_t{1} << 40, d, l.render_ready_bytes);
                 }},
                {"memory_budget",
                 [&](const toml::node& v, const std::string& k) {
                   read_uint(v, k, int64_t{16} << 20, int64_t{1} << 44, d, l.memory_budget);
                 }},
                {"max_connections_per_peer",
                 [&](const toml::node& v, const std::string& k) {
                   read_uint(v, k, 1, 4096, d, l.max_connections_per_peer);
                 }},
                {"max_meshes_per_peer",
                 [&](const toml::node& v, const std::string& k) {
                   read_uint(v, k, 1, 1024, d, l.max_meshes_per_peer);
                 }},
                {"max_mesh_bytes_per_peer",
                 [&](const toml::node& v, const std::string& k) {
                   read_uint(v, k, 0, int64_t{1} << 44, d, l.max_mesh_bytes_per_peer);
                 }},
                {"max_memfd_frames",
                 [&](const toml::node& v, const std::string& k) { read_uint(v, k, 1, 1024, d, l.max_memfd_frames); }},
                {"max_memfd_bytes",
                 [&](const toml::node& v, const std::string& k) {
                   read_uint(v, k, 0, int64_t{1} << 44, d, l.max_memfd_bytes);
                 }},
                {"hello_timeout_ms",
                 [&](const toml::node& v, const std::string& k) {
                   read_uint(v, k, 100, 3600000, d, l.hello_timeout_ms);
                 }},
                {"idle_timeout_ms", [&](const toml::node& v,
                                        const std::string& k) { read_uint(v, k, 0, 86400000, d, l.idle_timeout_ms); }},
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
            d);
      }};
}

}  // namespace envmap::kiosk::detail
