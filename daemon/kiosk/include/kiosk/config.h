// kiosk::Config: everything /etc/envmapd/envmapd.toml can say, with the documented defaults.
//
// A value-initialised Config is the configuration of an empty file. Optional features are
// std::optional: a section the file does not name stays empty, and the daemon never initialises that
// feature (no [gpio] -> no libgpiod call; no [camera] -> no libcamera CameraManager).
// The file format, key by key, is systemd/envmapd.toml.example; config_file.h reads it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <glm/vec3.hpp>

#include "geometry/atlas_layout.h"
#include "geometry/cube_face.h"
#include "geometry/mesh_builtin.h"

namespace envmap::kiosk {

inline constexpr const char* kDefaultConfigPath = "/etc/envmapd/envmapd.toml";

struct SocketsConfig {
  std::string unix_path = "/run/envmapd/envmapd.sock";  // used when systemd passes no socket
  uint32_t mode = 0660;                                 // of the socket file the daemon binds itself
  std::string group;                                    // its group; empty: the daemon's own group
};

// TCP is opt-in: off unless [tcp] says enabled = true, and loopback-only unless allow_remote.
struct TcpConfig {
  bool enabled = false;
  std::string host = "127.0.0.1";
  uint16_t port = 7878;
  bool allow_remote = false;
};

// Where the daemon keeps the scene clients set, so that it survives a restart (server/state_store.h).
// Empty: the directory systemd's StateDirectory= names ($STATE_DIRECTORY), else no saved state.
struct StateConfig {
  std::string directory;
};

struct GlConfig {
  std::string backend = "auto";  // auto, egl-device, egl-gbm, egl-surfaceless, osmesa, none
  // A named backend that fails gives way to the ones after it in the auto order (gl/context.h).
  bool fallback = false;
  // How frames leave the GPU (gl/renderer.h ReadbackMode): auto, direct, pixel-buffer.
  std::string readback = "auto";
};

// Lowering the protocol's ceilings (protocol/limits.h): an unset value keeps the ceiling, so this
// library need not copy the protocol's numbers. The daemon applies them with Limits::lowered_to and
// Limits::check, which also enforce the floors.
struct LimitsConfig {
  std::optional<uint32_t> max_frame_bytes;
  std::optional<uint32_t> max_string_bytes;
  std::optional<uint32_t> max_image_dimension;
  std::optional<uint32_t> max_mesh_vertices;
  std::optional<uint32_t> max_mesh_indices;
  std::optional<uint32_t> max_scene_triangles;
  // Daemon-side limits and queue depths (the defaults of server::ServerConfig).
  uint32_t max_clients = 64;
  uint32_t max_meshes = 16;
  uint64_t max_output_bytes = 0;  // 0: max_frame_bytes
  uint64_t read_pause_bytes = 1u << 20;
  uint64_t render_ready_bytes = 256u << 10;
  // The resource model (server::ServerConfig has what each means).
  uint64_t memory_budget = uint64_t{512} << 20;
  uint32_t max_connections_per_peer = 16;
  uint32_t max_meshes_per_peer = 8;
  uint64_t max_mesh_bytes_per_peer = 0;  // 0: a quarter of memory_budget
  uint32_t max_memfd_frames = 4;
  uint64_t max_memfd_bytes = 0;  // 0: an eighth of memory_budget
  uint32_t hello_timeout_ms = 5000;
  uint32_t idle_timeout_ms = 0;  // 0: none
  std::vector<uint32_t> persistent_mesh_uids{0};
};

// A viewpoint: what a render request's eye/target/up/fov say.
struct Pose {
  std::string name;  // presets only; "default" for scene.pose
  glm::vec3 eye{0.0f, 0.0f, 3.0f};
  glm::vec3 target{0.0f, 0.0f, 0.0f};
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  float fov_deg = 45.0f;
  friend bool operator==(const Pose&, const Pose&) = default;
};

// The built-in mirror object, by kind, with geometry's own parameter structs.
using SceneMesh = std::variant<UvSphereParams, IcosphereParams, TorusParams, SmoothCubeParams>;

struct SceneConfig {
  SceneMesh mesh = UvSphereParams{};
  bool room = true;  // the built-in six-wall room around the object
  float room_half_size = 4.0f;
  int environment_face_size = 256;    // texels of the built-in room's captured faces
  float environment_exposure = 0.0f;  // stops for uploaded HDR environments, [-16, 16] (io/tone_map.h)
  Pose pose{.name = "default"};
};

enum class GpioAction { NextScene, NextPose, ReloadEnvironment };
enum class GpioOutputMode { Heartbeat, Rendering };

struct GpioInputConfig {
  unsigned line = 0;        // offset on the chip
  bool active_low = false;  // a button to ground with a pull-up is active-low
  unsigned debounce_ms = 30;
  GpioAction action = GpioAction::NextScene;
};

struct GpioOutputConfig {
  unsigned line = 0;
  bool active_low = false;
  GpioOutputMode mode = GpioOutputMode::Heartbeat;
  unsigned period_ms = 500;  // heartbeat: time between toggles
};

struct GpioConfig {
  std::string chip;  // name ("gpiochip0"), path, label or number: gpiod_chip_open_lookup
  std::string consumer = "envmapd";
  std::vector<GpioInputConfig> inputs;
  std::vector<GpioOutputConfig> outputs;
};

enum class CameraMode { FisheyeUpperHemisphere, SingleFace };

struct CameraConfig {
  std::string id;  // libcamera camera id (envmapd --list-cameras); empty: the first one
  CameraMode mode = CameraMode::FisheyeUpperHemisphere;
  std::vector<CubeFace> faces;  // the atlas faces it feeds; empty: every face the mode can feed
  double refresh_hz = 1.0;
  unsigned width = 1280;  // requested capture size (the camera may adjust it)
  unsigned height = 960;
  double fov_deg = 180.0;  // fisheye: the field of view across the image circle
};

// How the daemon draws by default ([atlas] quality, mipmaps, max_direction_error; envmapd --quality,
// --mipmaps, --max-direction-error). A version 3 or 4 request may choose for itself (SPEC.md §5.6).
struct RenderQualityConfig {
  std::string preset = "balanced";  // fast | balanced | reference (gl/quality_preset.h)
  bool mipmaps = false;             // build the atlas's and cube map's mip chains; presets sample them trilinear
  // Set: replaces the preset's error-bounded refinement, texels of the atlas face; 0 = off.
  std::optional<float> max_direction_error;
};

struct Config {
  SocketsConfig sockets;
  TcpConfig tcp;
  StateConfig state;
  GlConfig gl;
  // face_size, gutter, arrangement ("layout"). The face size defaults to the built-in room's capture
  // size, so a default daemon resamples nothing.
  AtlasLayout atlas{.face_size = 256};
  RenderQualityConfig quality;  // read from [atlas] too: quality, mipmaps, max_direction_error
  LimitsConfig limits;
  SceneConfig scene;
  std::vector<Pose> presets;  // next-pose cycles scene.pose, then these in order
  std::optional<GpioConfig> gpio;
  std::optional<CameraConfig> camera;
};

std::string_view action_name(GpioAction a);            // "next-scene", ...
std::string_view output_mode_name(GpioOutputMode m);   // "heartbeat", "rendering"
std::string_view camera_mode_name(CameraMode m);       // "fisheye-upper-hemisphere", "single-face"
std::string_view scene_mesh_name(const SceneMesh& m);  // "uv-sphere", "icosphere", "torus", "smooth-cube"

}  // namespace envmap::kiosk
