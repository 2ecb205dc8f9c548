// A daemon run as a child process in a temporary directory of its own, with its socket and its log
// file there. The server's integration tests (tests/server/daemon_process.h) and the client suites
// (tests/client/client_test_support.h) both start envmapd this way; they differ only in its
// arguments and in how they see that it listens, so the spawning, the wait and the member order
// (the process stopped before its directory goes) are kept here once.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "temp_dir.h"
#include "test_support/child_process.h"
#include "text_file.h"

namespace envmap::test {

class DaemonInTempDir {
 public:
  DaemonInTempDir() : socket_(dir_.file("envmapd.sock")), log_(dir_.file("envmapd.log")) {}

  // Spawns `argv` (its stderr into the log file) and waits up to `timeout` for `listening` to hold.
  // False, with `why`, when it cannot be spawned or exits first: "envmapd <what happened><hint>: <its log>".
  bool spawn(std::vector<std::string> argv, const std::function<bool()>& listening, std::chrono::milliseconds timeout,
             std::string& why, const std::string& hint = "") {
    Result<ChildProcess> child = ChildProcess::spawn({.argv = std::move(argv), .log_path = log_});
    if (!child) {
      why = child.error().message;
      return false;
    }
    process_ = std::move(child.value());
    const Status ready = process_.wait_ready(listening, timeout);
    if (!ready) why = "envmapd " + ready.error().message + hint + ": " + log_text();
    return ready.ok();
  }

  const TempDir& dir() const { return dir_; }
  const std::string& socket() const { return socket_; }
  std::string log_text() const { return read_text_file(log_); }

 protected:
  ChildProcess& process() { return process_; }
  const ChildProcess& process() const { return process_; }

 private:
  TempDir dir_;
  std::string socket_;
  std::string log_;
  ChildProcess process_;  // declared after dir_: stopped before the directory goes
};

}  // namespace envmap::test
