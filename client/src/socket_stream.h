// The byte stream under the client: connect with a timeout, send everything before a deadline, and
// receive bytes together with any fds the daemon passed (SCM_RIGHTS), all with poll() so that no call
// blocks past its deadline. The socket stays non-blocking throughout.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>

#include "common/unique_fd.h"
#include "envmapd/client_error.h"
#include "envmapd/endpoint.h"

namespace envmapd::detail {

using envmap::UniqueFd;

using Clock = std::chrono::steady_clock;

class SocketStream {
 public:
  static Expected<SocketStream> connect(const Endpoint& endpoint, std::chrono::milliseconds timeout);
  // Takes over a connected socket and makes it non-blocking and close-on-exec.
  static SocketStream adopt(int fd, bool fds_allowed);

  // Writes all of `bytes` (MSG_NOSIGNAL: a closed peer is an error, not SIGPIPE).
  Expected<Done> send_all(std::span<const uint8_t> bytes, Clock::time_point deadline);
  // Waits for bytes, then reads what is there into `buffer`; fds that came with them are appended
  // to `fds`, close-on-exec (MSG_CMSG_CLOEXEC). Returns the byte count; 0 never (a clean close is
  // ErrorKind::Closed).
  Expected<size_t> receive(std::span<uint8_t> buffer, std::deque<UniqueFd>& fds, Clock::time_point deadline);

  bool fds_allowed() const { return fds_allowed_; }
  bool valid() const { return fd_.valid(); }
  void close() { fd_.reset(); }

 private:
  SocketStream(UniqueFd fd, bool fds_allowed) : fd_(std::move(fd)), fds_allowed_(fds_allowed) {}
  // Waits until the socket is readable (POLLIN) or writable (POLLOUT), or the deadline passes.
  Expected<Done> wait(short events, Clock::time_point deadline, const char* what);

  UniqueFd fd_;
  bool fds_allowed_ = false;
};

}  // namespace envmapd::detail
