#include "server/kiosk_config.h"

#include <variant>

#include "gl/quality_preset.h"
#include "kiosk/settings_table.h"

namespace envmap::server {

namespace {

protocol::SceneObject object_of(const kiosk::SceneMesh& mesh) {
  struct Convert {
    protocol::SceneObject operator()(const UvSphereParams& p) const {
      return protocol::UvSphereParams{
          .rings = static_cast<uint32_t>(p.rings), .segments = static_cast<uint32_t>(p.segments), .radius = p.radius};
    }
    protocol::SceneObject operator()(const IcosphereParams& p) const {
      return protocol::IcosphereParams{.level = static_cast<uint32_t>(p.level), .radius = p.radius};
    }
    protocol::SceneObject operator()(const TorusParams& p) const {
      return protocol::TorusParams{.major_radius = p.major_radius,
                                   .minor_radius = p.minor_radius,
                                   .major_segments = static_cast<uint32_t>(p.major_segments),
                                   .minor_segments = static_cast<uint32_t>(p.minor_segments)};
    }
    protocol::SceneObject operator()(const SmoothCubeParams& p) const {
      return protocol::SmoothCubeParams{.subdivisions = static_cast<uint32_t>(p.subdivisions),
                                        .half_size = p.half_size};
    }
  };
  return std::visit(Convert{}, mesh);
}

// HOST:PORT as parse_tcp_address reads it (an IPv6 literal in brackets).
std::string tcp_address(const kiosk::TcpConfig& tcp) {
  const bool v6 = tcp.host.find(':') != std::string::npos;
  return (v6 ? "[" + tcp.host + "]" : tcp.host) + ":" + std::to_string(tcp.port);
}

}  // namespace

protocol::SelectScene select_scene_of(const kiosk::SceneConfig& scene) {
  protocol::SelectScene s;
  s.object = object_of(scene.mesh);
  s.room = scene.room ? protocol::RoomKind::BuiltinRoom : protocol::RoomKind::None;
  s.room_half_size = scene.room ? scene.room_half_size : 0.0f;
  return s;
}

std::vector<protocol::SceneObject> scene_cycle(const protocol::SceneObject& configured) {
  std::vector<protocol::SceneObject> out{configured};
  const protocol::SceneObject defaults[] = {protocol::UvSphereParams{}, protocol::IcosphereParams{},
                                            protocol::TorusParams{}, protocol::SmoothCubeParams{}};
  for (const protocol::SceneObject& o : defaults)
    if (o.index() != configured.index()) out.push_back(o);
  return out;
}

KioskSettings kiosk_settings_of(const kiosk::Config& file) {
  KioskSettings k;
  k.scene = select_scene_of(file.scene);
  k.default_pose = file.scene.pose;
  k.presets = file.presets;
  k.gpio = file.gpio;
  k.camera = file.camera;
  k.atlas = file.atlas;
  return k;
}

Status apply_file_config(const kiosk::Config& file, const FlagGiven& given, protocol::Limits lowered,
                         ServerConfig& out) {
  if (!given("--socket")) out.socket_path = file.sockets.unix_path;
  if (!given("--socket-mode")) out.socket_mode = file.sockets.mode;
  out.socket_group = file.sockets.group;
  if (!given("--state-dir") && !file.state.directory.empty()) out.state_directory = file.state.directory;
  if (!given("--tcp") && file.tcp.enabled) {
    out.tcp = tcp_address(file.tcp);
    out.tcp_allow_remote = file.tcp.allow_remote;
  }
  if (!given("--backend")) out.render.backend = file.gl.backend;
  if (!given("--backend-fallback")) out.render.backend_fallback = file.gl.fallback;
  if (!given("--readback"))
    out.render.readback = gl::parse_readback_mode(file.gl.readback).value_or(gl::ReadbackMode::Auto);
  out.render.atlas_arrangement = file.atlas.arrangement;
  out.render.atlas_face_size = file.atlas.face_size;
  if (!given("--mipmaps")) out.render.mipmaps = file.quality.mipmaps;
  if (!given("--quality"))
    out.render.quality = gl::parse_quality_preset(file.quality.preset).value_or(gl::kDefaultQualityPreset);
  if (!given("--max-direction-error") && file.quality.max_direction_error)
    out.render.max_direction_error = file.quality.max_direction_error;
#define ENVMAP_MERGE_SETTING(flag, section, key, file_member, server_member, lo, hi, help) \
  if (!given(flag)) assign_setting(out.server_member, file.file_member);
  ENVMAP_SHARED_SETTINGS(ENVMAP_MERGE_SETTING)
#undef ENVMAP_MERGE_SETTING

  const kiosk::LimitsConfig& l = file.limits;
#define ENVMAP_MERGE_LOWERED(flag, key, help) \
  if (!given(flag) && l.key) lowered.key = *l.key;
  ENVMAP_LOWERED_LIMITS(ENVMAP_MERGE_LOWERED)
#undef ENVMAP_MERGE_LOWERED
  out.limits = protocol::Limits::protocol_maximum().lowered_to(lowered);
  if (auto bad = out.limits.check()) return Error{"limits: " + *bad};
  out.read_pause_bytes = l.read_pause_bytes;
  out.render_ready_bytes = l.render_ready_bytes;
  if (!given("--memory-budget")) out.memory_budget = l.memory_budget;
  out.persistent_mesh_uids = l.persistent_mesh_uids;

  out.kiosk = kiosk_settings_of(file);
  return ok_status();
}

}  // namespace envmap::server
