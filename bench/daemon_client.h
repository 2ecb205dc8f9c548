// The serving half of envmap-bench: envmapd started as a child process on a socket in a temporary
// directory, and a blocking client that speaks the protocol through envmap::protocol's codec and
// receives memfd frames with SCM_RIGHTS (the client library in client/ is not used, so that the
// benchmark measures the protocol path alone and builds without it).
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "bench_stats.h"
#include "common/result.h"
#include "protocol/codec.h"
#include "test_support/child_process.h"

namespace envmap::bench {

struct DaemonOptions {
  std::string binary;  // envmapd
  std::string backend = "egl-surfaceless";
  int face_size = 256;
  size_t sphere_triangles = 4000;
  std::chrono::milliseconds start_timeout{20000};
};

// The daemon as a child process. stop() (or the destructor) sends SIGTERM, waits, and removes the
// temporary directory.
class DaemonProcess {
 public:
  static Result<DaemonProcess> start(const DaemonOptions& options);
  DaemonProcess(DaemonProcess&& o) noexcept;
  DaemonProcess& operator=(DaemonProcess&&) = delete;
  ~DaemonProcess();
  const std::string& socket_path() const { return socket_; }
  void stop();

 private:
  DaemonProcess() = default;
  ChildProcess process_;
  std::string dir_;
  std::string socket_;
};

// One received frame: the decoded reply and the descriptor that came with it (-1 if none).
struct ReceivedReply {
  protocol::Reply reply;
  int fd = -1;  // owned by the caller
};

class DaemonConnection {
 public:
  static Result<DaemonConnection> connect(const std::string& socket_path);
  DaemonConnection(DaemonConnection&& o) noexcept;
  DaemonConnection& operator=(DaemonConnection&&) = delete;
  ~DaemonConnection();

  // Sends a request and waits for the reply with its id (timeout: an error).
  template <class T>
  Result<ReceivedReply> call(const T& request, std::chrono::milliseconds timeout = std::chrono::milliseconds(30000)) {
    const uint64_t id = ++next_id_;
    std::vector<uint8_t> bytes;
    protocol::encode_append(request, id, bytes);
    if (Status s = send_all(bytes); !s) return s.error();
    return receive(id, timeout);
  }

 private:
  explicit DaemonConnection(int fd) : fd_(fd) {}
  Status send_all(const std::vector<uint8_t>& bytes);
  Result<ReceivedReply> receive(uint64_t id, std::chrono::milliseconds timeout);

  int fd_ = -1;
  uint64_t next_id_ = 0;
  protocol::FrameReader reader_;
  uint32_t version_ = protocol::kMinProtocolVersion;  // set by the hello reply
  std::deque<int> fds_;
  std::vector<uint8_t> buffer_ = std::vector<uint8_t>(size_t{1} << 20);
};

}  // namespace envmap::bench
