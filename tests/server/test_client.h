// A minimal protocol client for the integration tests: blocking with timeouts, built on the protocol
// library's encoder, framer and decoder, receiving descriptors with the frames that carry them.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <type_traits>

#include <chrono>
#include <cstring>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "common/socket_io.h"
#include "common/unique_fd.h"
#include "protocol/codec.h"

namespace envmap::server::testing {

struct Received {
  protocol::FrameHeader header;
  std::optional<protocol::Reply> reply;  // empty when the frame did not decode
  UniqueFd fd;                           // the descriptor that came with it, if any
};

class TestClient {
 public:
  static std::optional<TestClient> connect(const std::string& path) {
    UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
    if (::connect(fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return std::nullopt;
    return TestClient(std::move(fd));
  }

  bool send_raw(const std::vector<uint8_t>& bytes) {
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd_.get(), bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return false;
      done += static_cast<size_t>(n);
    }
    return true;
  }
  // upload_environment, render and get_uvs go in the layout of the connection's version (SPEC.md
  // §5.5, §5.6, §5.8), as the client library sends them: upload_environment on version 2 with an
  // exposure (0 unless the test set one), render and get_uvs on version 3 with a quality and on
  // version 4 with a preset too (the daemon's settings unless the test set them). A test that sets a field the version lacks sends it
  // anyway, to see the daemon refuse it.
  template <class T>
  bool send(const T& message, uint64_t id) {
    std::vector<uint8_t> bytes;
    append(message, id, bytes);
    return send_raw(bytes);
  }
  // The same bytes appended to `out`, for a test that sends several requests in one write.
  template <class T>
  void append(const T& message, uint64_t id, std::vector<uint8_t>& out) const {
    if constexpr (std::is_same_v<T, protocol::UploadEnvironment>) {
      protocol::UploadEnvironment m = message;
      if (version_ >= 2 && !m.exposure_stops) m.exposure_stops = 0.0f;
      protocol::encode_append(m, id, out);
    } else if constexpr (std::is_same_v<T, protocol::Render> || std::is_same_v<T, protocol::GetUvs>) {
      T m = message;
      if (version_ >= 3 && !m.quality) m.quality.emplace();
      if (version_ >= 4 && !m.preset_quality) m.preset_quality.emplace();
      protocol::encode_append(m, id, out);
    } else {
      protocol::encode_append(message, id, out);
    }
  }

  // The next frame, or nothing on timeout or end of stream (then closed() tells which).
  std::optional<Received> receive(std::chrono::milliseconds timeout = std::chrono::milliseconds(20000)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      protocol::ReadStep step = reader_.next();
      if (auto* frame = std::get_if<protocol::Frame>(&step)) {
        Received r;
        r.header = frame->header;
        // frame and uv_buffer are laid out by the version the connection's hello chose.
        protocol::DecodeResult<protocol::Reply> d = protocol::decode_reply(*frame, protocol::Limits{}, version_);
        if (d) r.reply = std::move(d.value());
        if (d)
          if (auto* hello = std::get_if<protocol::HelloReply>(&*r.reply)) version_ = hello->version;
        if (frame->header.fd_attached() && !fds_.empty()) {
          r.fd = std::move(fds_.front());
          fds_.pop_front();
        }
        return r;
      }
      if (std::holds_alternative<protocol::FramingError>(step) || closed_) return std::nullopt;
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{fd_.get(), POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      std::vector<UniqueFd> fds;
      ReadResult rr = read_with_fds(fd_.get(), buffer_, fds);
      for (UniqueFd& f : fds) fds_.push_back(std::move(f));
      if (rr.status == IoStatus::Ok)
        reader_.feed(std::span<const uint8_t>(buffer_.data(), rr.bytes));
      else if (rr.status != IoStatus::WouldBlock)
        closed_ = true;
    }
  }

  template <class T>
  std::optional<T> expect(uint64_t id, Received* raw = nullptr) {
    std::optional<Received> r = receive();
    if (!r || !r->reply || r->header.request_id != id) return std::nullopt;
    T* v = std::get_if<T>(&*r->reply);
    if (!v) return std::nullopt;
    T out = std::move(*v);
    if (raw) *raw = std::move(*r);
    return out;
  }

  // True once the daemon has closed the connection (read returns end of stream within the timeout).
  bool wait_closed(std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
    while (!closed_) {
      std::optional<Received> r = receive(timeout);
      if (!r && !closed_) return false;
    }
    return true;
  }

  bool hello() {
    if (!send(protocol::Hello{.client_name = "test"}, 1)) return false;
    return expect<protocol::HelloReply>(1).has_value();
  }

  int fd() const { return fd_.get(); }

 private:
  explicit TestClient(UniqueFd fd) : fd_(std::move(fd)) {}
  UniqueFd fd_;
  protocol::FrameReader reader_;
  std::deque<UniqueFd> fds_;
  std::vector<uint8_t> buffer_ = std::vector<uint8_t>(1 << 16);
  bool closed_ = false;
  uint32_t version_ = protocol::kMinProtocolVersion;
};

}  // namespace envmap::server::testing
