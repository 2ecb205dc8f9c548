// Shared by the server suites: socket pairs, temp directories, and the process's open fd count.
#pragma once

#include <dirent.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "common/unique_fd.h"
#include "socket_pair.h"
#include "temp_dir.h"

namespace envmap::server::testing {

using envmap::test::socket_pair;

// Entries of /proc/self/fd (or another process's), without the directory's own fd.
inline int open_fd_count(const std::string& proc_fd_dir = "/proc/self/fd") {
  DIR* d = ::opendir(proc_fd_dir.c_str());
  if (!d) return -1;
  int n = 0;
  while (dirent* e = ::readdir(d))
    if (e->d_name[0] != '.') ++n;
  ::closedir(d);
  return proc_fd_dir == "/proc/self/fd" ? n - 1 : n;
}

using envmap::test::TempDir;

}  // namespace envmap::server::testing
