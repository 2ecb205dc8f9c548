// [gpio] with [[gpio.inputs]] / [[gpio.outputs]], and [camera]. Naming a section is what enables the
// feature, so the section handler is where the optional is engaged.
#include "config_schema.h"

namespace envmap::kiosk::detail {
namespace {

const std::vector<std::string_view> kActions = {"next-scene", "next-pose", "reload-environment"};
const std::vector<std::string_view> kOutputModes = {"heartbeat", "rendering"};
const std::vector<std::string_view> kCameraModes = {"fisheye-upper-hemisphere", "single-face"};

// gpiod line offsets are unsigned int; real chips have at most a few hundred lines.
constexpr int64_t kMaxLineOffset = 1023;

void read_input(const toml::table& t, const std::string& entry, GpioInputConfig& in, Diagnostics& d) {
  walk(t, entry,
       {
           {"line", [&](const toml::node& v, const std::string& k) { read_uint(v, k, 0, kMaxLineOffset, d, in.line); }},
           {"active_low", [&](const toml::node& v, const std::string& k) { read_bool(v, k, d, in.active_low); }},
           {"debounce_ms",
            [&](const toml::node& v, const std::string& k) { read_uint(v, k, 0, 1000, d, in.debounce_ms); }},
           {"action",
            [&](const toml::node& v, const std::string& k) {
              size_t i = 0;
              if (read_enum(v, k, kActions, d, i)) in.action = static_cast<GpioAction>(i);
            }},
       },
       d);
  require(t, entry, {"line", "action"}, d);
}

void read_output(const toml::table& t, const std::string& entry, GpioOutputConfig& out, Diagnostics& d) {
  walk(
      t, entry,
      {
          {"line", [&](const toml::node& v, const std::string& k) { read_uint(v, k, 0, kMaxLineOffset, d, out.line); }},
          {"active_low", [&](const toml::node& v, const std::string& k) { read_bool(v, k, d, out.active_low); }},
          {"mode",
           [&](const toml::node& v, const std::string& k) {
             size_t i = 0;
             if (read_enum(v, k, kOutputModes, d, i)) out.mode = static_cast<GpioOutputMode>(i);
           }},
          {"period_ms",
           [&](const toml::node& v, const std::string& k) { read_uint(v, k, 20, 60000, d, out.period_ms); }},
      },
      d);
  require(t, entry, {"line", "mode"}, d);
}

}  // namespace

Field gpio_field(Config& c, Diagnostics& d) {
  return {"gpio", [&c, &d](const toml::node& n, const std::string& key) {
            GpioConfig& g = c.gpio ? *c.gpio : c.gpio.emplace();
            walk_table(
                n, key,
                {
                    {"chip", [&](const toml::node& v, const std::string& k) { read_string(v, k, d, g.chip); }},
                    {"consumer", [&](const toml::node& v, const std::string& k) { read_string(v, k, d, g.consumer); }},
                    {"inputs",
                     [&](const toml::node& v, const std::string& k) {
                       g.inputs.clear();
                       walk_array_of_tables(v, k, d, [&](const toml::table& t, const std::string& entry) {
                         read_input(t, entry, g.inputs.emplace_back(), d);
                       });
                     }},
                    {"outputs",
                     [&](const toml::node& v, const std::string& k) {
                       g.outputs.clear();
                       walk_array_of_tables(v, k, d, [&](const toml::table& t, const std::string& entry) {
                         read_output(t, entry, g.outputs.emplace_back(), d);
                       });
                     }},
                },
                d);
          }};
}

Field camera_field(Config& c, Diagnostics& d) {
  return {
      "camera", [&c, &d](const toml::node& n, const std::string& key) {
        CameraConfig& cam = c.camera ? *c.camera : c.camera.emplace();
        walk_table(
            n, key,
            {
                {"id", [&](const toml::node& v, const std::string& k) { read_string(v, k, d, cam.id); }},
                {"mode",
                 [&](const toml::node& v, const std::string& k) {
                   size_t i = 0;
                   if (read_enum(v, k, kCameraModes, d, i)) cam.mode = static_cast<CameraMode>(i);
                 }},
                {"faces", [&](const toml::node& v, const std::string& k) { read_faces(v, k, d, cam.faces); }},
                // Up to 30 Hz: each refresh re-uploads faces and refreshes their gutters.
                {"refresh_hz",
                 [&](const toml::node& v, const std::string& k) { read_double(v, k, 0.01, 30.0, d, cam.refresh_hz); }},
                {"width", [&](const toml::node& v, const std::string& k) { read_uint(v, k, 16, 8192, d, cam.width); }},
                {"height",
                 [&](const toml::node& v, const std::string& k) { read_uint(v, k, 16, 8192, d, cam.height); }},
                {"fov_deg",
                 [&](const toml::node& v, const std::string& k) { read_double(v, k, 90.0, 270.0, d, cam.fov_deg); }},
            },
            d);
      }};
}

}  // namespace envmap::kiosk::detail
