// The transport on its own, without GL or a Server: a real Unix listener in a temporary directory,
// an event loop on a thread of its own, and a fake RequestSink that answers hello with an ack and a
// ping with a pong, refuses every upload and records what reached it. What is tested is the
// transport's policy (transport.h): busy frames past max_clients and per peer, the hello timeout,
// bodies refused from their header, framing errors, and the sink hearing of closed connections.
#include "server/transport.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <thread>

#include "protocol/codec.h"
#include "server_test_support.h"
#include "test_client.h"

namespace envmap::server {
namespace {

using namespace std::chrono_literals;
using protocol::ErrorCode;
using protocol::MessageType;
using testing::TempDir;
using testing::TestClient;

class FakeSink : public RequestSink {
 public:
  Transport* transport = nullptr;
  std::atomic<int> frames{0};
  std::atomic<int> uploads_offered{0};
  std::atomic<int> closed{0};

  std::optional<protocol::MessageError> admit_upload(Session&, const protocol::FrameHeader&) override {
    ++uploads_offered;
    return protocol::MessageError{ErrorCode::OverBudget, "fake: no room for uploads"};
  }
  void on_frame(Session& s, protocol::Frame& frame) override {
    ++frames;
    protocol::DecodeResult<protocol::Request> request = protocol::decode_request(frame, protocol::Limits{});
    if (!request) return transport->send_error(s, frame.header.request_id, frame.header.type, request.error());
    if (std::holds_alternative<protocol::Hello>(request.value())) {
      s.hello_done = true;
      s.version = 2;
      transport->send(s, protocol::Ack{}, frame.header.request_id);
    } else if (auto* ping = std::get_if<protocol::Ping>(&request.value())) {
      transport->send(s, protocol::Pong{ping->payload}, frame.header.request_id);
    }
  }
  bool has_pending_work(const Session&) const override { return false; }
  void on_session_closed(Session&) override { ++closed; }
};

// The transport and its loop on a thread, as Server::step drives them (the timers every iteration
// here, so that short timeouts are tested quickly).
class Harness {
 public:
  explicit Harness(ServerConfig config) : config_(std::move(config)) {
    config_.socket_path = dir_.file("envmapd.sock");
    if (config_.max_output_bytes == 0) config_.max_output_bytes = config_.limits.max_frame_bytes;
    Result<EventLoop> loop = EventLoop::create();
    if (!loop) std::abort();
    loop_.emplace(std::move(loop.value()));
    transport_.emplace(config_, *loop_, stats_);
    sink_.transport = &*transport_;
    listened_ = transport_->listen(sink_, {});
    thread_ = std::thread([this] {
      while (!stop_) {
        (void)loop_->run_once(5);
        transport_->check_timers();
        transport_->close_dead_sessions();
      }
    });
  }
  ~Harness() {
    stop_ = true;
    thread_.join();
  }
  const Status& listened() const { return listened_; }
  const std::string& path() const { return transport_->socket_path(); }
  FakeSink& sink() { return sink_; }
  TestClient connect() {
    std::optional<TestClient> c = TestClient::connect(path());
    if (!c) std::abort();
    return std::move(*c);
  }

 private:
  TempDir dir_;
  ServerConfig config_;
  protocol::StatsReply stats_;
  std::optional<EventLoop> loop_;
  FakeSink sink_;
  std::optional<Transport> transport_;
  Status listened_ = ok_status();
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: started once everything above is
};

bool pings(TestClient& c, uint64_t id) {
  return c.send(protocol::Ping{id}, id) && c.expect<protocol::Pong>(id).has_value();
}

std::optional<protocol::ErrorReply> next_error(TestClient& c, uint64_t* request_id = nullptr) {
  std::optional<testing::Received> r = c.receive(5000ms);
  if (!r || !r->reply) return std::nullopt;
  auto* e = std::get_if<protocol::ErrorReply>(&*r->reply);
  if (!e) return std::nullopt;
  if (request_id) *request_id = r->header.request_id;
  return *e;
}

// What a connection the transport turns away gets: one error frame of `code` for no request (id 0),
// its message naming the `limit` that refused it, then the close. The tests of the admission limits
// and the hello timeout check it this way.
void expect_turned_away(TestClient& c, ErrorCode code, const std::string& limit) {
  uint64_t id = 99;
  std::optional<protocol::ErrorReply> e = next_error(c, &id);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, code);
  EXPECT_EQ(id, 0u);
  EXPECT_NE(e->message.find(limit), std::string::npos) << e->message;
  EXPECT_TRUE(c.wait_closed());
}

// A frame's header alone: the body, if any, is sent later (or never).
std::vector<uint8_t> header_bytes(MessageType type, uint32_t body_length, uint64_t request_id,
                                  uint16_t version = protocol::kFrameVersion) {
  protocol::FrameHeader header;
  header.version = version;
  header.type = static_cast<uint16_t>(type);
  header.body_length = body_length;
  header.request_id = request_id;
  std::vector<uint8_t> bytes;
  protocol::append_header(header, bytes);
  return bytes;
}

template <class Pred>
bool eventually(Pred pred) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(2ms);
  }
  return true;
}

TEST(Transport, PastMaxClientsANewConnectionGetsOneBusyFrameAndIsClosed) {
  ServerConfig config;
  config.max_clients = 2;
  Harness h(config);
  ASSERT_TRUE(h.listened()) << h.listened().error().message;
  TestClient a = h.connect();
  TestClient b = h.connect();
  ASSERT_TRUE(pings(a, 1));
  ASSERT_TRUE(pings(b, 2));

  TestClient c = h.connect();
  ASSERT_NO_FATAL_FAILURE(expect_turned_away(c, ErrorCode::Busy, "max_clients"));
  EXPECT_EQ(h.sink().closed.load(), 0);  // a refused connection never was a session

  // The ones served are not disturbed, and a slot that frees up is taken again.
  EXPECT_TRUE(pings(a, 3));
  { TestClient gone = std::move(b); }
  ASSERT_TRUE(eventually([&] { return h.sink().closed.load() == 1; }));
  TestClient d = h.connect();
  EXPECT_TRUE(pings(d, 4));
}

TEST(Transport, PastMaxConnectionsPerPeerANewConnectionIsRefusedNamingTheLimit) {
  ServerConfig config;
  config.max_connections_per_peer = 1;
  Harness h(config);
  ASSERT_TRUE(h.listened());
  TestClient a = h.connect();
  ASSERT_TRUE(a.send(protocol::Hello{.client_name = "test"}, 1) && a.expect<protocol::Ack>(1));
  TestClient b = h.connect();
  ASSERT_NO_FATAL_FAILURE(expect_turned_away(b, ErrorCode::Busy, "max_connections_per_peer"));
  EXPECT_TRUE(pings(a, 2));
}

TEST(Transport, AtThePeerLimitTheOldestConnectionWithoutHelloMakesRoom) {
  ServerConfig config;
  config.max_connections_per_peer = 2;
  Harness h(config);
  ASSERT_TRUE(h.listened());
  TestClient greeted = h.connect();
  ASSERT_TRUE(greeted.send(protocol::Hello{.client_name = "test"}, 1) && greeted.expect<protocol::Ack>(1));
  TestClient silent = h.connect();
  ASSERT_TRUE(pings(silent, 2));  // served, but it never said hello
  TestClient newcomer = h.connect();
  ASSERT_NO_FATAL_FAILURE(expect_turned_away(silent, ErrorCode::Busy, "oldest connection without hello"));
  ASSERT_TRUE(newcomer.send(protocol::Hello{.client_name = "new"}, 3) && newcomer.expect<protocol::Ack>(3))
      << "the newcomer was taken";
  EXPECT_TRUE(pings(greeted, 4)) << "a connection that said hello is never the one closed";
}

TEST(Transport, NoHelloWithinTheHelloTimeoutIsAnErrorThenTheConnectionCloses) {
  ServerConfig config;
  config.hello_timeout = 100ms;
  Harness h(config);
  ASSERT_TRUE(h.listened());
  TestClient greeted = h.connect();
  ASSERT_TRUE(greeted.send(protocol::Hello{.client_name = "test"}, 1));
  ASSERT_TRUE(greeted.expect<protocol::Ack>(1));

  TestClient silent = h.connect();
  ASSERT_NO_FATAL_FAILURE(expect_turned_away(silent, ErrorCode::HelloRequired, "hello_timeout"));
  EXPECT_TRUE(eventually([&] { return h.sink().closed.load() == 1; }));

  // The connection that said hello in time stays.
  std::this_thread::sleep_for(200ms);
  EXPECT_TRUE(pings(greeted, 2));
}

TEST(Transport, ABodyTooLargeForItsTypeIsRefusedFromTheHeaderBeforeItArrives) {
  Harness h(ServerConfig{});
  ASSERT_TRUE(h.listened());
  TestClient c = h.connect();
  // A ping's header claiming a 1 MiB body, and no body (yet): the error comes at once.
  const uint32_t body = 1 << 20;
  ASSERT_TRUE(c.send_raw(header_bytes(MessageType::Ping, body, 7)));
  uint64_t id = 0;
  std::optional<protocol::ErrorReply> e = next_error(c, &id);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, ErrorCode::LimitExceeded);
  EXPECT_EQ(id, 7u);
  EXPECT_EQ(h.sink().frames.load(), 0);

  // The body is read past and discarded; the connection goes on.
  ASSERT_TRUE(c.send_raw(std::vector<uint8_t>(body, 0)));
  EXPECT_TRUE(pings(c, 8));
  EXPECT_EQ(h.sink().frames.load(), 1);
}

TEST(Transport, AnUploadWithinItsCeilingIsOfferedToTheSinkAndItsRefusalAnswered) {
  Harness h(ServerConfig{});
  ASSERT_TRUE(h.listened());
  TestClient c = h.connect();
  ASSERT_TRUE(c.send(protocol::Hello{.client_name = "test"}, 1));
  ASSERT_TRUE(c.expect<protocol::Ack>(1));
  ASSERT_TRUE(c.send_raw(header_bytes(MessageType::UploadMesh, 4096, 5)));
  uint64_t id = 0;
  std::optional<protocol::ErrorReply> e = next_error(c, &id);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, ErrorCode::OverBudget);  // version 2 (the fake's hello): the code as it is
  EXPECT_EQ(id, 5u);
  EXPECT_EQ(h.sink().uploads_offered.load(), 1);
  ASSERT_TRUE(c.send_raw(std::vector<uint8_t>(4096, 0)));
  EXPECT_TRUE(pings(c, 6));
}

TEST(Transport, AVersion1ConnectionGetsTheNearestVersion1Code) {
  Harness h(ServerConfig{});
  ASSERT_TRUE(h.listened());
  TestClient c = h.connect();  // no hello: version 0, so over_budget is busy
  ASSERT_TRUE(c.send_raw(header_bytes(MessageType::UploadMesh, 64, 3)));
  std::optional<protocol::ErrorReply> e = next_error(c);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, ErrorCode::Busy);
}

TEST(Transport, AFramingErrorIsAnsweredThenTheConnectionIsClosed) {
  Harness h(ServerConfig{});
  ASSERT_TRUE(h.listened());
  TestClient c = h.connect();
  std::vector<uint8_t> bytes = header_bytes(MessageType::Ping, 8, 4, /*version=*/77);  // no such frame version
  bytes.resize(bytes.size() + 8);
  ASSERT_TRUE(c.send_raw(bytes));
  uint64_t id = 99;
  std::optional<protocol::ErrorReply> e = next_error(c, &id);
  ASSERT_TRUE(e);
  EXPECT_EQ(id, 0u);
  EXPECT_TRUE(c.wait_closed());
  EXPECT_TRUE(eventually([&] { return h.sink().closed.load() == 1; }));
  EXPECT_EQ(h.sink().frames.load(), 0);
}

}  // namespace
}  // namespace envmap::server
