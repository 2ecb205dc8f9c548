#include "common/socket_io.h"

#include <sys/socket.h>

#include <cerrno>
#include <cstring>

namespace envmap {

ReadResult read_with_fds(int socket_fd, std::span<uint8_t> buffer, std::vector<UniqueFd>& fds) {
  ReadResult result;
  iovec iov{buffer.data(), buffer.size()};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int) * kMaxFdsPerRead)];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  ssize_t n;
  do {
    n = ::recvmsg(socket_fd, &msg, MSG_CMSG_CLOEXEC | MSG_DONTWAIT);
  } while (n < 0 && errno == EINTR);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return {IoStatus::WouldBlock, 0, false, 0};
    if (errno == ECONNRESET) return {IoStatus::Closed, 0, false, errno};
    return {IoStatus::Error, 0, false, errno};
  }
  // Own every descriptor that arrived before looking at anything else, so none can leak.
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_RIGHTS || c->cmsg_len < CMSG_LEN(0)) continue;
    const size_t count = (c->cmsg_len - CMSG_LEN(0)) / sizeof(int);
    for (size_t i = 0; i < count; ++i) {
      int fd;
      std::memcpy(&fd, CMSG_DATA(c) + i * sizeof(int), sizeof fd);  // CMSG_DATA need not be int-aligned
      fds.emplace_back(fd);
    }
  }
  result.fds_truncated = (msg.msg_flags & MSG_CTRUNC) != 0;
  if (n == 0) {
    result.status = IoStatus::Closed;
    return result;
  }
  result.bytes = static_cast<size_t>(n);
  return result;
}

WriteResult write_with_fd(int socket_fd, std::span<const uint8_t> data, int fd) {
  iovec iov{const_cast<uint8_t*>(data.data()), data.size()};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))];
  if (fd >= 0) {
    std::memset(control, 0, sizeof control);
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    cmsghdr* c = CMSG_FIRSTHDR(&msg);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_RIGHTS;
    c->cmsg_len = CMSG_LEN(sizeof(int));
    std::memcpy(CMSG_DATA(c), &fd, sizeof fd);
  }
  ssize_t n;
  do {
    n = ::sendmsg(socket_fd, &msg, MSG_NOSIGNAL | MSG_DONTWAIT);
  } while (n < 0 && errno == EINTR);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return {IoStatus::WouldBlock, 0, 0};
    if (errno == EPIPE || errno == ECONNRESET) return {IoStatus::Closed, 0, errno};
    return {IoStatus::Error, 0, errno};
  }
  return {IoStatus::Ok, static_cast<size_t>(n), 0};
}

bool is_unix_socket(int socket_fd) {
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  return ::getsockname(socket_fd, reinterpret_cast<sockaddr*>(&ss), &len) == 0 && ss.ss_family == AF_UNIX;
}

}  // namespace envmap
