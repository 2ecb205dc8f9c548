// Checks that span several keys; single-key types and ranges are checked where the key is read.
#include <glm/geometric.hpp>
#include <set>

#include "config_schema.h"

namespace envmap::kiosk::detail {
namespace {

bool is_loopback(const std::string& host) { return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0; }

void check_pose(const Pose& p, const std::string& key, Diagnostics& d) {
  const glm::vec3 view = p.target - p.eye;
  if (glm::length(view) < 1e-6f) {
    d.error(key + ".target", "expected a target different from the eye");
  } else if (glm::length(p.up) < 1e-6f || glm::length(glm::cross(glm::normalize(view), glm::normalize(p.up))) < 1e-4f) {
    d.error(key + ".up", "expected an up vector not parallel to target - eye");
  }
}

}  // namespace

void validate(const Config& c, Diagnostics& d) {
  if (c.atlas.gutter > c.atlas.face_size) d.error("atlas.gutter", "expected at most atlas.face_size texels");
  if (c.tcp.enabled && !c.tcp.allow_remote && !is_loopback(c.tcp.host))
    d.error("tcp.host",
            "expected a loopback address (127.0.0.1, ::1, localhost) unless tcp.allow_remote = true, got \"" +
                c.tcp.host + "\"");

  check_pose(c.scene.pose, "scene.pose", d);
  std::set<std::string> names;
  for (size_t i = 0; i < c.presets.size(); ++i) {
    const std::string key = "presets[" + std::to_string(i) + "]";
    check_pose(c.presets[i], key, d);
    if (!c.presets[i].name.empty() && !names.insert(c.presets[i].name).second)
      d.error(key + ".name", "preset \"" + c.presets[i].name + "\" is defined twice");
  }

  if (c.gpio) {
    const GpioConfig& g = *c.gpio;
    if (g.chip.empty())
      d.error("gpio.chip", "missing (expected a chip name, path, label or number such as \"gpiochip0\")");
    if (g.inputs.empty() && g.outputs.empty())
      d.error("gpio", "expected at least one [[gpio.inputs]] or [[gpio.outputs]] line (or no [gpio] section)");
    std::set<unsigned> lines;
    for (size_t i = 0; i < g.inputs.size(); ++i)
      if (!lines.insert(g.inputs[i].line).second)
        d.error("gpio.inputs[" + std::to_string(i) + "].line",
                "line " + std::to_string(g.inputs[i].line) + " is used twice");
    for (size_t i = 0; i < g.outputs.size(); ++i)
      if (!lines.insert(g.outputs[i].line).second)
        d.error("gpio.outputs[" + std::to_string(i) + "].line",
                "line " + std::to_string(g.outputs[i].line) + " is used twice");
  }

  if (c.camera) {
    const CameraConfig& cam = *c.camera;
    if (cam.mode == CameraMode::SingleFace && cam.faces.size() != 1)
      d.error("camera.faces", "expected exactly one face in single-face mode, e.g. [\"+Z\"]");
    if (cam.mode == CameraMode::FisheyeUpperHemisphere) {
      for (CubeFace f : cam.faces)
        if (f == CubeFace::NegY)
          d.error("camera.faces", "-Y lies below the horizon: a fisheye looking up (+Y) feeds +Y, +X, -X, +Z, -Z");
    }
  }
}

}  // namespace envmap::kiosk::detail
