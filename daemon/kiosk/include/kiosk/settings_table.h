// The daemon's numeric settings that both the configuration file and envmapd's command line set, one
// row each, so that the key, the flag, the range and the help are written once. Three places expand
// the rows:
//   - the file's reader (src/config_schema*.cpp): each key of its section, with its range;
//   - envmapd's command line (server/src/main.cpp): each flag, with the same range and the help;
//   - the merge (server/src/kiosk_config.cpp): the file's value, unless the flag was given.
// kiosk_config_test checks that a default kiosk::Config and a default server::ServerConfig agree on
// every row, so neither side's default drifts from the other's.
//
// X(flag, section, key, file member, server member, lo, hi, help): the file member is a kiosk::Config
// member path, the server member a server::ServerConfig member path (a number, or milliseconds for
// a *_ms key); lo and hi bound the value on both sides, inclusively.
//
// Not here, each for its reason: the socket, TCP, backend and state-directory settings (strings and
// flags whose file form differs: [tcp] host and port against --tcp HOST:PORT; [state] directory falls
// back to $STATE_DIRECTORY); --memory-budget (the command line takes
// K/M/G suffixes; the file's key has the same bounds, kMinMemoryBudget and kMaxMemoryBudget); the
// protocol's lowered limits (ENVMAP_LOWERED_LIMITS below: optional in the file, checked by
// protocol::Limits::check on both sides); --mipmaps (a flag); --quality (a name); --max-direction-error
// (unset is a value of its own: the quality preset's bound, kMaxDirectionErrorTexels below); and the
// settings only one side has.
#pragma once

#include <cstdint>

namespace envmap::kiosk {

inline constexpr uint64_t kMinMemoryBudget = uint64_t{16} << 20;
inline constexpr uint64_t kMaxMemoryBudget = uint64_t{1} << 44;
inline constexpr uint64_t kMaxQueueBytes = uint64_t{1} << 40;
inline constexpr uint64_t kMaxPeerBytes = uint64_t{1} << 44;
// io::kMinExposureStops and io::kMaxExposureStops (kiosk does not link io; main.cpp checks they agree).
inline constexpr double kMinExposureStops = -16.0;
inline constexpr double kMaxExposureStops = 16.0;
// --max-direction-error and [atlas] max_direction_error: texels of the atlas face, 0 = off.
inline constexpr double kMaxDirectionErrorTexels = 1000.0;
// [atlas] quality: the names of gl/quality_preset.h (kiosk does not depend on gl; a test checks).
inline constexpr const char* kQualityPresetNames[] = {"fast", "balanced", "reference"};

}  // namespace envmap::kiosk

// clang-format off
#define ENVMAP_SHARED_SETTINGS(X)                                                                              \
  X("--face-size", scene, environment_face_size, scene.environment_face_size, scene.face_size, 1, 4096,         \
    "cube face size of the built-in room, texels")                                                             \
  X("--env-exposure", scene, environment_exposure, scene.environment_exposure,                                 \
    scene.environment_exposure_stops, ::envmap::kiosk::kMinExposureStops, ::envmap::kiosk::kMaxExposureStops,   \
    "exposure in stops of uploaded HDR environments (.hdr, .exr; each upload adds its own): linear values "     \
    "times 2^stops, then the fitted ACES curve and sRGB")                                                       \
  X("--gutter", atlas, gutter, atlas.gutter, render.atlas_gutter, 1, 64,                                       \
    "atlas gutter, texels (0 is refused: a seam at every face edge)")                                           \
  X("--max-clients", limits, max_clients, limits.max_clients, max_clients, 1, 4096, "connections served at once") \
  X("--max-meshes", limits, max_meshes, limits.max_meshes, max_meshes, 1, 1024, "uploaded meshes alive at once") \
  X("--max-output-bytes", limits, max_output_bytes, limits.max_output_bytes, max_output_bytes, 0,              \
    ::envmap::kiosk::kMaxQueueBytes,                                                                            \
    "unsent reply bytes per client; a reply that does not fit is answered limit_exceeded (0: max frame bytes)") \
  X("--max-connections-per-peer", limits, max_connections_per_peer, limits.max_connections_per_peer,           \
    max_connections_per_peer, 1, 4096, "connections per uid of a Unix peer (all TCP peers count as one)")       \
  X("--max-meshes-per-peer", limits, max_meshes_per_peer, limits.max_meshes_per_peer, max_meshes_per_peer, 1,  \
    1024, "uploaded meshes per peer")                                                                           \
  X("--max-mesh-bytes-per-peer", limits, max_mesh_bytes_per_peer, limits.max_mesh_bytes_per_peer,              \
    max_mesh_bytes_per_peer, 0, ::envmap::kiosk::kMaxPeerBytes,                                                 \
    "bytes of uploaded meshes per peer (0: a quarter of the budget)")                                           \
  X("--max-memfd-frames", limits, max_memfd_frames, limits.max_memfd_frames, max_memfd_frames, 1, 1024,        \
    "memfd frames (and version 2 memfd atlases) in flight per connection (SPEC.md section 6)")                  \
  X("--max-memfd-bytes", limits, max_memfd_bytes, limits.max_memfd_bytes, max_memfd_bytes, 0,                  \
    ::envmap::kiosk::kMaxPeerBytes, "bytes of memfd frames in flight per connection (0: an eighth of the budget)") \
  X("--hello-timeout-ms", limits, hello_timeout_ms, limits.hello_timeout_ms, hello_timeout, 100, 3600000,      \
    "close a connection that sends no hello this long")                                                         \
  X("--idle-timeout-ms", limits, idle_timeout_ms, limits.idle_timeout_ms, idle_timeout, 0, 86400000,           \
    "close a connection idle this long (0: never)")

// The protocol limits a deployment may lower (never raise): X(flag, key, help). The key is both the
// [limits] key (optional: absent keeps the protocol's) and the protocol::Limits member.
#define ENVMAP_LOWERED_LIMITS(X)                                                                  \
  X("--max-frame-bytes", max_frame_bytes, "largest frame either way (lowers the protocol limit)") \
  X("--max-string-bytes", max_string_bytes, "longest string")                                     \
  X("--max-image-dimension", max_image_dimension, "largest width or height")                      \
  X("--max-mesh-vertices", max_mesh_vertices, "largest upload_mesh")                              \
  X("--max-mesh-indices", max_mesh_indices, "largest upload_mesh index count")                    \
  X("--max-scene-triangles", max_scene_triangles, "largest built-in object")
// clang-format on
