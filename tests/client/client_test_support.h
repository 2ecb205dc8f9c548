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

#include "daemon_in_temp_dir.h"
#include "envmapd/client.h"
#include "temp_dir.h"

namespace envmapd::testing {

using envmap::ChildProcess;
using envmap::Result;
using envmap::Status;

using envmap::test::TempDir;

// The daemon's options in every client test: a small room and sphere keep each frame quick, and the
// fast preset (one sample, no refinement, no box projection) is the frame and the buffer these tests
// compute themselves; a test of the presets names one in its request.
inline constexpr int kFaceSize = 64;
inline constexpr size_t kSphereTriangles = 800;

class Daemon : public envmap::test::DaemonInTempDir {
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
    return spawn(
        {binary, "--socket", socket(), "--backend", "egl-surfaceless", "--face-size", std::to_string(kFaceSize),
         "--sphere-triangles", std::to_string(kSphereTriangles), "--quality", "fast"},
        [&] { return Client::connect(endpoint()).ok(); }, std::chrono::seconds(30), why, " (no GL?)");
  }

  ~Daemon() { process().stop(SIGTERM, std::chrono::milliseconds(5000)); }

  Endpoint endpoint() const { return Endpoint::unix_socket(socket()); }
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
