// Runs a command (envmapd, or systemd-socket-activate around it) with extra environment variables,
// its stdout and stderr in one log file, for the kiosk integration tests.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server_test_support.h"
#include "text_file.h"

namespace envmap::server::testing {

// What the daemon suites ask of a process's output.
inline bool contains(const std::string& haystack, const std::string& needle) { return haystack.find(needle) != std::string::npos; }

class KioskProcess {
 public:
  KioskProcess(std::vector<std::string> args, std::vector<std::pair<std::string, std::string>> env = {})
      : args_(std::move(args)), env_(std::move(env)), log_(dir_.file("output.log")) {}
  ~KioskProcess() { stop(SIGKILL, std::chrono::milliseconds(5000)); }

  void start() {
    pid_ = ::fork();
    if (pid_ != 0) return;
    for (auto& [k, v] : env_) ::setenv(k.c_str(), v.c_str(), 1);
    if (std::freopen(log_.c_str(), "w", stderr) == nullptr) ::_exit(126);
    ::dup2(STDERR_FILENO, STDOUT_FILENO);
    std::vector<char*> argv;
    for (std::string& a : args_) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    ::_exit(127);
  }

  // Waits for the exit status (at most `timeout`); nothing if still running.
  std::optional<int> wait(std::chrono::milliseconds timeout = std::chrono::milliseconds(60000)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return std::nullopt;
  }
  std::optional<int> run(std::chrono::milliseconds timeout = std::chrono::milliseconds(60000)) {
    start();
    return wait(timeout);
  }
  std::optional<int> stop(int sig = SIGTERM, std::chrono::milliseconds timeout = std::chrono::milliseconds(20000)) {
    if (pid_ <= 0) return std::nullopt;
    ::kill(pid_, sig);
    std::optional<int> status = wait(timeout);
    if (!status && pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
    return status;
  }
  void signal(int sig) { ::kill(pid_, sig); }
  bool running() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }

  std::string output() const {
    return envmap::test::read_text_file(log_);
  }

 private:
  TempDir dir_;
  std::vector<std::string> args_;
  std::vector<std::pair<std::string, std::string>> env_;
  std::string log_;
  pid_t pid_ = -1;
};

}  // namespace envmap::server::testing
