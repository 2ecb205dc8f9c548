// Runs a command (envmapd, or systemd-socket-activate around it) with extra environment variables,
// its stdout and stderr in one log file, for the kiosk integration tests.
#pragma once

#include <signal.h>

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server_test_support.h"
#include "test_support/child_process.h"
#include "text_file.h"

namespace envmap::server::testing {

// What the daemon suites ask of a process's output.
inline bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

class KioskProcess {
 public:
  KioskProcess(std::vector<std::string> args, std::vector<std::pair<std::string, std::string>> env = {})
      : options_{.argv = std::move(args),
                 .log_path = dir_.file("output.log"),
                 .stdout_to_log = true,
                 .env = std::move(env)} {}

  // A program that cannot be started reads as one that exited 127, as a shell reports it.
  void start() {
    Result<ChildProcess> child = ChildProcess::spawn(options_);
    if (child)
      process_ = std::move(child.value());
    else
      spawn_failed_ = true;
  }

  // Waits for the exit status (at most `timeout`); nothing if still running.
  std::optional<int> wait(std::chrono::milliseconds timeout = std::chrono::milliseconds(60000)) {
    if (spawn_failed_) {
      spawn_failed_ = false;
      return 127;
    }
    return process_.wait(timeout);
  }
  std::optional<int> run(std::chrono::milliseconds timeout = std::chrono::milliseconds(60000)) {
    start();
    return wait(timeout);
  }
  std::optional<int> stop(int sig = SIGTERM, std::chrono::milliseconds timeout = std::chrono::milliseconds(20000)) {
    return process_.stop(sig, timeout);
  }
  void signal(int sig) { process_.signal(sig); }
  bool running() const { return process_.running(); }
  pid_t pid() const { return process_.pid(); }

  std::string output() const { return envmap::test::read_text_file(options_.log_path); }

 private:
  TempDir dir_;
  ChildOptions options_;
  bool spawn_failed_ = false;
  ChildProcess process_;  // declared after dir_: stopped before the directory goes
};

}  // namespace envmap::server::testing
