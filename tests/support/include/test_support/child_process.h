// A child program the tests, the benchmarks and the thin-client example start (envmapd above all):
// argv[0] looked up on PATH, stderr (and stdout, if asked) into a log file, extra environment
// variables on top of ours. One implementation of spawning, waiting with a deadline and stopping, so
// that none of them leaves a zombie or a running daemon behind: the destructor kills and reaps.
//
// posix_spawnp, not fork: the callers are multi-threaded (GoogleTest, the benchmark's threads), and
// a forked child of a threaded process may only call async-signal-safe functions before exec.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/result.h"

namespace envmap {

struct ChildOptions {
  std::vector<std::string> argv{};                         // argv[0]: a path, or a name looked up on PATH
  std::string log_path{};                                  // the child's stderr; empty: ours
  bool stdout_to_log = false;                              // stdout into the same file (otherwise it is ours)
  std::vector<std::pair<std::string, std::string>> env{};  // set on top of our environment
};

class ChildProcess {
 public:
  static Result<ChildProcess> spawn(const ChildOptions& options);

  ChildProcess() = default;
  ChildProcess(ChildProcess&& other) noexcept : pid_(std::exchange(other.pid_, -1)) {}
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();  // SIGKILL and reap, if still running

  // Polls `ready` every 20 ms until it holds. An Error when the child exits first (its status
  // given) or `timeout` passes.
  Status wait_ready(const std::function<bool()>& ready, std::chrono::milliseconds timeout);
  // The exit status (128 + the signal for a signalled child), or nothing if it still runs after
  // `timeout`.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  // Sends `sig` and waits up to `timeout` for the exit status; nothing when it had to be killed
  // (SIGKILL after the timeout) or was not running.
  std::optional<int> stop(int sig, std::chrono::milliseconds timeout);
  void signal(int sig) const;

  bool running() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }

 private:
  explicit ChildProcess(pid_t pid) : pid_(pid) {}
  pid_t pid_ = -1;
};

}  // namespace envmap
