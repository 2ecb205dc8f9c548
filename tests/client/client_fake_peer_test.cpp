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

#include "common/socket_io.h"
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

  explicit Peer(p::VersionRange versions = {}) {
    int fds[2];
    EXPECT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds), 0);
    ours_ = fds[0];
    ClientOptions o;
    o.request_timeout = std::chrono::milliseconds(2000);
    o.versions = versions;
    client_ = std::make_unique<Client>(Client::adopt(fds[1], true, o));
  }
  ~Peer() {
    if (thread_.joinable()) thread_.join();
    ::close(ours_);
  }
  Client& client() { return *client_; }
  // Waits for the answer in progress to be done, so the test may read what it captured.
  void wait() {
    if (thread_.joinable()) thread_.join();
  }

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

// The whole message in one write, the fd (when given) with its first byte: what the daemon does.
void send_bytes(int fd, const std::vector<uint8_t>& bytes, int pass_fd = -1) {
  const envmap::WriteResult sent = envmap::write_with_fd(fd, bytes, pass_fd);
  ASSERT_EQ(sent.status, envmap::IoStatus::Ok);
  ASSERT_EQ(sent.bytes, bytes.size());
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

// What the memfd tests ask for: kPixels' 2x1 frame, delivered as a memfd.
const p::Render kMemfdRender{.width = 2, .height = 1, .delivery = p::Delivery::Memfd};

// Has the peer answer the next request with `reply` and kPixels in a memfd passed with it, sealed as
// the daemon seals it or not: the fd-passing tests differ only in the reply, the seals and what the
// client must make of them.
template <class Reply>
void serve_with_memfd(Peer& peer, Reply reply, bool sealed) {
  peer.serve([reply, sealed](int fd, const p::Frame& req) {
    const int memfd = sealed_memfd(kPixels, sealed);
    send_bytes(fd, p::encode(reply, req.header.request_id), memfd);
    ::close(memfd);
  });
}

TEST(ClientFakePeer, MapsASealedMemfdFrameAndClosesTheFd) {
  Peer peer;
  serve_with_memfd(peer, memfd_frame(kPixels.size()), true);
  Expected<Frame> f = peer.client().render(kMemfdRender);
  ASSERT_TRUE(f) << f.error().describe();
  EXPECT_TRUE(f->image.mapped());
  EXPECT_TRUE(std::equal(kPixels.begin(), kPixels.end(), f->image.bytes().begin(), f->image.bytes().end()));
}

TEST(ClientFakePeer, RefusesAnUnsealedMemfd) {
  Peer peer;
  serve_with_memfd(peer, memfd_frame(kPixels.size()), false);
  Expected<Frame> f = peer.client().render(kMemfdRender);
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().kind, ErrorKind::Protocol);
  EXPECT_NE(f.error().message.find("sealed"), std::string::npos);
  EXPECT_FALSE(peer.client().is_open());
}

TEST(ClientFakePeer, AFlaggedFrameWithoutAnFdBreaksTheConnection) {
  Peer peer;
  peer.serve([](int fd, const p::Frame& req) { send_bytes(fd, p::encode(memfd_frame(8), req.header.request_id)); });
  Expected<Frame> f = peer.client().render(kMemfdRender);
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().kind, ErrorKind::Protocol);
  EXPECT_FALSE(peer.client().is_open());
  EXPECT_EQ(peer.client().ping(1).error().kind, ErrorKind::Closed);
}

TEST(ClientFakePeer, AnFdWithAFrameThatCarriesNoneIsRefused) {
  Peer peer;
  serve_with_memfd(peer, p::Pong{.payload = 3}, true);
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
  peer.serve(
      [](int fd, const p::Frame& req) { send_bytes(fd, p::encode(p::Pong{.payload = 4}, req.header.request_id)); });
  Expected<uint64_t> pong = peer.client().ping(4);
  ASSERT_TRUE(pong) << pong.error().describe();
  EXPECT_EQ(pong.value(), 4u);
}

TEST(ClientFakePeer, ARefusedVersionIsAProtocolError) {
  Peer peer;
  peer.serve([](int fd, const p::Frame& req) {
    send_bytes(fd, p::encode(p::HelloReply{.version = 3}, req.header.request_id));
  });
  Expected<p::HelloReply> h = peer.client().hello();
  ASSERT_FALSE(h);
  EXPECT_EQ(h.error().kind, ErrorKind::Protocol);
}

// ---- Version 2 ----------------------------------------------------------------------------------

// A hello_reply a sound daemon could send, with the version it chose.
p::HelloReply hello_reply(uint32_t version) {
  return p::HelloReply{.version = version,
                       .capabilities = {.modes = {p::RenderMode::AtlasProj},
                                        .formats = {p::ImageFormat::RawRgba8},
                                        .deliveries = {p::Delivery::Inline, p::Delivery::Memfd},
                                        .backends = {p::Backend::EglSurfaceless},
                                        .active_backend = p::Backend::EglSurfaceless},
                       .server_description = "fake"};
}

// Says hello, the peer choosing `version`; returns the range the client offered.
p::VersionRange hello_at(Peer& peer, uint32_t version) {
  p::VersionRange offered{0, 0};
  peer.serve([&offered, version](int fd, const p::Frame& req) {
    const p::Hello h = std::get<p::Hello>(p::decode_request(req).value());
    offered = {h.min_version, h.max_version};
    send_bytes(fd, p::encode(hello_reply(version), req.header.request_id));
  });
  Expected<p::HelloReply> h = peer.client().hello();
  EXPECT_TRUE(h) << h.error().describe();
  peer.wait();
  return offered;
}

// Answers the next request with a pong if it is a ping, else with an error naming what came.
void expect_ping_next(Peer& peer) {
  peer.serve([](int fd, const p::Frame& req) {
    if (req.header.message_type() == p::MessageType::Ping)
      return send_bytes(fd, p::encode(p::Pong{.payload = 6}, req.header.request_id));
    send_bytes(fd, p::encode(p::ErrorReply{.code = p::ErrorCode::Internal, .message = "got another request first"},
                             req.header.request_id));
  });
  Expected<uint64_t> pong = peer.client().ping(6);
  ASSERT_TRUE(pong) << pong.error().describe();
}

TEST(ClientFakePeer, HelloOffersVersionsOneToFourByDefault) {
  Peer peer;
  const p::VersionRange offered = hello_at(peer, 4);
  EXPECT_EQ(offered.min, 1u);
  EXPECT_EQ(offered.max, 4u);
  EXPECT_EQ(peer.client().protocol_version(), 4u);
}

// render and get_uvs follow the session's layout (SPEC.md §5.6, §5.8): version 3 always carries a
// quality (the daemon's settings when the caller set none), version 4 a preset too, version 2
// cannot carry one, version 3 no preset.
TEST(ClientFakePeer, RenderAndGetUvsGoInTheSessionsLayout) {
  Peer v3;
  hello_at(v3, 3);
  std::optional<p::Render> sent;
  v3.serve([&sent](int fd, const p::Frame& req) {
    EXPECT_EQ(req.body.size(), 80u);
    sent = std::get<p::Render>(p::decode_request(req, p::Limits{}, 3).value());
    send_bytes(fd, p::encode(p::ErrorReply{.code = p::ErrorCode::Busy, .failed_type = 0x0005, .message = "enough"},
                             req.header.request_id));
  });
  EXPECT_FALSE(v3.client().render(p::Render{}));
  v3.wait();
  ASSERT_TRUE(sent);
  EXPECT_EQ(sent->quality, std::optional<p::RenderQuality>(p::RenderQuality{}));
  EXPECT_FALSE(sent->preset_quality);
  Expected<Frame> no_preset =
      v3.client().render(p::Render{.preset_quality = p::RenderPresetQuality{.preset = p::QualityPreset::Fast}});
  ASSERT_FALSE(no_preset);
  EXPECT_EQ(no_preset.error().kind, ErrorKind::Usage);
  EXPECT_NE(no_preset.error().message.find("needs protocol version 4"), std::string::npos) << no_preset.error().message;

  Peer v4;
  hello_at(v4, 4);
  std::optional<p::GetUvs> sent_uvs;
  v4.serve([&sent_uvs](int fd, const p::Frame& req) {
    EXPECT_EQ(req.body.size(), 112u);
    sent_uvs = std::get<p::GetUvs>(p::decode_request(req, p::Limits{}, 4).value());
    send_bytes(fd, p::encode(p::ErrorReply{.code = p::ErrorCode::Busy, .failed_type = 0x0006, .message = "enough"},
                             req.header.request_id));
  });
  EXPECT_FALSE(v4.client().get_uvs(p::GetUvs{}));
  v4.wait();
  ASSERT_TRUE(sent_uvs);
  EXPECT_EQ(sent_uvs->quality, std::optional<p::UvQuality>(p::UvQuality{}));
  EXPECT_EQ(sent_uvs->preset_quality, std::optional<p::UvPresetQuality>(p::UvPresetQuality{}));

  Peer v2;
  hello_at(v2, 2);
  Expected<Frame> refused = v2.client().render(p::Render{.quality = p::RenderQuality{.reference_samples = 2}});
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().kind, ErrorKind::Usage);
  EXPECT_NE(refused.error().message.find("needs protocol version 3"), std::string::npos) << refused.error().message;
  Expected<p::UvBufferReply> refused_uvs = v2.client().get_uvs(p::GetUvs{.quality = p::UvQuality{}});
  ASSERT_FALSE(refused_uvs);
  EXPECT_EQ(refused_uvs.error().kind, ErrorKind::Usage);
  EXPECT_TRUE(v2.client().is_open());
  expect_ping_next(v2);  // nothing was sent
}

TEST(ClientFakePeer, AVersionOneClientOffersOnlyVersionOneAndRefusesTwo) {
  Peer v1({1, 1});
  EXPECT_EQ(v1.client().protocol_version(), 0u);
  const p::VersionRange offered = hello_at(v1, 1);
  EXPECT_EQ(offered.max, 1u);
  EXPECT_EQ(v1.client().protocol_version(), 1u);

  Peer stubborn({1, 1});
  stubborn.serve([](int fd, const p::Frame& req) { send_bytes(fd, p::encode(hello_reply(2), req.header.request_id)); });
  Expected<p::HelloReply> h = stubborn.client().hello();
  ASSERT_FALSE(h);
  EXPECT_EQ(h.error().kind, ErrorKind::Protocol);
  EXPECT_FALSE(stubborn.client().is_open());
}

TEST(ClientFakePeer, VersionTwoCallsOnAVersionTwoSession) {
  Peer peer;
  hello_at(peer, 2);
  uint64_t released = 0;
  peer.serve([&released](int fd, const p::Frame& req) {
    released = std::get<p::ReleaseFrame>(p::decode_request(req).value()).sequence;
    send_bytes(fd, p::encode(p::Ack{}, req.header.request_id));
  });
  Expected<Done> r = peer.client().release_frame(77);
  ASSERT_TRUE(r) << r.error().describe();
  peer.wait();
  EXPECT_EQ(released, 77u);

  const p::ResourcesReply figures{
      .memory_budget = 1ull << 30, .memory_used = 5, .max_memfd_frames = 4, .idle_timeout_ms = 60000};
  peer.serve([&figures](int fd, const p::Frame& req) {
    EXPECT_TRUE(std::holds_alternative<p::GetResources>(p::decode_request(req).value()));
    send_bytes(fd, p::encode(figures, req.header.request_id));
  });
  Expected<p::ResourcesReply> got = peer.client().resources();
  ASSERT_TRUE(got) << got.error().describe();
  EXPECT_EQ(got.value(), figures);

  peer.serve([](int fd, const p::Frame& req) {
    EXPECT_EQ(std::get<p::KeepMesh>(p::decode_request(req).value()).mesh, (p::MeshId{3, 1}));
    send_bytes(fd, p::encode(p::ErrorReply{.code = p::ErrorCode::NotOwner,
                                           .failed_type = 0x000C,
                                           .message = "keep_mesh: not this peer"},
                             req.header.request_id));
  });
  Expected<Done> kept = peer.client().keep_mesh({3, 1});
  ASSERT_FALSE(kept);
  EXPECT_EQ(kept.error().kind, ErrorKind::Daemon);
  EXPECT_EQ(kept.error().describe(), "daemon error 46 (not_owner): keep_mesh: not this peer");
  expect_ping_next(peer);
}

TEST(ClientFakePeer, VersionTwoCallsOnAVersionOneSessionSendNothing) {
  Peer peer;
  hello_at(peer, 1);  // an old daemon: it speaks only version 1
  for (Error e : {peer.client().release_frame(1).error(), peer.client().resources().error(),
                  peer.client().keep_mesh({0, 1}).error()}) {
    EXPECT_EQ(e.kind, ErrorKind::Usage);
    EXPECT_NE(e.message.find("needs protocol version 2"), std::string::npos) << e.message;
  }
  EXPECT_TRUE(peer.client().is_open());
  expect_ping_next(peer);  // the ping is the first thing the peer reads after hello
}

TEST(ClientFakePeer, AnUnknownTypeAnswerToAVersionTwoRequestLeavesTheConnectionUsable) {
  // A daemon that chose version 2 and refuses a version 2 request anyway, as an old one would.
  Peer peer;
  hello_at(peer, 2);
  peer.serve([](int fd, const p::Frame& req) {
    send_bytes(fd, p::encode(p::ErrorReply{.code = p::ErrorCode::UnknownMessageType,
                                           .failed_type = req.header.type,
                                           .message = "unknown message type 0x000b"},
                             req.header.request_id));
  });
  Expected<p::ResourcesReply> r = peer.client().resources();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, ErrorKind::Daemon);
  EXPECT_EQ(r.error().code, p::ErrorCode::UnknownMessageType);
  EXPECT_TRUE(peer.client().is_open());
  expect_ping_next(peer);
}

TEST(ClientFakePeer, AMemfdFrameIsReleasedBySequenceAfterUnmapping) {
  Peer peer;
  hello_at(peer, 2);
  p::RenderedFrame frame = memfd_frame(kPixels.size());
  frame.sequence = 12;
  frame.environment_generation = 3;  // a version 2 session: the version 2 layout
  serve_with_memfd(peer, frame, true);
  Expected<Frame> f = peer.client().render(kMemfdRender);
  ASSERT_TRUE(f) << f.error().describe();
  const uint64_t sequence = f->info.sequence;
  f->image = FrameImage{};  // unmapped
  uint64_t released = 0;
  peer.serve([&released](int fd, const p::Frame& req) {
    released = std::get<p::ReleaseFrame>(p::decode_request(req).value()).sequence;
    send_bytes(fd, p::encode(p::Ack{}, req.header.request_id));
  });
  ASSERT_TRUE(peer.client().release_frame(sequence));
  peer.wait();
  EXPECT_EQ(released, 12u);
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
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0, 0, 0, 13,
                              'I',  'H', 'D', 'R', 0,    0,    1,    2,    0, 0, 0, 7};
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
