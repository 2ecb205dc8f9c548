// Where the daemon listens: a Unix socket path (the default) or a TCP host and port.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "envmapd/client_error.h"

namespace envmapd {

struct Endpoint {
  enum class Kind { Unix, Tcp };
  Kind kind = Kind::Unix;
  std::string path;  // Unix
  std::string host;  // Tcp: numeric IPv4/IPv6 or a name getaddrinfo resolves ("localhost")
  uint16_t port = 0;

  static Endpoint unix_socket(std::string path);
  static Endpoint tcp(std::string host, uint16_t port);
  // "HOST:PORT" or "[V6]:PORT"; a bare ":PORT" means 127.0.0.1 (as envmapd's --tcp).
  static Expected<Endpoint> parse_tcp(const std::string& text);

  // "/run/envmapd/envmapd.sock", "tcp 127.0.0.1:7000": for messages.
  std::string describe() const;
};

// The socket the daemon listens on when started without --socket, by the daemon's own rule:
// $XDG_RUNTIME_DIR/envmapd.sock when XDG_RUNTIME_DIR is set (a user's daemon), else
// /run/envmapd/envmapd.sock (the system service's RuntimeDirectory).
std::string default_socket_path();

// Where a client looks when it was given no socket, in order: the user's daemon
// ($XDG_RUNTIME_DIR/envmapd.sock, when XDG_RUNTIME_DIR is set), then the system service's socket.
// A desktop session has XDG_RUNTIME_DIR set even on a kiosk whose daemon is the system service, so
// trying only the first (the daemon's own rule) would never find that service.
std::vector<std::string> default_socket_paths();

}  // namespace envmapd
