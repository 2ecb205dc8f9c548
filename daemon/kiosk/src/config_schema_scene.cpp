// [scene] (the default built-in object, its parameters and the default pose) and [[presets]].
#include "config_schema.h"

namespace envmap::kiosk::detail {
namespace {

const std::vector<std::string_view> kMeshNames = {"uv-sphere", "icosphere", "torus", "smooth-cube"};

std::vector<Field> pose_fields(Pose& p, Diagnostics& d) {
  return {
      {"eye", [&p, &d](const toml::node& v, const std::string& k) { read_vec3(v, k, d, p.eye); }},
      {"target", [&p, &d](const toml::node& v, const std::string& k) { read_vec3(v, k, d, p.target); }},
      {"up", [&p, &d](const toml::node& v, const std::string& k) { read_vec3(v, k, d, p.up); }},
      {"fov_deg",
       [&p, &d](const toml::node& v, const std::string& k) {
         double f = 0;
         // The protocol's render request takes (0, 180); the ends are degenerate views.
         if (read_double(v, k, 1.0, 179.0, d, f)) p.fov_deg = static_cast<float>(f);
       }},
  };
}

// The parameter keys of the current mesh kind, with geometry's own limits where it has them (it
// validates again when it builds the mesh; these keep an absurd value out of a kiosk's config).
std::vector<Field> params_fields(SceneMesh& mesh, Diagnostics& d) {
  auto radius = [&d](float& r) {
    return [&d, &r](const toml::node& v, const std::string& k) {
      double x = 0;
      if (read_double(v, k, 1e-3, 1e3, d, x)) r = static_cast<float>(x);
    };
  };
  auto count = [&d](int& out, int64_t lo, int64_t hi) {
    return [&d, &out, lo, hi](const toml::node& v, const std::string& k) { read_uint(v, k, lo, hi, d, out); };
  };
  if (auto* s = std::get_if<UvSphereParams>(&mesh))
    return {
        {"rings", count(s->rings, 2, 4096)}, {"segments", count(s->segments, 3, 8192)}, {"radius", radius(s->radius)}};
  if (auto* s = std::get_if<IcosphereParams>(&mesh))
    return {{"level", count(s->level, 0, 10)}, {"radius", radius(s->radius)}};
  if (auto* s = std::get_if<TorusParams>(&mesh))
    return {{"major_radius", radius(s->major_radius)},
            {"minor_radius", radius(s->minor_radius)},
            {"major_segments", count(s->major_segments, 3, 8192)},
            {"minor_segments", count(s->minor_segments, 3, 8192)}};
  auto& c = std::get<SmoothCubeParams>(mesh);
  return {{"subdivisions", count(c.subdivisions, 1, 1024)}, {"half_size", radius(c.half_size)}};
}

void set_mesh_kind(SceneMesh& mesh, size_t kind) {
  if (mesh.index() == kind) return;  // keep parameters already given for this kind
  switch (kind) {
    case 0: mesh = UvSphereParams{}; break;
    case 1: mesh = IcosphereParams{}; break;
    case 2: mesh = TorusParams{}; break;
    default: mesh = SmoothCubeParams{}; break;
  }
}

}  // namespace

Field scene_field(Config& c, Diagnostics& d) {
  return {"scene", [&c, &d](const toml::node& n, const std::string& key) {
            SceneConfig& s = c.scene;
            auto mesh = [&](const toml::node& v, const std::string& k) {
              size_t kind = 0;
              if (read_enum(v, k, kMeshNames, d, kind)) set_mesh_kind(s.mesh, kind);
            };
            // The kind decides which parameter keys exist, so it is read before the walk.
            if (const auto* t = n.as_table(); t && t->contains("mesh")) mesh(*t->get("mesh"), key + ".mesh");
            walk_table(n, key,
                       with_shared_settings(
                           "scene",
                           {
                               {"mesh", mesh},
                               {"params", [&](const toml::node& v,
                                              const std::string& k) { walk_table(v, k, params_fields(s.mesh, d), d); }},
                               {"room", [&](const toml::node& v, const std::string& k) { read_bool(v, k, d, s.room); }},
                               {"room_half_size",
                                [&](const toml::node& v, const std::string& k) {
                                  double h = 0;
                                  if (read_double(v, k, 0.5, 1e4, d, h)) s.room_half_size = static_cast<float>(h);
                                }},
                               {"pose", [&](const toml::node& v,
                                            const std::string& k) { walk_table(v, k, pose_fields(s.pose, d), d); }},
                           },
                           c, d),
                       d);
          }};
}

Field presets_field(Config& c, Diagnostics& d) {
  return {"presets", [&c, &d](const toml::node& n, const std::string& key) {
            c.presets.clear();  // a list replaces the previous one as a whole, from the file or a flag
            walk_array_of_tables(n, key, d, [&](const toml::table& t, const std::string& entry) {
              Pose p;
              std::vector<Field> fields = pose_fields(p, d);
              fields.push_back({"name", [&](const toml::node& v, const std::string& k) {
                                  if (read_string(v, k, d, p.name) && p.name.empty())
                                    d.error(k, "expected a non-empty name");
                                }});
              walk(t, entry, fields, d);
              require(t, entry, {"name", "eye"}, d);
              c.presets.push_back(std::move(p));
            });
          }};
}

}  // namespace envmap::kiosk::detail
