#include "envmapd/endpoint.h"

#include <charconv>
#include <cstdlib>

namespace envmapd {

namespace {
constexpr const char* kSystemSocketPath = "/run/envmapd/envmapd.sock";  // envmapd.socket's ListenStream
}  // namespace

Endpoint Endpoint::unix_socket(std::string path) {
  Endpoint e;
  e.kind = Kind::Unix;
  e.path = std::move(path);
  return e;
}

Endpoint Endpoint::tcp(std::string host, uint16_t port) {
  Endpoint e;
  e.kind = Kind::Tcp;
  e.host = std::move(host);
  e.port = port;
  return e;
}

Expected<Endpoint> Endpoint::parse_tcp(const std::string& text) {
  const Error bad{.kind = ErrorKind::Usage, .message = "\"" + text + "\" is not HOST:PORT (or [V6]:PORT)"};
  const size_t colon = text.rfind(':');
  if (colon == std::string::npos) return bad;
  std::string host = text.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  if (host.empty()) host = "127.0.0.1";
  const std::string port_text = text.substr(colon + 1);
  unsigned port = 0;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc{} || end != port_text.data() + port_text.size() || port == 0 || port > 65535) return bad;
  return tcp(std::move(host), static_cast<uint16_t>(port));
}

std::string Endpoint::describe() const {
  if (kind == Kind::Unix) return path;
  const bool v6 = host.find(':') != std::string::npos;
  return "tcp " + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

std::vector<std::string> default_socket_paths() {
  std::vector<std::string> paths;
  if (const char* runtime = std::getenv("XDG_RUNTIME_DIR"); runtime != nullptr && runtime[0] != '\0') {
    paths.push_back(std::string(runtime) + "/envmapd.sock");
  }
  paths.push_back(kSystemSocketPath);
  return paths;
}

std::string default_socket_path() {
  if (const char* runtime = std::getenv("XDG_RUNTIME_DIR"); runtime != nullptr && runtime[0] != '\0') {
    return std::string(runtime) + "/envmapd.sock";
  }
  return kSystemSocketPath;
}

}  // namespace envmapd
