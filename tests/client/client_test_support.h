// Helpers of the client suites: a temporary directory, and envmapd started on a socket in it with
// software GL (EGL surfaceless, llvmpipe). Tests skip when the binary is missing or GL is not there.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/child_process.h"
#include "envmapd/client.h"
#include "temp_dir.h"
#include "text_file.h"

namespace envmapd::testing {

using envmap::ChildProcess;
using envmap::Result;
using envmap::Status;

using envmap::test::TempDir;

// The daemon's options in every client test: a small room and sphere keep each frame quick.
inline constexpr int kFaceSize = 64;
inline constexpr size_t kSphereTriangles = 800;

class Daemon {
 public:
  // False, with `why`, when there is no binary or it exits before listening (no GL).
  bool start(std::string& why) {
#ifdef ENVMAPD_BINARY
    const std::string binary = ENVMAPD_BINARY;
#else
    const std::string binary;
#endif
    if (binary.empty() || ::access(binary.c_str(), X_OK) != 0) {
      why = "no envmapd binary at \"" + binary + "\"";
      return false;
    }
    socket_ = dir_.file("envmapd.sock");
    log_ = dir_.file("envmapd.log");
    Result<ChildProcess> child = ChildProcess::spawn(
        {.argv = {binary, "--socket", socket_, "--backend", "egl-surfaceless", "--face-size", std::to_string(kFaceSize),
                  "--sphere-triangles", std::to_string(kSphereTriangles)},
         .log_path = log_});
    if (!child) {
      why = child.error().message;
      return false;
    }
    process_ = std::move(child.value());
    const Status ready = process_.wait_ready([&] { return Client::connect(Endpoint::unix_socket(socket_)).ok(); },
                                             std::chrono::seconds(30));
    if (!ready) why = "envmapd " + ready.error().message + " (no GL?): " + log_text();
    return ready.ok();
  }

  ~Daemon() { process_.stop(SIGTERM, std::chrono::milliseconds(5000)); }

  const std::string& socket() const { return socket_; }
  Endpoint endpoint() const { return Endpoint::unix_socket(socket_); }
  const TempDir& dir() const { return dir_; }

  std::string log_text() const { return envmap::test::read_text_file(log_); }

 private:
  TempDir dir_;
  std::string socket_;
  std::string log_;
  ChildProcess process_;  // declared after dir_: stopped before the directory goes
};

// A suite that shares one daemon: started before its first test, stopped after its last; every test
// skips with the reason when it could not start (no binary, no GL).
class SharedDaemonTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = new Daemon;
    if (!daemon_->start(why_)) {
      delete daemon_;
      daemon_ = nullptr;
    }
  }
  static void TearDownTestSuite() {
    delete daemon_;
    daemon_ = nullptr;
  }
  void SetUp() override {
    if (daemon_ == nullptr) GTEST_SKIP() << why_;
  }

  static inline Daemon* daemon_ = nullptr;
  static inline std::string why_;
};

}  // namespace envmapd::testing
