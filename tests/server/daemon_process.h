// Runs the envmapd binary on a temporary socket for the integration tests, with software GL.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/child_process.h"
#include "server_test_support.h"
#include "test_client.h"
#include "text_file.h"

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

class DaemonProcess {
 public:
  // Starts envmapd with `extra` arguments; false (with `why`) when it exits before listening (no GL).
  bool start(const std::vector<std::string>& extra, std::string& why) {
    socket_ = dir_.file("envmapd.sock");
    log_ = dir_.file("envmapd.log");
    ChildOptions options{.argv = {envmapd_binary(), "--socket", socket_, "--log-level", "info"}, .log_path = log_};
    options.argv.insert(options.argv.end(), extra.begin(), extra.end());
    Result<ChildProcess> child = ChildProcess::spawn(options);
    if (!child) {
      why = child.error().message;
      return false;
    }
    process_ = std::move(child.value());
    const Status ready =
        process_.wait_ready([&] { return TestClient::connect(socket_).has_value(); }, std::chrono::seconds(60));
    if (!ready) why = "envmapd " + ready.error().message + ": " + log_text();
    return ready.ok();
  }

  // Sends `sig` and waits (at most `timeout`) for the exit status; nothing on timeout (then killed).
  std::optional<int> stop(int sig = SIGTERM, std::chrono::milliseconds timeout = std::chrono::milliseconds(20000)) {
    return process_.stop(sig, timeout);
  }

  void signal(int sig) { process_.signal(sig); }
  int fd_count() const { return open_fd_count("/proc/" + std::to_string(process_.pid()) + "/fd"); }
  const std::string& socket() const { return socket_; }
  pid_t pid() const { return process_.pid(); }
  std::string log_text() const { return envmap::test::read_text_file(log_); }

 private:
  TempDir dir_;
  std::string socket_;
  std::string log_;
  ChildProcess process_;  // declared after dir_: stopped before the directory goes
};

}  // namespace envmap::server::testing
