// Shared by the server suites: socket pairs, temp directories, and the process's open fd count.
#pragma once

#include <dirent.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "common/unique_fd.h"

namespace envmap::server::testing {

inline void socket_pair(UniqueFd& a, UniqueFd& b, int type = SOCK_STREAM) {
  int fds[2] = {-1, -1};
  if (::socketpair(AF_UNIX, type | SOCK_CLOEXEC, 0, fds) != 0) std::abort();
  a.reset(fds[0]);
  b.reset(fds[1]);
}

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

// A fresh directory under TMPDIR (or /tmp), removed with its contents at destruction.
class TempDir {
 public:
  TempDir() {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base && base[0] ? base : "/tmp") + "/envmapd-test-XXXXXX";
    if (!::mkdtemp(tmpl.data())) std::abort();
    path_ = tmpl;
  }
  ~TempDir() {
    const std::string cmd = "rm -rf '" + path_ + "'";
    if (std::system(cmd.c_str()) != 0) {
    }
  }
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

}  // namespace envmap::server::testing
