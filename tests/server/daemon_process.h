// Runs the envmapd binary on a temporary socket for the integration tests, with software GL.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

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
  path = path.substr(0, path.rfind('/'));                // .../build/tests
  return path.substr(0, path.rfind('/')) + "/daemon/server/envmapd";
#endif
}

class DaemonProcess {
 public:
  // Starts envmapd with `extra` arguments; false (with `why`) when it exits before listening (no GL).
  bool start(const std::vector<std::string>& extra, std::string& why) {
    socket_ = dir_.file("envmapd.sock");
    log_ = dir_.file("envmapd.log");
    std::vector<std::string> args = {envmapd_binary(), "--socket", socket_, "--log-level", "info"};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      FILE* f = std::freopen(log_.c_str(), "w", stderr);
      (void)f;
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      if (TestClient::connect(socket_)) return true;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        why = "envmapd exited during start-up: " + log_text();
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    why = "envmapd did not listen within 60 s";
    return false;
  }

  // Sends `sig` and waits (at most `timeout`) for the exit status; nothing on timeout (then killed).
  std::optional<int> stop(int sig = SIGTERM, std::chrono::milliseconds timeout = std::chrono::milliseconds(20000)) {
    if (pid_ <= 0) return std::nullopt;
    ::kill(pid_, sig);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
    return std::nullopt;
  }

  ~DaemonProcess() { stop(SIGKILL, std::chrono::milliseconds(5000)); }

  void signal(int sig) { ::kill(pid_, sig); }
  int fd_count() const { return open_fd_count("/proc/" + std::to_string(pid_) + "/fd"); }
  const std::string& socket() const { return socket_; }
  pid_t pid() const { return pid_; }
  std::string log_text() const {
    return envmap::test::read_text_file(log_);
  }

 private:
  TempDir dir_;
  std::string socket_;
  std::string log_;
  pid_t pid_ = -1;
};

}  // namespace envmap::server::testing
