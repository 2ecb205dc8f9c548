#include "daemon_client.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>
#include <variant>

namespace envmap::bench {

namespace {

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

int connect_unix(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

// ---- DaemonProcess ----------------------------------------------------------------------------------

Result<DaemonProcess> DaemonProcess::start(const DaemonOptions& options) {
  if (::access(options.binary.c_str(), X_OK) != 0)
    return Error{"envmapd not found or not executable: " + options.binary};
  std::string templ = (std::filesystem::temp_directory_path() / "envmap-bench-XXXXXX").string();
  if (::mkdtemp(templ.data()) == nullptr) return Error{errno_text("mkdtemp")};
  DaemonProcess d;
  d.dir_ = templ;
  d.socket_ = templ + "/envmapd.sock";
  Result<ChildProcess> child =
      ChildProcess::spawn({.argv = {options.binary, "--socket", d.socket_, "--backend", options.backend, "--face-size",
                                    std::to_string(options.face_size), "--sphere-triangles",
                                    std::to_string(options.sphere_triangles), "--log-level", "warning"}});
  if (!child) return child.error();
  d.process_ = std::move(child.value());
  // Ready once the socket accepts a connection.
  const Status ready = d.process_.wait_ready(
      [&] {
        const int fd = connect_unix(d.socket_);
        if (fd >= 0) ::close(fd);
        return fd >= 0;
      },
      options.start_timeout);
  if (!ready) return Error{"envmapd " + ready.error().message};
  return d;
}

DaemonProcess::DaemonProcess(DaemonProcess&& o) noexcept
    : process_(std::move(o.process_)), dir_(std::move(o.dir_)), socket_(std::move(o.socket_)) {
  o.dir_.clear();
}

DaemonProcess::~DaemonProcess() { stop(); }

void DaemonProcess::stop() {
  process_.stop(SIGTERM, std::chrono::seconds(5));
  if (!dir_.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
    dir_.clear();
  }
}

// ---- DaemonConnection -------------------------------------------------------------------------------

Result<DaemonConnection> DaemonConnection::connect(const std::string& socket_path) {
  const int fd = connect_unix(socket_path);
  if (fd < 0) return Error{errno_text(("connect " + socket_path).c_str())};
  return DaemonConnection(fd);
}

DaemonConnection::DaemonConnection(DaemonConnection&& o) noexcept
    : fd_(o.fd_),
      next_id_(o.next_id_),
      reader_(std::move(o.reader_)),
      fds_(std::move(o.fds_)),
      buffer_(std::move(o.buffer_)) {
  o.fd_ = -1;
  o.fds_.clear();
}

DaemonConnection::~DaemonConnection() {
  for (int f : fds_) ::close(f);
  if (fd_ >= 0) ::close(fd_);
}

Status DaemonConnection::send_all(const std::vector<uint8_t>& bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Error{errno_text("send to envmapd")};
    done += static_cast<size_t>(n);
  }
  return ok_status();
}

Result<ReceivedReply> DaemonConnection::receive(uint64_t id, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    protocol::ReadStep step = reader_.next();
    if (auto* frame = std::get_if<protocol::Frame>(&step)) {
      int fd = -1;
      if (frame->header.fd_attached() && !fds_.empty()) {
        fd = fds_.front();
        fds_.pop_front();
      }
      // frame and uv_buffer are laid out by the version hello chose (SPEC.md §8).
      protocol::DecodeResult<protocol::Reply> reply = protocol::decode_reply(*frame, protocol::Limits{}, version_);
      if (reply)
        if (const auto* hello = std::get_if<protocol::HelloReply>(&reply.value())) version_ = hello->version;
      if (!reply) {
        if (fd >= 0) ::close(fd);
        return Error{"undecodable reply from envmapd"};
      }
      if (frame->header.request_id != id) {  // not ours (cannot happen with one request at a time)
        if (fd >= 0) ::close(fd);
        continue;
      }
      return ReceivedReply{std::move(reply.value()), fd};
    }
    if (std::holds_alternative<protocol::FramingError>(step)) return Error{"broken framing from envmapd"};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return Error{"envmapd did not answer in time"};
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
    // recvmsg with room for descriptors (SCM_RIGHTS), close-on-exec.
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int) * 8)];
    iovec iov{buffer_.data(), buffer_.size()};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_CMSG_CLOEXEC);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n < 0) return Error{errno_text("recvmsg from envmapd")};
    if (n == 0) return Error{"envmapd closed the connection"};
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_RIGHTS) continue;
      const size_t count = (c->cmsg_len - CMSG_LEN(0)) / sizeof(int);
      for (size_t i = 0; i < count; ++i) {
        int f = -1;
        std::memcpy(&f, CMSG_DATA(c) + i * sizeof(int), sizeof(int));
        fds_.push_back(f);
      }
    }
    reader_.feed(std::span<const uint8_t>(buffer_.data(), static_cast<size_t>(n)));
  }
}

}  // namespace envmap::bench
