#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include <cerrno>
#include <charconv>
#include <cstring>

#include "server/listener.h"

namespace envmap::server {

namespace {

bool is_loopback(const sockaddr* sa) {
  if (sa->sa_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(sa);
    return (ntohl(in->sin_addr.s_addr) >> 24) == 127;  // 127.0.0.0/8
  }
  if (sa->sa_family == AF_INET6) {
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(sa);
    return IN6_IS_ADDR_LOOPBACK(&in6->sin6_addr);
  }
  return false;
}

}  // namespace

Result<TcpListenOptions> parse_tcp_address(const std::string& text) {
  TcpListenOptions options;
  std::string host;
  std::string port;
  if (!text.empty() && text.front() == '[') {
    const size_t close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':')
      return Error{"TCP address '" + text + "': expected [V6ADDR]:PORT"};
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const size_t colon = text.rfind(':');
    if (colon == std::string::npos) return Error{"TCP address '" + text + "': expected HOST:PORT"};
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
  }
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc{} || end != port.data() + port.size() || value > 65535)
    return Error{"TCP address '" + text + "': port must be a number in [0, 65535]"};
  options.host = host.empty() ? "127.0.0.1" : host;
  options.port = static_cast<uint16_t>(value);
  return options;
}

Result<UniqueFd> listen_tcp(const TcpListenOptions& options) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  // Only numeric addresses and "localhost": a name that DNS resolves is no basis for a bind decision.
  if (options.host != "localhost") hints.ai_flags |= AI_NUMERICHOST;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(options.port);
  if (int rc = ::getaddrinfo(options.host.c_str(), port.c_str(), &hints, &found); rc != 0)
    return Error{"TCP address " + options.host + ": " + ::gai_strerror(rc)};
  std::string last_error = "no address";
  UniqueFd result;
  for (addrinfo* ai = found; ai != nullptr && !result; ai = ai->ai_next) {
    if (!options.allow_non_loopback && !is_loopback(ai->ai_addr)) {
      last_error = options.host + " is not a loopback address (pass --tcp-allow-remote to bind it)";
      continue;
    }
    UniqueFd fd(::socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, ai->ai_protocol));
    if (!fd) {
      last_error = std::string("socket: ") + std::strerror(errno);
      continue;
    }
    const int one = 1;
    ::setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd.get(), ai->ai_addr, ai->ai_addrlen) != 0 || ::listen(fd.get(), options.backlog) != 0) {
      last_error = "bind " + options.host + ":" + port + ": " + std::strerror(errno);
      continue;
    }
    result = std::move(fd);
  }
  ::freeaddrinfo(found);
  if (!result) return Error{last_error};
  return result;
}

Result<uint16_t> bound_port(int fd) {
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&ss), &len) != 0)
    return Error{std::string("getsockname: ") + std::strerror(errno)};
  if (ss.ss_family == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in*>(&ss)->sin_port);
  if (ss.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6*>(&ss)->sin6_port);
  return Error{"not a TCP socket"};
}

Result<UniqueFd> accept_connection(int listen_fd) {
  UniqueFd fd(::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
  if (fd) {
    sockaddr_storage ss{};
    socklen_t len = sizeof ss;
    if (::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&ss), &len) == 0 &&
        (ss.ss_family == AF_INET || ss.ss_family == AF_INET6)) {
      const int one = 1;  // replies are whole frames: no Nagle delay on the last segment
      ::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    }
    return fd;
  }
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ECONNABORTED || errno == EINTR) return UniqueFd{};
  return Error{std::string("accept4: ") + std::strerror(errno)};
}

}  // namespace envmap::server
