// A connected pair of Unix sockets for a test, each end owned; a test that cannot make one cannot
// run at all, so a failure aborts.
#pragma once

#include <sys/socket.h>

#include <cstdlib>

#include "common/unique_fd.h"

namespace envmap::test {

inline void socket_pair(UniqueFd& a, UniqueFd& b, int type = SOCK_STREAM) {
  int fds[2] = {-1, -1};
  if (::socketpair(AF_UNIX, type | SOCK_CLOEXEC, 0, fds) != 0) std::abort();
  a.reset(fds[0]);
  b.reset(fds[1]);
}

}  // namespace envmap::test
