// envmapd --check-config: the report a person reads, errors or a summary.
#include <sstream>

#include "kiosk/camera_face_feeder.h"
#include "kiosk/config_file.h"

namespace envmap::kiosk {

std::string describe_config(const Config& c) {
  std::ostringstream s;
  s << "sockets: unix " << c.sockets.unix_path << " mode 0" << std::oct << c.sockets.mode << std::dec
    << (c.sockets.group.empty() ? "" : " group " + c.sockets.group)
    << " (a socket passed by systemd takes precedence)\n";
  if (c.tcp.enabled)
    s << "tcp: " << c.tcp.host << ":" << c.tcp.port << (c.tcp.allow_remote ? " (remote allowed)" : " (loopback)")
      << "\n";
  else
    s << "tcp: off\n";
  s << "gl: backend " << c.gl.backend
    << (c.gl.fallback && c.gl.backend != "auto" ? ", falling back to the rest of the auto order" : "") << ", readback "
    << c.gl.readback << "\n";
  s << "atlas: " << arrangement_name(c.atlas.arrangement) << ", face " << c.atlas.face_size << ", gutter "
    << c.atlas.gutter << " (" << c.atlas.width() << "x" << c.atlas.height() << "), mipmaps "
    << (c.quality.mipmaps ? "on" : "off") << ", quality " << c.quality.preset << ", refinement ";
  if (!c.quality.max_direction_error)
    s << "the preset's\n";
  else if (*c.quality.max_direction_error > 0.0f)
    s << "to " << *c.quality.max_direction_error << " texel\n";
  else
    s << "off\n";
  s << "limits: " << c.limits.max_clients << " clients, " << c.limits.max_meshes << " meshes\n";
  s << "scene: " << scene_mesh_name(c.scene.mesh) << (c.scene.room ? " in the built-in room" : " without a room")
    << ", environment faces " << c.scene.environment_face_size << ", HDR exposure " << c.scene.environment_exposure
    << " stops\n";
  s << "poses: default";
  for (const Pose& p : c.presets) s << ", " << p.name;
  s << "\n";
  if (c.gpio) {
    s << "gpio: chip " << c.gpio->chip;
    for (const auto& in : c.gpio->inputs)
      s << "; line " << in.line << (in.active_low ? " (active-low)" : "") << " -> " << action_name(in.action);
    for (const auto& out : c.gpio->outputs) s << "; line " << out.line << " shows " << output_mode_name(out.mode);
    s << "\n";
  } else {
    s << "gpio: off (no [gpio] section)\n";
  }
  if (c.camera) {
    s << "camera: " << (c.camera->id.empty() ? "the first camera" : c.camera->id) << ", "
      << camera_mode_name(c.camera->mode) << " at " << c.camera->refresh_hz << " Hz feeding";
    const FaceMask fed = fed_faces(*c.camera);
    for (CubeFace f : kAllCubeFaces)
      if (fed.test(static_cast<size_t>(face_index(f)))) s << " " << face_name(f);
    s << "\n";
  } else {
    s << "camera: off (no [camera] section)\n";
  }
  return s.str();
}

ConfigCheck check_config(const std::string& path, const ConfigOverrides& overrides) {
  Result<Config> config = load_config(path);
  if (config) {
    if (Status st = apply_overrides(config.value(), overrides); !st) return {false, st.error().message + "\n"};
    return {true, path + ": OK\n" + describe_config(config.value())};
  }
  return {false, config.error().message + "\n"};
}

}  // namespace envmap::kiosk
