// envmapd: the environment-mapping daemon. Reads the configuration file (--config, else
// /etc/envmapd/envmapd.toml when it exists) and --set overrides, lets command-line flags override
// both, and runs the Server until SIGTERM. Also envmapd --check-config [PATH] and --list-cameras.
// Exit status: 0 after a clean stop, 1 when start-up fails (a configuration error included), 2 on a
// bad command line. Logs go to stderr.
// CLI11 2.1 trips GCC 12's -Wnull-dereference inside its own headers (a false positive); the pragma
// covers only what is parsed here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

#include <malloc.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "common/log.h"
#include "io/tone_map.h"
#include "kiosk/camera_source.h"
#include "kiosk/config_file.h"
#include "kiosk/settings_table.h"
#include "server/kiosk_config.h"
#include "server/listener.h"
#include "server/memfd.h"
#include "server/server.h"

using namespace envmap::server;
using envmap::log_error;
using envmap::log_info;
using envmap::LogLevel;
using envmap::parse_log_level;
using envmap::set_log_level;
using envmap::set_log_program;
namespace kiosk = envmap::kiosk;

namespace {

// envmapd --list-cameras: 0 with at least one camera, 1 (and why) otherwise.
int list_cameras() {
  envmap::Result<std::vector<kiosk::CameraInfo>> cameras = kiosk::list_cameras();
  if (!cameras) {
    std::fprintf(stderr, "envmapd: --list-cameras: %s\n", cameras.error().message.c_str());
    return 1;
  }
  const std::string text = kiosk::format_camera_list(cameras.value());
  std::fputs(text.c_str(), cameras->empty() ? stderr : stdout);
  return cameras->empty() ? 1 : 0;
}

// The configuration file and the --set overrides; `used` says whether they say anything (a missing
// default file and no --set: the daemon keeps its built-in defaults, as before there was a file).
struct LoadedConfig {
  kiosk::Config config;
  bool used = false;
};

envmap::Result<LoadedConfig> load_file_config(const std::string& explicit_path,
                                              const kiosk::ConfigOverrides& overrides) {
  LoadedConfig out;
  envmap::Result<kiosk::Config> c = explicit_path.empty() ? kiosk::load_config_if_present(kiosk::kDefaultConfigPath)
                                                          : kiosk::load_config(explicit_path);
  if (!c) return c.error();
  out.config = std::move(c.value());
  std::error_code ec;
  out.used = !explicit_path.empty() || !overrides.empty() || std::filesystem::exists(kiosk::kDefaultConfigPath, ec);
  if (envmap::Status s = kiosk::apply_overrides(out.config, overrides); !s) return s.error();
  return out;
}

// "512M", "1G", "300000000": a byte count with an optional K, M or G suffix (powers of 1024).
bool parse_bytes(const std::string& text, uint64_t& out) {
  size_t used = 0;
  unsigned long long n = 0;
  try {
    n = std::stoull(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  const std::string suffix = text.substr(used);
  unsigned shift = 0;
  if (suffix == "K" || suffix == "k")
    shift = 10;
  else if (suffix == "M" || suffix == "m")
    shift = 20;
  else if (suffix == "G" || suffix == "g")
    shift = 30;
  else if (!suffix.empty())
    return false;
  if (n > (~0ull >> shift)) return false;
  out = static_cast<uint64_t>(n) << shift;
  return true;
}

// One row of the settings table as a CLI11 option: the value bound in place with the row's bounds, or
// for milliseconds a whole number converted when parsed.
template <class T>
void add_setting_option(CLI::App& app, const char* flag, T& value, double lo, double hi, const char* help) {
  app.add_option(flag, value, help)->check(CLI::Range(static_cast<T>(lo), static_cast<T>(hi)))->capture_default_str();
}
void add_setting_option(CLI::App& app, const char* flag, std::chrono::milliseconds& value, double lo, double hi,
                        const char* help) {
  app.add_option_function<uint64_t>(
         flag, [&value](const uint64_t& ms) { value = std::chrono::milliseconds(ms); }, help)
      ->check(CLI::Range(static_cast<uint64_t>(lo), static_cast<uint64_t>(hi)))
      ->default_str(std::to_string(value.count()));
}

static_assert(kiosk::kMinExposureStops == static_cast<double>(envmap::io::kMinExposureStops) &&
                  kiosk::kMaxExposureStops == static_cast<double>(envmap::io::kMaxExposureStops),
              "the settings table's exposure bounds are io's");

// Makes freed memory go back to the system, so that the RSS falls again after a client released a
// large mesh or environment (the memory budget counts what the daemon holds, and systemd's MemoryMax
// counts what the kernel sees). glibc serves large blocks with mmap and unmaps them on free, but by
// default it raises that threshold to the size of each large block freed (up to 32 MiB): after the
// first mesh is released, later meshes come from the heap, whose free space is kept. A fixed
// threshold turns that adjustment off; the trim threshold bounds what a heap keeps at its top.
void return_freed_memory_to_the_system() {
  mallopt(M_MMAP_THRESHOLD, 256 << 10);
  mallopt(M_TRIM_THRESHOLD, 1 << 20);
}

// The names of `values` (a gl enumeration's list), for CLI::IsMember.
template <class E, size_t N, class Name>
std::vector<std::string> names_of(const E (&values)[N], Name name) {
  std::vector<std::string> out;
  for (E value : values) out.emplace_back(name(value));
  return out;
}

// envmapd's command line: the server's configuration as the flags set it, and what is parsed or
// combined with the configuration file after parsing (configure).
struct CommandLine {
  ServerConfig config;
  envmap::protocol::Limits lowered = envmap::protocol::Limits::protocol_maximum();
  std::string log_level = "info";
  std::string config_path;
  std::vector<std::string> assignments;
  std::string check_path;
  std::string socket_mode = "0660";
  unsigned stall_ms = static_cast<unsigned>(ServerConfig{}.stall_timeout.count());
  unsigned shutdown_ms = static_cast<unsigned>(ServerConfig{}.shutdown_timeout.count());
  unsigned hang_ms = static_cast<unsigned>(ServerConfig{}.hang_timeout.count());
  std::string memory_budget = "512M";
  bool want_cameras = false;
  std::string quality, readback;  // names, parsed by configure
};

// Every flag, its check and its help, bound to `c`.
void declare_options(CLI::App& app, CommandLine& c) {
  ServerConfig& config = c.config;
  envmap::protocol::Limits& lowered = c.lowered;
  std::string &log_level = c.log_level, &config_path = c.config_path, &check_path = c.check_path;
  std::string &socket_mode = c.socket_mode, &memory_budget = c.memory_budget;
  std::string &quality = c.quality, &readback = c.readback;
  std::vector<std::string>& assignments = c.assignments;
  unsigned &stall_ms = c.stall_ms, &shutdown_ms = c.shutdown_ms, &hang_ms = c.hang_ms;
  bool& want_cameras = c.want_cameras;
  app.set_version_flag("--version", "envmapd " ENVMAPD_VERSION);
  app.add_option("--config", config_path,
                 std::string("configuration file (default ") + kiosk::kDefaultConfigPath + ", if it exists)");
  app.add_option("--set", assignments,
                 "override a configuration key, KEY=VALUE (repeatable), e.g. --set atlas.gutter=4");
  app.add_option(
         "--check-config", check_path,
         "validate the configuration file (default: --config or the default path), print the report, exit 0 or 1")
      ->expected(0, 1);
  app.add_flag("--list-cameras", want_cameras, "list the cameras [camera] id can name, exit 0 (1 when there is none)");
  app.add_option("--socket", config.socket_path, "Unix socket path (default " + default_socket_path() + ")");
  app.add_option("--socket-mode", socket_mode, "permissions of the socket file, octal")->capture_default_str();
  auto* tcp =
      app.add_option("--tcp", config.tcp, "also listen on TCP HOST:PORT (loopback only unless --tcp-allow-remote)");
  app.add_flag("--tcp-allow-remote", config.tcp_allow_remote, "allow --tcp on a non-loopback address")->needs(tcp);
  app.add_option("--state-dir", config.state_directory,
                 "save the scene clients set in this directory and restore it at start (default: [state] directory, "
                 "else $STATE_DIRECTORY from systemd's StateDirectory=, else none)");
  app.add_option("--backend", config.render.backend,
                 "GL backend: auto, egl-device, egl-gbm, egl-surfaceless, osmesa, none")
      ->capture_default_str();
  app.add_flag("--backend-fallback", config.render.backend_fallback,
               "if the named --backend fails, try the ones after it in the auto order (logged as a warning)");
  app.add_option("--sphere-triangles", config.scene.sphere_triangles, "tessellation of the default mirror sphere")
      ->check(CLI::Range(size_t{6}, size_t{4} << 20))
      ->capture_default_str();
  app.add_flag("--mipmaps", config.render.mipmaps,
               "build mip chains for the atlas and cube map and sample them trilinear (memory 4/3; a version 3 render "
               "may ask for bilinear)");
  quality = std::string(envmap::gl::quality_preset_name(config.render.quality));
  app.add_option("--quality", quality,
                 "quality preset of the frames and UV buffers requests leave to the daemon: fast (one sample per "
                 "pixel, no refinement, no box projection), balanced (2x2 samples, refinement to 0.1 texel, box "
                 "projection in the captured room), reference (4x4 samples, refinement to 0.05 texel)")
      ->check(CLI::IsMember(names_of(envmap::gl::kQualityPresets, envmap::gl::quality_preset_name)))
      ->capture_default_str();
  app.add_option_function<float>(
         "--max-direction-error", [&config](const float& t) { config.render.max_direction_error = t; },
         "error-bounded refinement of the atlas modes' UV buffers, texels of the atlas face (0: off); replaces the "
         "quality preset's bound (a version 3 request may set its own)")
      ->check(CLI::Range(0.0f, static_cast<float>(kiosk::kMaxDirectionErrorTexels)));
  readback = std::string(envmap::gl::readback_mode_name(config.render.readback));
  app.add_option("--readback", readback,
                 "how frames leave the GPU: pixel-buffer (the copy runs while the next frame draws; GLES 3 or GL 3.2), "
                 "direct (glReadPixels after the draw), auto (pixel-buffer on a GPU, direct on software rasterisers "
                 "such as llvmpipe, where a pixel buffer only adds a copy)")
      ->check(CLI::IsMember(names_of(envmap::gl::kReadbackModes, envmap::gl::readback_mode_name)))
      ->capture_default_str();
  // The settings the configuration file has too, with its bounds (kiosk/settings_table.h).
#define ENVMAP_SETTING_OPTION(flag, section, key, file_member, server_member, lo, hi, help) \
  add_setting_option(app, flag, config.server_member, lo, hi, help);
  ENVMAP_SHARED_SETTINGS(ENVMAP_SETTING_OPTION)
#undef ENVMAP_SETTING_OPTION
#define ENVMAP_LOWERED_OPTION(flag, key, help) app.add_option(flag, lowered.key, help)->capture_default_str();
  ENVMAP_LOWERED_LIMITS(ENVMAP_LOWERED_OPTION)
#undef ENVMAP_LOWERED_OPTION
  app.add_option("--stall-timeout-ms", stall_ms, "disconnect a client whose unsent replies make no progress this long")
      ->capture_default_str();
  app.add_option("--shutdown-timeout-ms", shutdown_ms, "on SIGTERM, the longest wait for in-flight replies")
      ->capture_default_str();
  app.add_option(
         "--memory-budget", memory_budget,
         "memory all clients together may make the daemon hold (meshes, scene, bodies, replies, memfd frames, work), "
         "bytes with an optional K/M/G suffix")
      ->capture_default_str();
  app.add_option("--hang-timeout-ms", hang_ms, "a worker job without progress this long stops the watchdog pings")
      ->check(CLI::Range(1000u, 3600000u))
      ->capture_default_str();
  app.add_option("--uv-cache-entries", config.uv_cache_entries, "UV buffers kept")
      ->check(CLI::Range(size_t{1}, size_t{1024}))
      ->capture_default_str();
  app.add_option("--render-pipeline-depth", config.render_pipeline_depth,
                 "GL renders in flight: 2 makes the next client's UV buffer while the current frame draws (with "
                 "pixel-buffer readback, while the one before it is read back too), 1 one after the other")
      ->check(CLI::Range(size_t{1}, size_t{2}))
      ->capture_default_str();
  app.add_option("--log-level", log_level, "debug, info, warning or error")->capture_default_str();
}

// After parsing: the log level, --list-cameras and --check-config (which exit), the configuration
// file merged under the flags, the values that need parsing. An exit status, or nothing to run the
// server with c.config.
std::optional<int> configure(const CLI::App& app, CommandLine& c) {
  ServerConfig& config = c.config;
  envmap::protocol::Limits& lowered = c.lowered;
  std::string &log_level = c.log_level, &config_path = c.config_path, &check_path = c.check_path;
  std::string &socket_mode = c.socket_mode, &memory_budget = c.memory_budget;
  std::string &quality = c.quality, &readback = c.readback;
  std::vector<std::string>& assignments = c.assignments;
  unsigned &stall_ms = c.stall_ms, &shutdown_ms = c.shutdown_ms, &hang_ms = c.hang_ms;
  bool& want_cameras = c.want_cameras;
  const envmap::protocol::Limits ceiling = envmap::protocol::Limits::protocol_maximum();
  config.render.readback = envmap::gl::parse_readback_mode(readback).value_or(envmap::gl::ReadbackMode::Auto);
  config.render.quality = envmap::gl::parse_quality_preset(quality).value_or(envmap::gl::kDefaultQualityPreset);

  envmap::Result<LogLevel> level = parse_log_level(log_level);
  if (!level) {
    std::fprintf(stderr, "envmapd: %s\n", level.error().message.c_str());
    return 2;
  }
  set_log_level(level.value());
  set_log_program("envmapd");

  if (want_cameras) return list_cameras();
  kiosk::ConfigOverrides overrides;
  for (const std::string& a : assignments) {
    if (envmap::Status s = kiosk::add_override(overrides, a); !s) {
      std::fprintf(stderr, "envmapd: --set: %s\n", s.error().message.c_str());
      return 2;
    }
  }
  if (app.count("--check-config")) {
    const std::string path = !check_path.empty()    ? check_path
                             : !config_path.empty() ? config_path
                                                    : kiosk::kDefaultConfigPath;
    const kiosk::ConfigCheck check = kiosk::check_config(path, overrides);
    std::fputs(check.report.c_str(), check.ok ? stdout : stderr);
    return check.ok ? 0 : 1;
  }
  envmap::Result<LoadedConfig> file = load_file_config(config_path, overrides);
  if (!file) {
    log_error("configuration:\n" + file.error().message);
    return 1;
  }
  if (!parse_bytes(memory_budget, config.memory_budget) || config.memory_budget < kiosk::kMinMemoryBudget ||
      config.memory_budget > kiosk::kMaxMemoryBudget) {
    log_error("--memory-budget must be a byte count from 16M to 16T, such as 512M or 1G");
    return 2;
  }
  config.hang_timeout = std::chrono::milliseconds(hang_ms);
  const auto given = [&app](std::string_view flag) { return app.count(std::string(flag)) > 0; };
  // The --max-* flags lower the protocol's limits, never raise them: a value above a ceiling is as
  // much an error as one below a floor (it used to be clamped silently).
  if (auto bad = lowered.check()) {
    log_error("limits: " + *bad);
    return 2;
  }
  if (file->used) {
    if (envmap::Status s = apply_file_config(file->config, given, lowered, config); !s) {
      log_error("configuration: " + s.error().message);
      return 1;
    }
    // One journal record per line of the summary: log() folds newlines (a record is one line), and
    // one record of every section would be a line too long to read in `journalctl`.
    const std::string summary = kiosk::describe_config(file->config);
    for (size_t at = 0; at < summary.size();) {
      const size_t end = std::min(summary.find('\n', at), summary.size());
      if (end > at) log_info("configuration: " + summary.substr(at, end - at));
      at = end + 1;
    }
    // SIGHUP reads the same file and overrides again.
    config.reread_settings = [config_path, overrides]() -> envmap::Result<KioskSettings> {
      envmap::Result<LoadedConfig> again = load_file_config(config_path, overrides);
      if (!again) return again.error();
      return kiosk_settings_of(again->config);
    };
  } else {
    config.limits = ceiling.lowered_to(lowered);
  }

  if (!file->used || given("--socket-mode")) try {
      size_t used = 0;
      config.socket_mode = static_cast<unsigned>(std::stoul(socket_mode, &used, 8));
      if (used != socket_mode.size() || config.socket_mode > 0777) throw std::invalid_argument("mode");
    } catch (const std::exception&) {
      log_error("--socket-mode must be an octal mode such as 0660");
      return 2;
    }
  if (auto bad = config.limits.check()) {
    log_error("limits: " + *bad);
    return 2;
  }
  // systemd's StateDirectory= names the directory it made (several are separated by colons).
  if (const char* state = std::getenv("STATE_DIRECTORY"); config.state_directory.empty() && state && state[0])
    config.state_directory = std::string(state).substr(0, std::string(state).find(':'));
  config.stall_timeout = std::chrono::milliseconds(stall_ms);
  config.shutdown_timeout = std::chrono::milliseconds(shutdown_ms);
  return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
  return_freed_memory_to_the_system();
  CommandLine c;
  CLI::App app{"envmapd: renders mirror objects with omnidirectional environment mapping for clients on a socket"};
  declare_options(app, c);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // --help and --version on stdout (help2man reads them), errors on stderr
  }
  if (std::optional<int> exit_status = configure(app, c)) return *exit_status;
  const ServerConfig& config = c.config;
  envmap::Result<std::unique_ptr<Server>> server = Server::create(config, KioskDevices::system());
  if (!server) {
    log_error(server.error().message);
    return 1;
  }
  if (std::optional<std::string> notice = envmap::server::small_pages_notice()) log_info(*notice);
  return server.value()->run();
}
