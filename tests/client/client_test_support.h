// Helpers of the client suites: a temporary directory, and envmapd started on a socket in it with
// software GL (EGL surfaceless, llvmpipe). Tests skip when the binary is missing or GL is not there.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "envmapd/client.h"
#include "text_file.h"

namespace envmapd::testing {

class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "envmapd-client-XXXXXX").string();
    path_ = ::mkdtemp(pattern.data()) ? pattern : std::string();
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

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
    std::vector<std::string> args = {binary, "--socket", socket_, "--backend", "egl-surfaceless",
                                     "--face-size", std::to_string(kFaceSize), "--sphere-triangles",
                                     std::to_string(kSphereTriangles)};
    pid_ = ::fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      if (std::freopen(log_.c_str(), "w", stderr) == nullptr) ::_exit(126);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline) {
      if (Client::connect(Endpoint::unix_socket(socket_))) return true;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        why = "envmapd exited during start-up (no GL?): " + log_text();
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    why = "envmapd did not listen within 30 s";
    return false;
  }

  ~Daemon() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 500; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }

  const std::string& socket() const { return socket_; }
  Endpoint endpoint() const { return Endpoint::unix_socket(socket_); }
  const TempDir& dir() const { return dir_; }

  std::string log_text() const {
    return envmap::test::read_text_file(log_);
  }

 private:
  TempDir dir_;
  std::string socket_;
  std::string log_;
  pid_t pid_ = -1;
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
