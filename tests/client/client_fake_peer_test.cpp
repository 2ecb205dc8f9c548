// The C++ client against a scripted peer on a socketpair, so fd passing, error pass-through and broken
// daemons are tested without a daemon or GL.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <functional>
#include <thread>

#include "envmapd/client.h"
#include "envmapd/png_info.h"
#include "protocol/codec.h"

namespace envmapd {
namespace {

namespace p = envmap::protocol;

// Answers each request the client sends with what `answer` makes of it, on its own thread.
class Peer {
 public:
  using Answer = std::function<void(int fd, const p::Frame& request)>;

  Peer() {
    int fds[2];
    EXPECT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds), 0);
    ours_ = fds[0];
    ClientOptions o;
    o.request_timeout = std::chrono::milliseconds(2000);
    client_ = std::make_unique<Client>(Client::adopt(fds[1], true, o));
  }
  ~Peer() {
    if (thread_.joinable()) thread_.join();
    ::close(ours_);
  }
  Client& client() { return *client_; }

  // Reads one request, then answers it.
  void serve(Answer answer) {
    if (thread_.joinable()) thread_.join();
    thread_ = std::thread([this, answer] {
      p::FrameReader reader;
      uint8_t buf[4096];
      for (;;) {
        p::ReadStep step = reader.next();
        if (auto* f = std::get_if<p::Frame>(&step)) return answer(ours_, *f);
        const ssize_t n = ::read(ours_, buf, sizeof buf);
        if (n <= 0) return;
        reader.feed(std::span<const uint8_t>(buf, static_cast<size_t>(n)));
      }
    });
  }

 private:
  int ours_ = -1;
  std::unique_ptr<Client> client_;
  std::thread thread_;
};

void send_bytes(int fd, const std::vector<uint8_t>& bytes, int pass_fd = -1) {
  iovec iov{const_cast<uint8_t*>(bytes.data()), bytes.size()};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
  if (pass_fd >= 0) {
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    cmsghdr* c = CMSG_FIRSTHDR(&msg);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_RIGHTS;
    c->cmsg_len = CMSG_LEN(sizeof(int));
    std::memcpy(CMSG_DATA(c), &pass_fd, sizeof pass_fd);
  }
  ASSERT_EQ(::sendmsg(fd, &msg, MSG_NOSIGNAL), static_cast<ssize_t>(bytes.size()));
}

int sealed_memfd(const std::vector<uint8_t>& bytes, bool seal) {
  const int fd = ::memfd_create("frame", MFD_CLOEXEC | MFD_ALLOW_SEALING);
  EXPECT_EQ(::write(fd, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  if (seal) ::fcntl(fd, F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_WRITE | F_SEAL_SEAL);
  return fd;
}

p::RenderedFrame memfd_frame(uint64_t size) {
  return p::RenderedFrame{.width = 2, .height = 1, .delivery = p::Delivery::Memfd, .sequence = 1, .memfd_size = size};
}

const std::vector<uint8_t> kPixels = {255, 0, 0, 255, 0, 128, 255, 255};

TEST(ClientFakePeer, MapsASealedMemfdFrameAndClosesTheFd) {
  Peer peer;
  peer.serve([](int fd, const p::Frame& req) {
    const int memfd = sealed_memfd(kPixels, true);
    send_bytes(fd, p::encode(memfd_frame(kPixels.size()), req.header.request_id), memfd);
    ::close(memfd);
  });
  Expected<Frame> f = peer.client().render(p::Render{.width = 2, .height = 1, .delivery = p::Delivery::Memfd});
  ASSERT_TRUE(f) << f.error().describe();
  EXPECT_TRUE(f->image.mapped());
  EXPECT_TRUE(std::equal(kPixels.begin(), kPixels.end(), f->image.bytes().begin(), f->image.bytes().end()));
}

TEST(ClientFakePeer, RefusesAnUnsealedMemfd) {
  Peer peer;
  peer.serve([](int fd, const p::Frame& req) {
    const int memfd = sealed_memfd(kPixels, false);
    send_bytes(fd, p::encode(memfd_frame(kPixels.size()), req.header.request_id), memfd);
    ::close(memfd);
  });
  Expected<Frame> f = peer.client().render(p::Render{.width = 2, .height = 1, .delivery = p::Delivery::Memfd});
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().kind, ErrorKind::Protocol);
  EXPECT_NE(f.error().message.find("sealed"), std::string::npos);
  EXPECT_FALSE(peer.client().is_open());
}

TEST(ClientFakePeer, AFlaggedFrameWithoutAnFdBreaksTheConnection) {
  Peer peer;
  peer.serve([](int fd, const p::Frame& req) { send_bytes(fd, p::encode(memfd_frame(8), req.header.request_id)); });
  Expected<Frame> f = peer.client().render(p::Render{.width = 2, .height = 1, .delivery = p::Delivery::Memfd});
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().kind, ErrorKind::Protocol);
  EXPECT_FALSE(peer.client().is_open());
  EXPECT_EQ(peer.client().ping(1).error().kind, ErrorKind::Closed);
}

TEST(ClientFakePeer, AnFdWithAFrameThatCarriesNoneIsRefused) {
  Peer peer;
  peer.serve([](int fd, const p::Frame& req) {
    const int memfd = sealed_memfd(kPixels, true);
    send_bytes(fd, p::encode(p::Pong{.payload = 3}, req.header.request_id), memfd);
    ::close(memfd);
  });
  Expected<uint64_t> pong = peer.client().ping(3);
  ASSERT_FALSE(pong);
  EXPECT_EQ(pong.error().kind, ErrorKind::Protocol);
}

TEST(ClientFakePeer, DaemonErrorsArePassedThroughVerbatim) {
  Peer peer;
  const std::string message = "render: width 0 is outside [1, 8192] \xE2\x80\x94 exactly as sent";
  peer.serve([&](int fd, const p::Frame& req) {
    send_bytes(fd, p::encode(p::ErrorReply{.code = p::ErrorCode::Busy, .failed_type = 5, .message = message},
                             req.header.request_id));
  });
  Expected<Frame> f = peer.client().render(p::Render{});
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().kind, ErrorKind::Daemon);
  EXPECT_EQ(f.error().code, p::ErrorCode::Busy);
  EXPECT_EQ(f.error().failed_type, 5);
  EXPECT_EQ(f.error().message, message);
  EXPECT_EQ(f.error().describe(), "daemon error 42 (busy): " + message);
  EXPECT_TRUE(peer.client().is_open());  // a daemon error leaves the connection usable
  peer.serve([](int fd, const p::Frame& req) { send_bytes(fd, p::encode(p::Pong{.payload = 4}, req.header.request_id)); });
  Expected<uint64_t> pong = peer.client().ping(4);
  ASSERT_TRUE(pong) << pong.error().describe();
  EXPECT_EQ(pong.value(), 4u);
}

TEST(ClientFakePeer, ARefusedVersionIsAProtocolError) {
  Peer peer;
  peer.serve([](int fd, const p::Frame& req) {
    send_bytes(fd, p::encode(p::HelloReply{.version = 2}, req.header.request_id));
  });
  Expected<p::HelloReply> h = peer.client().hello();
  ASSERT_FALSE(h);
  EXPECT_EQ(h.error().kind, ErrorKind::Protocol);
}

TEST(ClientFakePeer, ASilentPeerTimesOut) {
  Peer peer;
  peer.serve([](int, const p::Frame&) {});
  const auto start = std::chrono::steady_clock::now();
  Expected<uint64_t> pong = peer.client().ping(1);
  ASSERT_FALSE(pong);
  EXPECT_EQ(pong.error().kind, ErrorKind::Timeout);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST(ClientFakePeer, AHostileCountIsRefusedBeforeUse) {
  Peer peer;
  peer.serve([](int fd, const p::Frame& req) {
    // A uv_buffer header and fixed part announcing 2^32-1 vertices, with no vertices after it.
    p::UvBufferReply uvs;
    std::vector<uint8_t> bytes = p::encode(uvs, req.header.request_id);
    const uint32_t huge = 0xFFFFFFFFu;
    std::memcpy(bytes.data() + p::kHeaderSize, &huge, sizeof huge);
    send_bytes(fd, bytes);
  });
  Expected<p::UvBufferReply> uvs = peer.client().get_uvs(p::GetUvs{});
  ASSERT_FALSE(uvs);
  EXPECT_EQ(uvs.error().kind, ErrorKind::Protocol);
  EXPECT_EQ(uvs.error().code, p::ErrorCode::LimitExceeded);
}

TEST(ClientEndpoint, ParsesTcpAddressesAsTheDaemonDoes) {
  Expected<Endpoint> a = Endpoint::parse_tcp("127.0.0.1:7000");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->host, "127.0.0.1");
  EXPECT_EQ(a->port, 7000);
  Expected<Endpoint> b = Endpoint::parse_tcp("[::1]:9");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->host, "::1");
  EXPECT_EQ(b->describe(), "tcp [::1]:9");
  EXPECT_EQ(Endpoint::parse_tcp(":80")->host, "127.0.0.1");
  EXPECT_FALSE(Endpoint::parse_tcp("localhost"));
  EXPECT_FALSE(Endpoint::parse_tcp("localhost:0"));
  EXPECT_FALSE(Endpoint::parse_tcp("localhost:70000"));
}

TEST(ClientEndpoint, NoDaemonIsAConnectError) {
  Expected<Client> c = Client::connect(Endpoint::unix_socket("/nonexistent/envmapd.sock"));
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().kind, ErrorKind::Connect);
  EXPECT_EQ(Client::connect(Endpoint::unix_socket(std::string(200, 'x'))).error().kind, ErrorKind::Usage);
}

TEST(ClientPng, ReadsTheDeclaredSize) {
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                              0,    0,   1,   2,   0,    0,    0,    7};
  std::optional<PngSize> s = png_size(png);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->width, 258u);
  EXPECT_EQ(s->height, 7u);
  png[12] = 'X';
  EXPECT_FALSE(png_size(png));
  EXPECT_FALSE(png_size(std::span(png).first(20)));
}

}  // namespace
}  // namespace envmapd
