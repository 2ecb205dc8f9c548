// Everything envmapd is configured with (the configuration file, kiosk_config.h, then the command
// line, envmapd --help). Defaults are the documented ones; every limit can only be lowered below the
// protocol's ceilings (protocol/limits.h).
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/log.h"
#include "geometry/atlas_layout.h"
#include "kiosk/config.h"
#include "protocol/limits.h"
#include "protocol/messages.h"
#include "server/render_service.h"
#include "server/scene_state.h"

namespace envmap::server {

// What only the configuration file says: the kiosk's scene and poses and its hardware. A
// value-initialised KioskSettings is a daemon without a file: the built-in default scene, no GPIO, no
// camera (and so no libgpiod or libcamera call).
struct KioskSettings {
  // The scene selected after the built-in default is loaded (and again on SIGHUP); none: the default.
  std::optional<protocol::SelectScene> scene;
  // The kiosk view: renders that ask for exactly default_pose are rendered from the current kiosk
  // pose, which next-pose steps through default_pose, then presets (kiosk_controller.h).
  kiosk::Pose default_pose{.name = "default"};
  std::vector<kiosk::Pose> presets;
  std::optional<kiosk::GpioConfig> gpio;
  std::optional<kiosk::CameraConfig> camera;
  // The configured atlas: its face size, gutter and arrangement reach the renderer
  // (RenderServiceOptions), which resamples environment faces of another size to the face size.
  AtlasLayout atlas;
};

struct ServerConfig {
  std::string socket_path;  // empty: default_socket_path()
  unsigned socket_mode = 0660;
  std::string socket_group;        // chgrp of the socket file the daemon binds; empty: unchanged
  std::optional<std::string> tcp;  // HOST:PORT; absent: no TCP listener
  bool tcp_allow_remote = false;
  // Where the scene clients set is saved and restored from (state_store.h); empty: not saved.
  std::string state_directory;

  protocol::Limits limits;  // effective limits, announced in hello_reply
  size_t max_clients = 64;  // further connections get one busy error and are closed
  size_t max_meshes = 16;   // uploaded meshes alive at once, daemon-wide

  // The resource model (transport.h, request_handler.h, work_queue.h; SPEC.md §10).
  uint64_t memory_budget = uint64_t{512} << 20;  // everything clients can make the daemon hold
  size_t max_connections_per_peer = 16;          // per uid of a Unix peer (all TCP peers are one)
  size_t max_meshes_per_peer = 8;
  uint64_t max_mesh_bytes_per_peer = 0;           // 0: a quarter of the memory budget
  size_t max_memfd_frames = 4;                    // in flight per connection
  uint64_t max_memfd_bytes = 0;                   // in flight per connection; 0: an eighth of the budget
  std::vector<uint32_t> persistent_mesh_uids{0};  // peers whose keep_mesh is honoured (root by default)
  std::chrono::milliseconds hello_timeout{5000};  // a connection must say hello within this
  std::chrono::milliseconds idle_timeout{0};      // 0: none; else close connections idle this long
  std::chrono::milliseconds hang_timeout{30000};  // a worker job without progress this long is hung:
                                                  // the watchdog is no longer fed
  // Per-client output bound. A reply that does not fit disconnects the client (logged): with the
  // backpressure below this only happens to a client that stopped reading.
  size_t max_output_bytes = 0;                       // 0: limits.max_frame_bytes
  size_t read_pause_bytes = 1 << 20;                 // stop reading a client's requests while this much is unsent
  size_t render_ready_bytes = 256 << 10;             // render for a client only when at most this much is unsent
  std::chrono::milliseconds stall_timeout{10000};    // unsent output with no progress: disconnect
  std::chrono::milliseconds shutdown_timeout{5000};  // SIGTERM: the longest wait for in-flight replies

  RenderServiceOptions render;
  SceneConfig scene;
  size_t uv_cache_entries = 8;
  // GL renders in flight daemon-wide: 2 makes the next render's UV buffer on the UV thread while the
  // GL thread draws the current one; 1 runs them one after the other (the baseline the throughput
  // benchmark measures the overlap against).
  size_t render_pipeline_depth = 2;
  bool handle_signals = true;  // SIGTERM/SIGINT/SIGHUP through a signalfd

  KioskSettings kiosk;
  // SIGHUP re-reads the configuration through this (main.cpp: the file and --set again) and applies
  // its scene and poses; empty: SIGHUP reloads the scene it has. Sockets, GL and devices need a restart.
  std::function<Result<KioskSettings>()> reread_settings;
};

}  // namespace envmap::server
