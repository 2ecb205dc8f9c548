// A NOTIFY_SOCKET the test reads, as systemd's is: the daemon's sd_notify datagrams (READY=1,
// STATUS=..., WATCHDOG=1), kept in order, for the suites that run the binary.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "common/unique_fd.h"
#include "server_test_support.h"

namespace envmap::server::testing {

class NotifyHarness {
 public:
  NotifyHarness() : path_(dir_.file("notify")) {
    fd_.reset(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
    if (::bind(fd_.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) std::abort();
  }
  const std::string& path() const { return path_; }
  // Waits for a datagram containing `line`; everything received is kept in messages.
  bool wait_for(const std::string& line, std::chrono::milliseconds timeout = std::chrono::milliseconds(60000)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (size_t i = seen_; i < messages.size(); ++i)
      if (messages[i].find(line) != std::string::npos) return seen_ = i + 1, true;
    while (std::chrono::steady_clock::now() < deadline) {
      pollfd pfd{fd_.get(), POLLIN, 0};
      if (::poll(&pfd, 1, 20) <= 0) continue;
      char buf[4096];
      const ssize_t n = ::recv(fd_.get(), buf, sizeof buf, 0);
      if (n <= 0) continue;
      messages.emplace_back(buf, static_cast<size_t>(n));
      if (messages.back().find(line) != std::string::npos) return seen_ = messages.size(), true;
    }
    return false;
  }
  std::vector<std::string> messages;

 private:
  TempDir dir_;
  std::string path_;
  UniqueFd fd_;
  size_t seen_ = 0;
};

}  // namespace envmap::server::testing
