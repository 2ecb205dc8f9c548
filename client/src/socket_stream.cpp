#include "socket_stream.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "common/socket_io.h"

namespace envmapd::detail {
namespace {

Error os_error(ErrorKind kind, const std::string& what, int err) {
  return Error{.kind = kind, .message = what + ": " + std::strerror(err)};
}

int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  if (left <= 0) return 0;
  return left > 1'000'000 ? 1'000'000 : static_cast<int>(left);
}

Expected<UniqueFd> connect_unix(const std::string& path, Clock::time_point deadline) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof addr.sun_path) {
    return Error{.kind = ErrorKind::Usage,
                 .message = "socket path \"" + path + "\" is empty or longer than " +
                            std::to_string(sizeof addr.sun_path - 1) + " bytes"};
  }
  std::memcpy(addr.sun_path, path.data(), path.size());
  UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return os_error(ErrorKind::Connect, "socket", errno);
  for (;;) {
    if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) return fd;
    // A Unix connect does not go "in progress": EAGAIN means the daemon's backlog is full for now.
    if (errno == EINTR) continue;
    if (errno != EAGAIN || Clock::now() >= deadline)
      return os_error(ErrorKind::Connect, "cannot connect to " + path, errno);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

Expected<UniqueFd> connect_tcp(const std::string& host, uint16_t port, Clock::time_point deadline) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const std::string where = "tcp " + host + ":" + std::to_string(port);
  if (int rc = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found); rc != 0) {
    return Error{.kind = ErrorKind::Connect, .message = "cannot resolve " + where + ": " + ::gai_strerror(rc)};
  }
  Error last{.kind = ErrorKind::Connect, .message = "cannot connect to " + where + ": no address"};
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    UniqueFd fd(::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol));
    if (!fd.valid()) {
      last = os_error(ErrorKind::Connect, "socket", errno);
      continue;
    }
    int err = 0;
    if (::connect(fd.get(), a->ai_addr, a->ai_addrlen) != 0) {
      err = errno;
      if (err == EINPROGRESS) {
        pollfd p{fd.get(), POLLOUT, 0};
        const int ready = ::poll(&p, 1, remaining_ms(deadline));
        socklen_t len = sizeof err;
        if (ready <= 0)
          err = ready == 0 ? ETIMEDOUT : errno;
        else if (::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &err, &len) != 0)
          err = errno;
      }
    }
    if (err == 0) {
      // Requests are small and answers awaited: do not let Nagle hold a request back.
      const int one = 1;
      ::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      ::freeaddrinfo(found);
      return fd;
    }
    last = os_error(ErrorKind::Connect, "cannot connect to " + where, err);
  }
  ::freeaddrinfo(found);
  return last;
}

}  // namespace

Expected<SocketStream> SocketStream::connect(const Endpoint& endpoint, std::chrono::milliseconds timeout) {
  const Clock::time_point deadline = Clock::now() + timeout;
  Expected<UniqueFd> fd = endpoint.kind == Endpoint::Kind::Unix ? connect_unix(endpoint.path, deadline)
                                                                : connect_tcp(endpoint.host, endpoint.port, deadline);
  if (!fd) return fd.error();
  return SocketStream(std::move(fd).value(), endpoint.kind == Endpoint::Kind::Unix);
}

SocketStream SocketStream::adopt(int fd, bool fds_allowed) {
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);
  return SocketStream(UniqueFd(fd), fds_allowed);
}

Expected<Done> SocketStream::wait(short events, Clock::time_point deadline, const char* what) {
  for (;;) {
    pollfd p{fd_.get(), events, 0};
    const int ready = ::poll(&p, 1, remaining_ms(deadline));
    if (ready > 0) return Done{};
    if (ready == 0) return Error{.kind = ErrorKind::Timeout, .message = std::string("timed out ") + what};
    if (errno != EINTR) return os_error(ErrorKind::Closed, "poll", errno);
  }
}

Expected<Done> SocketStream::send_all(std::span<const uint8_t> bytes, Clock::time_point deadline) {
  if (!fd_.valid()) return Error{.kind = ErrorKind::Closed, .message = "the connection is closed"};
  size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd_.get(), bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n > 0) {
      sent += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      if (Expected<Done> w = wait(POLLOUT, deadline, "sending a request"); !w) return w.error();
      continue;
    }
    return os_error(ErrorKind::Closed, "send", n < 0 ? errno : EPIPE);
  }
  return Done{};
}

Expected<size_t> SocketStream::receive(std::span<uint8_t> buffer, std::deque<UniqueFd>& fds,
                                       Clock::time_point deadline) {
  if (!fd_.valid()) return Error{.kind = ErrorKind::Closed, .message = "the connection is closed"};
  for (;;) {
    // Received fds arrive close-on-exec and owned (common/socket_io.h), so none leaks whatever happens next.
    std::vector<UniqueFd> received;
    const envmap::ReadResult r = envmap::read_with_fds(fd_.get(), buffer, received);
    for (UniqueFd& fd : received) fds.push_back(std::move(fd));
    if (r.status == envmap::IoStatus::WouldBlock) {
      if (Expected<Done> w = wait(POLLIN, deadline, "waiting for the daemon's answer"); !w) return w.error();
      continue;
    }
    if (r.fds_truncated) {
      return Error{.kind = ErrorKind::Protocol,
                   .message = "the daemon passed more file descriptors than one read can hold"};
    }
    if (r.status == envmap::IoStatus::Error || (r.status == envmap::IoStatus::Closed && r.error != 0))
      return os_error(ErrorKind::Closed, "recvmsg", r.error);
    if (r.status == envmap::IoStatus::Closed)
      return Error{.kind = ErrorKind::Closed, .message = "the daemon closed the connection"};
    return r.bytes;
  }
}

}  // namespace envmapd::detail
