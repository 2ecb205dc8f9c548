#include <algorithm>
#include <cstdio>

#include "cli.h"

namespace envmapctl {

int report(const envmapd::Error& error) {
  std::fprintf(stderr, "envmapctl: %s\n", error.describe().c_str());
  switch (error.kind) {
    case envmapd::ErrorKind::Daemon: return kExitDaemonError;
    case envmapd::ErrorKind::Connect: return kExitCannotConnect;
    case envmapd::ErrorKind::Usage: return kExitUsage;
    default: return kExitFailure;
  }
}

int report_usage(const std::string& message) {
  std::fprintf(stderr, "envmapctl: %s\n", message.c_str());
  return kExitUsage;
}

int report_failure(const std::string& message) {
  std::fprintf(stderr, "envmapctl: %s\n", message.c_str());
  return kExitFailure;
}

std::optional<envmapd::Client> open_session(const GlobalOptions& options, int& exit_code) {
  envmapd::ClientOptions client_options;
  client_options.request_timeout = std::chrono::milliseconds(options.timeout_ms);
  client_options.connect_timeout = std::chrono::milliseconds(std::min(options.timeout_ms, 5000u));
  std::optional<envmapd::Expected<envmapd::Client>> connected;
  if (!options.tcp.empty()) {
    envmapd::Expected<envmapd::Endpoint> tcp = envmapd::Endpoint::parse_tcp(options.tcp);
    if (!tcp) {
      exit_code = report(tcp.error());
      return std::nullopt;
    }
    connected = envmapd::Client::connect(tcp.value(), client_options);
  } else if (!options.socket.empty()) {
    connected = envmapd::Client::connect(envmapd::Endpoint::unix_socket(options.socket), client_options);
  } else {
    connected = envmapd::Client::connect_default(client_options);  // the user's daemon, then the system's
  }
  envmapd::Expected<envmapd::Client>& client = *connected;
  if (!client) {
    exit_code = report(client.error());
    return std::nullopt;
  }
  if (envmapd::Expected<envmap::protocol::HelloReply> hello = client->hello("envmapctl"); !hello) {
    exit_code = report(hello.error());
    return std::nullopt;
  }
  return std::move(client).value();
}

envmap::protocol::Vec3f vec3_of(const std::vector<float>& v) {
  return v.size() == 3 ? envmap::protocol::Vec3f{v[0], v[1], v[2]} : envmap::protocol::Vec3f{};
}

}  // namespace envmapctl
