// Non-blocking socket reads and writes that carry file descriptors (SCM_RIGHTS) on Unix sockets: the
// daemon's connections and the client library's both go through these.
//
// Received descriptors arrive close-on-exec (MSG_CMSG_CLOEXEC) and owned; at most kMaxFdsPerRead are
// accepted per read, and a read whose control data was truncated (more fds than fit) reports it, so
// the caller can treat the stream as broken: the kernel has already closed the ones that did not fit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "common/unique_fd.h"

namespace envmap {

inline constexpr size_t kMaxFdsPerRead = 4;

enum class IoStatus {
  Ok,          // `bytes` were transferred (may be fewer than asked)
  WouldBlock,  // nothing now; wait for readiness
  Closed,      // the peer closed its end (read of 0 bytes) or reset it
  Error,       // any other failure; `error` holds errno
};

struct ReadResult {
  IoStatus status = IoStatus::Ok;
  size_t bytes = 0;
  bool fds_truncated = false;  // MSG_CTRUNC: the peer sent more fds than kMaxFdsPerRead
  int error = 0;
};

// Reads into `buffer`, appending any received descriptors to `fds`.
ReadResult read_with_fds(int socket_fd, std::span<uint8_t> buffer, std::vector<UniqueFd>& fds);

struct WriteResult {
  IoStatus status = IoStatus::Ok;
  size_t bytes = 0;
  int error = 0;
};

// Writes up to `data.size()` bytes with MSG_NOSIGNAL. When `fd` >= 0 it travels as SCM_RIGHTS with
// these bytes (on a stream socket the kernel delivers it with the first of them), so callers pass it
// only with the first write of a message.
WriteResult write_with_fd(int socket_fd, std::span<const uint8_t> data, int fd = -1);

// Whether the socket can pass descriptors (AF_UNIX).
bool is_unix_socket(int socket_fd);

}  // namespace envmap
