#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "server/listener.h"

namespace envmap::server {

namespace {

std::string errno_text(const char* what, const std::string& path) {
  return std::string(what) + " " + path + ": " + std::strerror(errno);
}

Result<sockaddr_un> unix_address(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty()) return Error{"socket path is empty"};
  // sun_path must hold the path and its terminating NUL.
  if (path.size() >= sizeof addr.sun_path)
    return Error{"socket path is " + std::to_string(path.size()) + " bytes; at most " +
                 std::to_string(sizeof addr.sun_path - 1) + " fit in sockaddr_un"};
  std::memcpy(addr.sun_path, path.data(), path.size());
  return addr;
}

// Whether a socket file at `path` has a live listener behind it.
bool someone_listens(const sockaddr_un& addr) {
  // Non-blocking: a live server with a full backlog answers EAGAIN instead of blocking start-up.
  UniqueFd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!probe) return false;
  if (::connect(probe.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) return true;
  return errno != ECONNREFUSED && errno != ENOENT;
}

}  // namespace

std::string default_socket_path() {
  if (const char* xdg = std::getenv("XDG_RUNTIME_DIR"); xdg != nullptr && xdg[0] == '/')
    return std::string(xdg) + "/envmapd.sock";
  return "/run/envmapd/envmapd.sock";
}

Result<UnixListener> UnixListener::listen(const UnixListenOptions& options) {
  Result<sockaddr_un> addr = unix_address(options.path);
  if (!addr) return addr.error();
  if ((options.mode & ~07777u) != 0) return Error{"socket mode has bits outside 07777"};

  struct stat st {};
  if (::lstat(options.path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) return Error{options.path + " exists and is not a socket; not touching it"};
    if (someone_listens(addr.value())) return Error{options.path + " is in use by a running server"};
    if (::unlink(options.path.c_str()) != 0 && errno != ENOENT)
      return Error{errno_text("unlink stale socket", options.path)};
  } else if (errno != ENOENT) {
    return Error{errno_text("lstat", options.path)};
  }

  UnixListener listener;
  listener.fd_.reset(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!listener.fd_) return Error{std::string("socket(AF_UNIX): ") + std::strerror(errno)};
  // umask is process-wide; the daemon binds before it starts any thread.
  const mode_t old_umask = ::umask(0177);
  const int bound = ::bind(listener.fd_.get(), reinterpret_cast<const sockaddr*>(&addr.value()), sizeof addr.value());
  const int bind_errno = errno;
  ::umask(old_umask);
  if (bound != 0) {
    errno = bind_errno;
    return Error{errno_text("bind", options.path)};
  }
  if (::lstat(options.path.c_str(), &st) != 0) return Error{errno_text("lstat after bind", options.path)};
  listener.path_ = options.path;
  listener.dev_ = st.st_dev;
  listener.ino_ = st.st_ino;
  // From here the destructor removes the file on any failure.
  if (::chmod(options.path.c_str(), options.mode) != 0) return Error{errno_text("chmod", options.path)};
  if (::listen(listener.fd_.get(), options.backlog) != 0) return Error{errno_text("listen", options.path)};
  return listener;
}

UnixListener::UnixListener(UnixListener&& other) noexcept
    : fd_(std::move(other.fd_)), path_(std::move(other.path_)), dev_(other.dev_), ino_(other.ino_) {
  other.path_.clear();
}

UnixListener& UnixListener::operator=(UnixListener&& other) noexcept {
  if (this != &other) {
    unlink_if_ours();
    fd_ = std::move(other.fd_);
    path_ = std::move(other.path_);
    dev_ = other.dev_;
    ino_ = other.ino_;
    other.path_.clear();
  }
  return *this;
}

UnixListener::~UnixListener() { unlink_if_ours(); }

void UnixListener::unlink_if_ours() {
  if (path_.empty()) return;
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode) && st.st_dev == dev_ && st.st_ino == ino_)
    ::unlink(path_.c_str());
  path_.clear();
}

}  // namespace envmap::server
