// Runs the envmapd binary on a temporary socket for the integration tests, with software GL.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "daemon_in_temp_dir.h"
#include "server_test_support.h"
#include "test_client.h"

namespace envmap::server::testing {

// The daemon binary: $ENVMAPD_BINARY, else the compile-time ENVMAPD_BINARY (when the build defines
// it), else the build tree's daemon/server/envmapd next to this test's tests/ directory.
inline std::string envmapd_binary() {
  if (const char* env = std::getenv("ENVMAPD_BINARY"); env && env[0]) return env;
#ifdef ENVMAPD_BINARY
  return ENVMAPD_BINARY;
#else
  char self[4096];
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) return "envmapd";
  std::string path(self, static_cast<size_t>(n));
  path = path.substr(0, path.rfind('/'));  // .../build/tests
  return path.substr(0, path.rfind('/')) + "/daemon/server/envmapd";
#endif
}

class DaemonProcess : public envmap::test::DaemonInTempDir {
 public:
  // Starts envmapd with `extra` arguments; false (with `why`) when it exits before listening (no GL).
  bool start(const std::vector<std::string>& extra, std::string& why) {
    std::vector<std::string> argv = {envmapd_binary(), "--socket", socket(), "--log-level", "info"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return spawn(
        std::move(argv), [&] { return TestClient::connect(socket()).has_value(); }, std::chrono::seconds(60), why);
  }

  // Sends `sig` and waits (at most `timeout`) for the exit status; nothing on timeout (then killed).
  std::optional<int> stop(int sig = SIGTERM, std::chrono::milliseconds timeout = std::chrono::milliseconds(20000)) {
    return process().stop(sig, timeout);
  }

  void signal(int sig) { process().signal(sig); }
  int fd_count() const { return open_fd_count("/proc/" + std::to_string(process().pid()) + "/fd"); }
  pid_t pid() const { return process().pid(); }
};

}  // namespace envmap::server::testing
