// envmapd: the environment-mapping daemon. Parses the command line into a ServerConfig and runs the
// Server until SIGTERM. Exit status: 0 after a clean stop, 1 when start-up fails, 2 on a bad command
// line. Logs go to stderr.
// CLI11 2.1 trips GCC 12's -Wnull-dereference inside its own headers (a false positive); the pragma
// covers only what is parsed here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

#include <cstdio>
#include <string>

#include "server/listener.h"
#include "server/log.h"
#include "server/server.h"

using namespace envmap::server;

int main(int argc, char** argv) {
  ServerConfig config;
  const envmap::protocol::Limits ceiling = envmap::protocol::Limits::protocol_maximum();
  envmap::protocol::Limits lowered = ceiling;
  std::string log_level = "info";
  std::string socket_mode = "0660";
  unsigned stall_ms = static_cast<unsigned>(config.stall_timeout.count());
  unsigned shutdown_ms = static_cast<unsigned>(config.shutdown_timeout.count());

  CLI::App app{"envmapd: renders mirror objects with omnidirectional environment mapping for clients on a socket"};
  app.add_option("--socket", config.socket_path, "Unix socket path (default " + default_socket_path() + ")");
  app.add_option("--socket-mode", socket_mode, "permissions of the socket file, octal")->capture_default_str();
  auto* tcp = app.add_option("--tcp", config.tcp, "also listen on TCP HOST:PORT (loopback only unless --tcp-allow-remote)");
  app.add_flag("--tcp-allow-remote", config.tcp_allow_remote, "allow --tcp on a non-loopback address")->needs(tcp);
  app.add_option("--backend", config.render.backend, "GL backend: auto, egl-device, egl-gbm, egl-surfaceless, osmesa, none")
      ->capture_default_str();
  app.add_option("--face-size", config.scene.face_size, "cube face size of the built-in room, texels")
      ->check(CLI::Range(1, 4096))->capture_default_str();
  app.add_option("--sphere-triangles", config.scene.sphere_triangles, "tessellation of the default mirror sphere")
      ->check(CLI::Range(size_t{6}, size_t{4} << 20))->capture_default_str();
  app.add_option("--gutter", config.render.atlas_gutter, "atlas gutter, texels")->check(CLI::Range(0, 64))->capture_default_str();
  app.add_option("--max-clients", config.max_clients, "connections served at once")->check(CLI::Range(size_t{1}, size_t{4096}))->capture_default_str();
  app.add_option("--max-meshes", config.max_meshes, "uploaded meshes alive at once")->check(CLI::Range(size_t{1}, size_t{1024}))->capture_default_str();
  app.add_option("--max-frame-bytes", lowered.max_frame_bytes, "largest frame either way (lowers the protocol limit)")->capture_default_str();
  app.add_option("--max-string-bytes", lowered.max_string_bytes, "longest string")->capture_default_str();
  app.add_option("--max-image-dimension", lowered.max_image_dimension, "largest width or height")->capture_default_str();
  app.add_option("--max-mesh-vertices", lowered.max_mesh_vertices, "largest upload_mesh")->capture_default_str();
  app.add_option("--max-mesh-indices", lowered.max_mesh_indices, "largest upload_mesh index count")->capture_default_str();
  app.add_option("--max-scene-triangles", lowered.max_scene_triangles, "largest built-in object")->capture_default_str();
  app.add_option("--max-output-bytes", config.max_output_bytes, "unsent reply bytes per client before it is disconnected (0: max frame bytes)")
      ->capture_default_str();
  app.add_option("--stall-timeout-ms", stall_ms, "disconnect a client whose unsent replies make no progress this long")->capture_default_str();
  app.add_option("--shutdown-timeout-ms", shutdown_ms, "on SIGTERM, the longest wait for in-flight replies")->capture_default_str();
  app.add_option("--uv-cache-entries", config.uv_cache_entries, "UV buffers kept")->check(CLI::Range(size_t{1}, size_t{1024}))->capture_default_str();
  app.add_option("--log-level", log_level, "debug, info, warning or error")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e, std::cerr, std::cerr) == 0 ? 0 : 2;  // --help goes to stderr too: stdout is unused
  }

  envmap::Result<LogLevel> level = parse_log_level(log_level);
  if (!level) {
    std::fprintf(stderr, "envmapd: %s\n", level.error().message.c_str());
    return 2;
  }
  set_log_level(level.value());
  route_gl_log();
  try {
    size_t used = 0;
    config.socket_mode = static_cast<unsigned>(std::stoul(socket_mode, &used, 8));
    if (used != socket_mode.size() || config.socket_mode > 0777) throw std::invalid_argument("mode");
  } catch (const std::exception&) {
    log_error("--socket-mode must be an octal mode such as 0660");
    return 2;
  }
  config.limits = ceiling.lowered_to(lowered);
  if (auto bad = config.limits.check()) {
    log_error("limits: " + *bad);
    return 2;
  }
  config.stall_timeout = std::chrono::milliseconds(stall_ms);
  config.shutdown_timeout = std::chrono::milliseconds(shutdown_ms);

  envmap::Result<std::unique_ptr<Server>> server = Server::create(config);
  if (!server) {
    log_error(server.error().message);
    return 1;
  }
  return server.value()->run();
}
