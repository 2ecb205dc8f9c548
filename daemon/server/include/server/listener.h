// Listening sockets: a Unix socket by default, TCP only when configured and then on loopback unless
// the configuration explicitly allows other addresses. All are non-blocking and close-on-exec.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>

#include "common/result.h"
#include "common/unique_fd.h"

namespace envmap::server {

// $XDG_RUNTIME_DIR/envmapd.sock when XDG_RUNTIME_DIR is set (a user's daemon), else
// /run/envmapd/envmapd.sock (the system service's RuntimeDirectory).
std::string default_socket_path();

struct UnixListenOptions {
  std::string path;
  mode_t mode = 0660;  // applied to the socket file explicitly, whatever the umask
  int backlog = 64;
};

// A bound Unix listener. Its destructor unlinks the socket file, but only if the path still names the
// file this listener created (same device and inode): a second daemon that replaced it keeps its own.
class UnixListener {
 public:
  // A path that exists is handled this way, never by blindly unlinking it:
  //  - not a socket (a regular file, a directory, a symlink): refused, left alone;
  //  - a socket something answers on (another envmapd): refused, "already in use";
  //  - a socket nobody answers on (ECONNREFUSED: a daemon that died): stale, unlinked and replaced.
  // The file is created under umask 0177 and then chmod()ed to `mode`, so it is never more open than
  // asked for, not even between bind and chmod.
  static Result<UnixListener> listen(const UnixListenOptions& options);
  UnixListener(UnixListener&& other) noexcept;
  UnixListener& operator=(UnixListener&& other) noexcept;
  ~UnixListener();

  int fd() const { return fd_.get(); }
  const std::string& path() const { return path_; }

 private:
  UnixListener() = default;
  void unlink_if_ours();
  UniqueFd fd_;
  std::string path_;
  dev_t dev_ = 0;
  ino_t ino_ = 0;
};

struct TcpListenOptions {
  std::string host = "127.0.0.1";  // numeric IPv4/IPv6 or "localhost"
  uint16_t port = 0;               // 0: the kernel picks (tests), see bound_port
  bool allow_non_loopback = false;
  int backlog = 64;
};

// "HOST:PORT" or "[V6]:PORT" (a bare ":PORT" means 127.0.0.1).
Result<TcpListenOptions> parse_tcp_address(const std::string& text);

// Fails on a non-loopback address unless allow_non_loopback; SO_REUSEADDR, TCP_NODELAY on accepts.
Result<UniqueFd> listen_tcp(const TcpListenOptions& options);
Result<uint16_t> bound_port(int fd);

// accept4(NONBLOCK | CLOEXEC); an invalid fd when nothing is pending (EAGAIN) or the peer already
// left (ECONNABORTED); EMFILE and the like are errors the caller logs and survives.
Result<UniqueFd> accept_connection(int listen_fd);

}  // namespace envmap::server
